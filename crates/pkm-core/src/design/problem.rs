//! The design problem of the paper's section 4, evaluated exactly.
//!
//! Objective (17)/(24): `Σ_k Σ_j F_kj²` over the p via points and the 4 actuators, quasi-static
//! forces with the exercise's load and friction at the exercise's velocity. Constraints at every
//! constraint point (the via points, plus dense samples added by verification), written `g ≥ 0`:
//! - singularity (20): `2·det_ref·det_k − det_k² > 0`, normalized by det_ref² (so it reads
//!   `2r − r² ≥ margin` with r = det_k/det_ref), det_ref the constraint-point det of largest
//!   magnitude, sign kept;
//! - strokes (21): `(q − l_min)/stroke ≥ 0` and `(l_max − q)/stroke ≥ 0`;
//! - joint angles (22): `u·n − cos(limit) ≥ 0` (smooth where the angle itself is not).
//!
//! Values and exact gradients come from the same generic code, evaluated with `f64` or with
//! `num-dual` vector duals.

use super::space::DesignSpace;
use crate::kinematics::PoseKinematics;
use crate::robot::Robot;
use crate::statics::{forces_and_det, ExternalLoad, StaticsOptions};
use crate::trajectory::MotionState;
use nalgebra::{RealField, Vector3, Vector4};
use num_dual::DualSVec64;

/// Constraints per constraint point: singularity, 4 stroke minima, 4 stroke maxima, 4 angles.
pub const CONSTRAINTS_PER_POINT: usize = 13;

/// Objective scale: N² → solver units (the paper's optima are ~1e5 N²).
pub const OBJECTIVE_SCALE: f64 = 1e-5;

/// Value returned for the objective where the forces are undefined (det Φx = 0 exactly).
const UNDEFINED_OBJECTIVE: f64 = 1e12;

/// What kind of constraint an index is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// The paper's (20).
    Singularity,
    /// Actuator below its shortest length, limb 1-4.
    StrokeMin(usize),
    /// Actuator above its longest length, limb 1-4.
    StrokeMax(usize),
    /// Joint angle over the limit, limb 1-4.
    JointAngle(usize),
}

impl ConstraintKind {
    /// The kind of constraint `j` within a point's block.
    pub fn of(j: usize) -> Self {
        match j {
            0 => ConstraintKind::Singularity,
            1..=4 => ConstraintKind::StrokeMin(j),
            5..=8 => ConstraintKind::StrokeMax(j - 4),
            _ => ConstraintKind::JointAngle(j - 8),
        }
    }

    /// A short description.
    pub fn describe(&self) -> String {
        match self {
            ConstraintKind::Singularity => "singularity (20)".into(),
            ConstraintKind::StrokeMin(l) => format!("limb {l} below its stroke (21)"),
            ConstraintKind::StrokeMax(l) => format!("limb {l} above its stroke (21)"),
            ConstraintKind::JointAngle(l) => format!("limb {l} joint angle (22)"),
        }
    }
}

/// One evaluation of the problem at a design vector.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemValues {
    /// The objective `Σ F²` (N²), unscaled.
    pub objective_n2: f64,
    /// Gradient of the unscaled objective (empty without gradients).
    pub objective_grad: Vec<f64>,
    /// Constraint values, `g ≥ 0` feasible, `CONSTRAINTS_PER_POINT` per point.
    pub constraints: Vec<f64>,
    /// Constraint gradients, row-major: constraint i's gradient is
    /// `constraint_grads[i·n..(i+1)·n]` for n variables (empty without gradients).
    pub constraint_grads: Vec<f64>,
    /// det Φx at each constraint point.
    pub dets: Vec<f64>,
    /// False where a via point's forces are undefined (exactly singular).
    pub forces_defined: bool,
}

impl ProblemValues {
    /// Gradient of constraint `i` (empty without gradients).
    pub fn constraint_gradient(&self, i: usize) -> &[f64] {
        let n = self.objective_grad.len();
        self.constraint_grads.get(i * n..(i + 1) * n).unwrap_or(&[])
    }

    /// Largest violation, `max(0, −g)` over all constraints; infinite when any value is NaN (a
    /// point the model cannot evaluate is never feasible).
    pub fn max_violation(&self) -> f64 {
        self.constraints.iter().fold(
            0.0,
            |m: f64, g| if g.is_nan() { f64::INFINITY } else { m.max(-g) },
        )
    }
}

/// The problem: robot, design space, constraint points and load.
#[derive(Debug, Clone)]
pub struct DesignProblem {
    /// The robot (strokes, limits, masses, friction).
    pub robot: Robot,
    /// Free variables and bounds.
    pub space: DesignSpace,
    /// States of the constraint points; the first `via_points` are the via points, which also
    /// carry the objective.
    pub points: Vec<MotionState>,
    /// Times of the constraint points (s).
    pub times: Vec<f64>,
    /// How many of the points are via points.
    pub via_points: usize,
    /// External load on the platform.
    pub load: ExternalLoad,
    /// Payload and friction switches.
    pub statics: StaticsOptions,
    /// Required value of the normalized singularity constraint `2r − r²`.
    pub det_margin: f64,
}

/// Per-point quantities, generic over the number type.
struct PointTerms<T> {
    det: T,
    forces: Option<Vector4<T>>,
    lengths: Vector4<T>,
    cos_angles: [T; 4],
}

fn cast<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Extract value and gradient from the number types the problem is evaluated with.
trait Differentiable: RealField + Copy {
    fn value(&self) -> f64;
    fn gradient(&self, out: &mut [f64]);
}

impl Differentiable for f64 {
    fn value(&self) -> f64 {
        *self
    }
    fn gradient(&self, _: &mut [f64]) {}
}

impl<const N: usize> Differentiable for DualSVec64<N> {
    fn value(&self) -> f64 {
        self.re
    }
    fn gradient(&self, out: &mut [f64]) {
        match &self.eps.0 {
            Some(m) => out.copy_from_slice(m.as_slice()),
            None => out.iter_mut().for_each(|v| *v = 0.0),
        }
    }
}

impl DesignProblem {
    fn point_terms<T: RealField + Copy>(
        &self,
        anchors: &([Vector3<T>; 4], [Vector3<T>; 4]),
        state: &MotionState,
        with_forces: bool,
    ) -> PointTerms<T> {
        let pose = state.pose.map(cast::<T>);
        let rate = state.velocity.map(cast::<T>);
        let k = PoseKinematics::from_anchors(&anchors.0, &anchors.1, &pose);
        let (det, forces) = if with_forces {
            forces_and_det(&self.robot, &k, &rate, &self.load, &self.statics)
        } else {
            (k.jacobian.determinant(), None)
        };
        let n = k.normal();
        PointTerms {
            det,
            forces,
            lengths: k.lengths,
            cos_angles: k.axes.map(|u| u.dot(&n)),
        }
    }

    fn evaluate_with<T: Differentiable>(&self, x: &[T], gradients: bool) -> ProblemValues {
        let n = self.space.dim();
        let geometry = self.space.geometry(x);
        let anchors = (geometry.base_anchors(), geometry.platform_anchors());
        let terms: Vec<PointTerms<T>> = self
            .points
            .iter()
            .enumerate()
            .map(|(k, s)| self.point_terms(&anchors, s, k < self.via_points))
            .collect();
        let mut forces_defined = true;
        let mut objective = T::zero();
        for t in terms.iter().take(self.via_points) {
            match &t.forces {
                Some(f) if f.iter().all(|v| v.value().is_finite()) => {
                    objective += f.dot(f);
                }
                _ => forces_defined = false,
            }
        }
        let grad = |v: &T| {
            let mut g = vec![0.0; n];
            if gradients {
                v.gradient(&mut g);
            }
            g
        };
        let finite_point = x.iter().all(|v| v.value().is_finite());
        forces_defined &= finite_point && objective.value().is_finite();
        let (objective_n2, objective_grad) = if forces_defined {
            (objective.value(), grad(&objective))
        } else {
            (UNDEFINED_OBJECTIVE, vec![0.0; n])
        };
        let ref_index = (0..terms.len())
            .max_by(|&a, &b| {
                terms[a]
                    .det
                    .value()
                    .abs()
                    .total_cmp(&terms[b].det.value().abs())
            })
            .unwrap_or(0);
        let det_ref = terms[ref_index].det;
        let strokes = &self.robot.strokes;
        let limits = &self.robot.joint_limits.max_angle_deg;
        let mut constraints = Vec::with_capacity(terms.len() * CONSTRAINTS_PER_POINT);
        let mut constraint_grads = Vec::with_capacity(if gradients {
            terms.len() * CONSTRAINTS_PER_POINT * n
        } else {
            0
        });
        let mut row = vec![0.0; n];
        let mut push = |g: T, constraints: &mut Vec<f64>| {
            constraints.push(g.value());
            if gradients {
                g.gradient(&mut row);
                constraint_grads.extend_from_slice(&row);
            }
        };
        for t in &terms {
            let r = if det_ref.value() == 0.0 {
                -T::one()
            } else {
                t.det / det_ref
            };
            push(r + r - r * r - cast(self.det_margin), &mut constraints);
            for i in 0..4 {
                let s = cast::<T>(strokes.stroke_m[i]);
                push(
                    (t.lengths[i] - cast(strokes.min_length_m[i])) / s,
                    &mut constraints,
                );
            }
            for i in 0..4 {
                let s = cast::<T>(strokes.stroke_m[i]);
                push(
                    (cast::<T>(strokes.max_length(i)) - t.lengths[i]) / s,
                    &mut constraints,
                );
            }
            for (i, limit) in limits.iter().enumerate() {
                push(
                    t.cos_angles[i] - cast(limit.to_radians().cos()),
                    &mut constraints,
                );
            }
        }
        ProblemValues {
            objective_n2,
            objective_grad,
            constraints,
            constraint_grads,
            dets: terms.iter().map(|t| t.det.value()).collect(),
            forces_defined,
        }
    }

    /// Values only.
    pub fn values(&self, x: &[f64]) -> ProblemValues {
        self.evaluate_with(x, false)
    }

    /// Values with exact gradients (forward-mode duals).
    pub fn values_and_gradients(&self, x: &[f64]) -> ProblemValues {
        fn seeded<const N: usize>(x: &[f64]) -> Vec<DualSVec64<N>> {
            (0..N)
                .map(|i| DualSVec64::<N>::from_re(x[i]).derivative(i))
                .collect()
        }
        match self.space.dim() {
            7 => self.evaluate_with(&seeded::<7>(x), true),
            4 => self.evaluate_with(&seeded::<4>(x), true),
            d => unreachable!("design spaces have 4 or 7 variables, not {d}"),
        }
    }

    /// Number of constraints.
    pub fn constraint_count(&self) -> usize {
        self.points.len() * CONSTRAINTS_PER_POINT
    }

    /// Add constraint points (dense samples found violating by verification).
    pub fn add_points(&mut self, times: &[f64], states: &[MotionState]) {
        for (t, s) in times.iter().zip(states) {
            if !self.times.iter().any(|u| (u - t).abs() < 1e-12) {
                self.times.push(*t);
                self.points.push(*s);
            }
        }
    }
}
