//! The design problem of the paper's section 4, evaluated exactly.
//!
//! Objective (17)/(24): `Σ_k Σ_j F_kj²` over the p via points and the 4 actuators, quasi-static
//! forces with the exercise's load and friction at the exercise's velocity. Constraints at every
//! constraint point (the via points, plus dense samples added by verification), `g ≥ 0`, are
//! those of [`crate::feasibility`] — the same values the dense check judges by — with det_ref
//! the constraint-point det of largest magnitude.
//!
//! Values and exact gradients come from the same generic code, evaluated with `f64` or with
//! `num-dual` vector duals.

use super::space::DesignSpace;
use crate::error::{Error, Result};
use crate::evaluation::point_values;
use crate::feasibility::{values_of, Constraint, Limits, PointValues, Tolerance};
use crate::model::Model;
use crate::robot::Robot;
use crate::scalar::{seeded, Gradient};
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::{MotionState, Samples};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Objective scale: N² → solver units (the paper's optima are ~1e5 N²).
pub const OBJECTIVE_SCALE: f64 = 1e-5;

/// Value returned for the objective where the forces are undefined (det Φx = 0 exactly).
const UNDEFINED_OBJECTIVE: f64 = 1e12;

/// One evaluation of the problem at a design vector.
#[derive(Debug, Clone, PartialEq)]
pub struct ProblemValues {
    /// The objective `Σ F²` (N²), unscaled.
    pub objective_n2: f64,
    /// Gradient of the unscaled objective (empty without gradients).
    pub objective_grad: Vec<f64>,
    /// Constraint values, `g ≥ 0` feasible, [`DesignProblem::constraints_per_point`] per point.
    pub constraints: Vec<f64>,
    /// Constraint gradients, row-major: constraint i's gradient is
    /// `constraint_grads[i·n..(i+1)·n]` for n variables (empty without gradients).
    pub constraint_grads: Vec<f64>,
    /// det Φx at each constraint point.
    pub dets: Vec<f64>,
    /// False where a via point's forces are undefined (exactly singular), or the values are not
    /// finite.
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

    /// Values of a point that cannot be evaluated: never feasible, never better than any other.
    pub(crate) fn undefined(n: usize, m: usize, gradients: bool) -> Self {
        ProblemValues {
            objective_n2: UNDEFINED_OBJECTIVE,
            objective_grad: vec![0.0; n],
            constraints: vec![f64::NAN; m],
            constraint_grads: if gradients {
                vec![0.0; n * m]
            } else {
                Vec::new()
            },
            dets: Vec::new(),
            forces_defined: false,
        }
    }
}

/// What a design minimizes over the via points.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The paper's Σ F² (N²) at the nominal wrench, eq. (17)/(24).
    #[default]
    SumSquares,
    /// The largest actuator force (N) over the via points and limbs — the worst case over the
    /// limits' wrench box when there is one — as a smooth maximum ([`SMOOTH_MAX_WIDTH_N`]).
    WorstCase,
    /// The smallest capacity headroom (N), maximized: the smooth maximum of force − capacity
    /// (the worst case over a wrench box), minimized. Needs the robot's actuator capacity.
    Headroom,
}

impl Objective {
    /// The names the command line and JSON use.
    pub const NAMES: [&'static str; 3] = ["sum-squares", "worst-case", "headroom"];

    /// The unit of the objective's value.
    pub fn unit(&self) -> &'static str {
        match self {
            Objective::SumSquares => "N²",
            Objective::WorstCase | Objective::Headroom => "N",
        }
    }
}

impl std::str::FromStr for Objective {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "sum-squares" => Ok(Objective::SumSquares),
            "worst-case" => Ok(Objective::WorstCase),
            "headroom" => Ok(Objective::Headroom),
            other => Err(Error::input(format!(
                "objective: '{other}' is not one of {}",
                Objective::NAMES.join(", ")
            ))),
        }
    }
}

/// Width of the smooth maximum `s·ln Σ exp(m_j / s)` (N): it lies between the largest term and
/// that plus s·ln(count) (44 terms at 11 via points: at most 1.9 N above), and has exact
/// gradients (the softmax weights).
pub const SMOOTH_MAX_WIDTH_N: f64 = 0.5;

/// The smooth maximum of `terms` with its exact derivatives: `Σ w_j·m_j` plus a constant, with
/// w the softmax weights of the values.
fn smooth_max<T: Gradient>(terms: &[T]) -> T {
    let top = terms
        .iter()
        .map(|t| t.value())
        .fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return T::from_f64(top);
    }
    let weights: Vec<f64> = terms
        .iter()
        .map(|t| ((t.value() - top) / SMOOTH_MAX_WIDTH_N).exp())
        .collect();
    let z: f64 = weights.iter().sum();
    let value = top + SMOOTH_MAX_WIDTH_N * z.ln();
    let mut linear = T::zero();
    let mut linear_value = 0.0;
    for (t, w) in terms.iter().zip(&weights) {
        linear += *t * (w / z);
        linear_value += t.value() * (w / z);
    }
    linear + (value - linear_value)
}

/// The problem: robot, design space, limits, constraint points and load.
#[derive(Debug, Clone)]
pub struct DesignProblem {
    robot: Arc<Robot>,
    space: DesignSpace,
    limits: Limits,
    constraints: Vec<Constraint>,
    points: Vec<MotionState>,
    times: Vec<f64>,
    via_points: usize,
    load: ExternalLoad,
    statics: StaticsOptions,
    /// Slack required of each constraint beyond 0 (robustness to build errors); empty: none.
    offsets: Vec<f64>,
    /// What is minimized.
    objective: Objective,
    /// Per limb, the capacity the headroom objective measures from (N).
    capacity_n: [f64; 4],
}

impl DesignProblem {
    /// The problem over `space` with the objective and constraints at the `via` samples (at
    /// least one).
    pub fn new(
        robot: impl Into<Arc<Robot>>,
        space: DesignSpace,
        limits: Limits,
        via: &Samples,
        load: ExternalLoad,
        statics: StaticsOptions,
    ) -> Result<Self> {
        if via.is_empty() {
            return Err(Error::input("design problem: no via points"));
        }
        let robot = robot.into();
        robot.validate()?;
        Ok(DesignProblem {
            robot,
            space,
            constraints: limits.constraints(),
            limits,
            points: via.states.clone(),
            times: via.times.clone(),
            via_points: via.len(),
            load,
            statics,
            offsets: Vec::new(),
            objective: Objective::SumSquares,
            capacity_n: [f64::INFINITY; 4],
        })
    }

    /// The same problem minimizing `objective`; the headroom needs the robot's actuator
    /// capacity (or the limits').
    pub fn with_objective(mut self, objective: Objective) -> Result<DesignProblem> {
        if objective == Objective::Headroom {
            self.capacity_n = self
                .limits
                .capacity_n
                .or_else(|| self.robot.actuators.as_ref().map(|a| a.capacity_n))
                .ok_or_else(|| {
                    Error::input(format!(
                        "objective headroom: robot {} states no actuator capacity",
                        self.robot.name
                    ))
                })?;
        }
        self.objective = objective;
        Ok(self)
    }

    /// What is minimized.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// The paper's Σ F² (N²) at the nominal wrench over the via points of design vector `x`,
    /// whatever the objective (what `objective_N2` reports).
    pub fn sum_squares(&self, x: &[f64]) -> f64 {
        let mut p = self.via_only();
        p.objective = Objective::SumSquares;
        p.values(x).objective_n2
    }

    /// The paper's problem for an exercise: `p` via points, the robot's own limits, the
    /// paper's load F = (45, 0, −45) N, friction on.
    pub fn paper(
        robot: &Robot,
        space: DesignSpace,
        traj: &crate::trajectory::Trajectory,
        p: usize,
    ) -> Result<Self> {
        let via = crate::trajectory::via_points(traj, p)?;
        DesignProblem::new(
            robot.clone(),
            space,
            Limits::of(robot),
            &via,
            ExternalLoad::paper(),
            StaticsOptions::default(),
        )
    }

    /// The design space.
    pub fn space(&self) -> &DesignSpace {
        &self.space
    }

    /// The limits the constraints encode.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The robot.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// Times of the constraint points (s); the first [`DesignProblem::via_points`] are the via
    /// points.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// States of the constraint points.
    pub fn points(&self) -> &[MotionState] {
        &self.points
    }

    /// How many of the points are via points (they also carry the objective).
    pub fn via_points(&self) -> usize {
        self.via_points
    }

    /// Constraints at each point, in the order of [`Limits::constraints`].
    pub fn constraints_per_point(&self) -> usize {
        self.constraints.len()
    }

    /// Number of constraints.
    pub fn constraint_count(&self) -> usize {
        self.points.len() * self.constraints.len()
    }

    /// Which constraint index `i` is: its point's time and kind.
    pub fn constraint_at(&self, i: usize) -> Option<(f64, Constraint)> {
        let per = self.constraints.len();
        Some((*self.times.get(i / per)?, self.constraints[i % per]))
    }

    /// The same problem restricted to its via points.
    pub fn via_only(&self) -> DesignProblem {
        let mut p = self.clone();
        p.points.truncate(self.via_points);
        p.times.truncate(self.via_points);
        p
    }

    /// The same problem with more constraint points appended (the objective stays on the via
    /// points); points within 1e-12 s of one already present are skipped.
    pub fn with_points(&self, times: &[f64], states: &[MotionState]) -> DesignProblem {
        let mut p = self.clone();
        for (t, s) in times.iter().zip(states) {
            if !p.times.iter().any(|u| (u - t).abs() < 1e-12) {
                p.times.push(*t);
                p.points.push(*s);
            }
        }
        if !p.offsets.is_empty() {
            p.offsets.resize(p.constraint_count(), 0.0);
        }
        p
    }

    /// Require every constraint to keep `offsets[i]` of slack (one per constraint, in the
    /// order of the values); an empty vector removes them.
    pub fn set_offsets(&mut self, offsets: Vec<f64>) -> Result<()> {
        if !offsets.is_empty() && offsets.len() != self.constraint_count() {
            return Err(Error::input(format!(
                "design problem: {} offsets for {} constraints",
                offsets.len(),
                self.constraint_count()
            )));
        }
        self.offsets = offsets;
        Ok(())
    }

    /// The slack each constraint needs at `x` so that every build within `tolerance` keeps it,
    /// to first order: `kappa · Σ_j |∂g/∂p_j|·δ_j` over the 11 numbers p of the layout (exact
    /// derivatives from 11-number dual numbers), `kappa` a safety factor for curvature.
    pub fn robust_offsets(&self, x: &[f64], tolerance: &Tolerance, kappa: f64) -> Result<Vec<f64>> {
        let g = self.space.geometry(x)?;
        let gd = crate::robot::Geometry::from_array(std::array::from_fn(|i| {
            num_dual::DualSVec64::<11>::from_re(g.to_array()[i]).derivative(i)
        }));
        let model = Model::derived(self.robot.clone(), gd);
        let points: Vec<PointValues<num_dual::DualSVec64<11>>> = self
            .points
            .iter()
            .map(|s| point_values(&model, s, &self.load, &self.statics, &self.limits, false))
            .collect();
        let delta = tolerance.half_widths();
        let mut out = Vec::with_capacity(self.constraint_count());
        let mut grad = [0.0; 11];
        values_of(&self.limits, &self.constraints, &points, |_, _, v| {
            v.gradient_into(&mut grad);
            out.push(
                kappa
                    * grad
                        .iter()
                        .zip(&delta)
                        .map(|(d, w)| d.abs() * w)
                        .sum::<f64>(),
            );
        });
        Ok(out)
    }

    /// Add constraint points (dense samples found violating by verification).
    pub fn add_points(&mut self, times: &[f64], states: &[MotionState]) {
        *self = self.with_points(times, states);
    }

    fn evaluate_with<T: Gradient>(&self, x: &[T], gradients: bool) -> ProblemValues {
        let n = self.space.dim();
        let m = self.constraint_count();
        let Ok(geometry) = self.space.geometry(x) else {
            return ProblemValues::undefined(n, m, gradients);
        };
        let model = Model::derived(self.robot.clone(), geometry);
        let mut forces_defined = x.iter().all(|v| v.is_finite());
        let mut objective = T::zero();
        let mut terms: Vec<T> = Vec::new();
        let points: Vec<PointValues<T>> = self
            .points
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let via = k < self.via_points;
                let p = point_values(&model, s, &self.load, &self.statics, &self.limits, via);
                if via {
                    match (p.forces, self.objective) {
                        (Some(Some(f)), Objective::SumSquares) => objective += f.dot(&f),
                        (Some(Some(f)), o) => {
                            let worst = p.worst_forces.unwrap_or_else(|| f.map(|v| v.abs()));
                            for i in 0..4 {
                                terms.push(match o {
                                    Objective::Headroom => worst[i] - self.capacity_n[i],
                                    _ => worst[i],
                                });
                            }
                        }
                        _ => forces_defined = false,
                    }
                }
                p
            })
            .collect();
        if self.objective != Objective::SumSquares && forces_defined {
            objective = smooth_max(&terms);
        }
        forces_defined &= objective.is_finite();
        let (objective_n2, objective_grad) = if forces_defined {
            let mut g = vec![0.0; n];
            if gradients {
                objective.gradient_into(&mut g);
            }
            (objective.value(), g)
        } else {
            (UNDEFINED_OBJECTIVE, vec![0.0; n])
        };
        let mut constraints = Vec::with_capacity(m);
        let mut constraint_grads = Vec::with_capacity(if gradients { m * n } else { 0 });
        let mut row = vec![0.0; n];
        let per = self.constraints.len();
        values_of(&self.limits, &self.constraints, &points, |k, j, g| {
            let g = g - self.offsets.get(k * per + j).copied().unwrap_or(0.0);
            constraints.push(g.value());
            if gradients {
                g.gradient_into(&mut row);
                constraint_grads.extend_from_slice(&row);
            }
        });
        ProblemValues {
            objective_n2,
            objective_grad,
            constraints,
            constraint_grads,
            dets: points.iter().map(|p| p.det.value()).collect(),
            forces_defined,
        }
    }

    /// Values only.
    pub fn values(&self, x: &[f64]) -> ProblemValues {
        self.evaluate_with(x, false)
    }

    /// Values with exact gradients (forward-mode duals).
    pub fn values_and_gradients(&self, x: &[f64]) -> ProblemValues {
        if x.len() != self.space.dim() {
            return ProblemValues::undefined(self.space.dim(), self.constraint_count(), true);
        }
        match self.space.dim() {
            7 => self.evaluate_with(&seeded::<7>(x), true),
            4 => self.evaluate_with(&seeded::<4>(x), true),
            _ => self.evaluate_with(&seeded::<11>(x), true),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Geometry;
    use crate::trajectory::builtin;

    fn problem(space: DesignSpace) -> DesignProblem {
        DesignProblem::paper(&Robot::upv_3ups_rpu(), space, &builtin("tr5").unwrap(), 11).unwrap()
    }

    #[test]
    fn gradients_match_central_differences_in_every_parametrization() {
        let cf1 = Geometry::preset("cf1").unwrap();
        for space in [DesignSpace::seven(), DesignSpace::eleven()] {
            let pr = problem(space.clone());
            let x = space.project(&cf1).unwrap();
            let v = pr.values_and_gradients(&x);
            assert_eq!(v.constraints.len(), 11 * 13);
            let plain = pr.values(&x);
            for (a, b) in plain.constraints.iter().zip(&v.constraints) {
                assert!((a - b).abs() < 1e-12, "{a} vs {b}");
            }
            for j in 0..x.len() {
                let h = 1e-6;
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[j] += h;
                xm[j] -= h;
                let (vp, vm) = (pr.values(&xp), pr.values(&xm));
                let fd = (vp.objective_n2 - vm.objective_n2) / (2.0 * h);
                let tol = 1e-5 * v.objective_grad[j].abs().max(1.0);
                assert!((fd - v.objective_grad[j]).abs() < tol, "objective, var {j}");
                for i in [0, 5, 9, 30, 142] {
                    let fd = (vp.constraints[i] - vm.constraints[i]) / (2.0 * h);
                    let g = v.constraint_gradient(i)[j];
                    assert!(
                        (fd - g).abs() < 1e-6 * g.abs().max(1.0),
                        "constraint {i}, var {j}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_smooth_maximum_lies_within_its_width_of_the_maximum_and_its_gradient_is_exact() {
        let terms = [3.0, 7.5, 7.2, -1.0, 7.49];
        let j = smooth_max(&terms);
        assert!(j >= 7.5 && j <= 7.5 + SMOOTH_MAX_WIDTH_N * (terms.len() as f64).ln());
        // The wide terms apart: the maximum itself, to e^{-2·(Δ/s)}.
        let apart = smooth_max(&[100.0, 10.0, 0.0]);
        assert!((apart - 100.0).abs() < 1e-12);
        // Other objectives: values and exact gradients against central differences, with and
        // without a wrench box (whose worst case enters the terms).
        let cf1 = Geometry::preset("cf1").unwrap();
        for b in [
            None,
            Some(
                crate::wrench::WrenchBox::new(
                    [40.0, 0.0, 40.0, 2.0, 2.0, 2.0],
                    crate::wrench::WrenchFrame::Platform,
                )
                .unwrap(),
            ),
        ] {
            for objective in [Objective::WorstCase, Objective::Headroom] {
                let robot = Robot::upv_3ups_rpu();
                let tr5 = builtin("tr5").unwrap();
                let mut limits = Limits::of(&robot);
                limits.wrench_box = b.clone();
                let pr = DesignProblem::new(
                    robot.clone(),
                    DesignSpace::seven(),
                    limits,
                    &crate::trajectory::via_points(&tr5, 11).unwrap(),
                    ExternalLoad::paper(),
                    StaticsOptions::default(),
                )
                .unwrap()
                .with_objective(objective)
                .unwrap();
                let x = DesignSpace::seven().project(&cf1).unwrap();
                let v = pr.values_and_gradients(&x);
                assert!((pr.values(&x).objective_n2 - v.objective_n2).abs() < 1e-9);
                for j in 0..x.len() {
                    let h = 1e-6;
                    let (mut xp, mut xm) = (x.clone(), x.clone());
                    xp[j] += h;
                    xm[j] -= h;
                    let fd =
                        (pr.values(&xp).objective_n2 - pr.values(&xm).objective_n2) / (2.0 * h);
                    let g = v.objective_grad[j];
                    assert!(
                        (fd - g).abs() < 1e-4 * g.abs().max(1.0),
                        "{objective:?} box {} var {j}: {fd} against {g}",
                        b.is_some()
                    );
                }
                // The value is the smooth maximum of what it says.
                let direct = pr.via_only();
                let mut top = f64::NEG_INFINITY;
                let model = Model::derived(
                    pr.robot().clone(),
                    DesignSpace::seven().geometry(&x).unwrap(),
                );
                for s in &direct.points {
                    let p = point_values(&model, s, &pr.load, &pr.statics, &pr.limits, true);
                    let f = p.forces.unwrap().unwrap();
                    let worst = p.worst_forces.unwrap_or_else(|| f.map(|v| v.abs()));
                    for i in 0..4 {
                        let cap = robot.actuators.as_ref().unwrap().capacity_n[i];
                        top = top.max(match objective {
                            Objective::Headroom => worst[i] - cap,
                            _ => worst[i],
                        });
                    }
                }
                assert!(
                    v.objective_n2 >= top
                        && v.objective_n2 <= top + SMOOTH_MAX_WIDTH_N * 44f64.ln()
                );
            }
        }
        // The headroom needs a capacity.
        let mut bare = Robot::upv_3ups_rpu();
        bare.actuators = None;
        let pr = DesignProblem::paper(&bare, DesignSpace::seven(), &builtin("tr1").unwrap(), 11)
            .unwrap();
        assert!(pr.clone().with_objective(Objective::Headroom).is_err());
        assert!(pr.with_objective(Objective::WorstCase).is_ok());
        assert_eq!(
            "worst-case".parse::<Objective>().unwrap(),
            Objective::WorstCase
        );
        assert!("max".parse::<Objective>().is_err());
    }

    #[test]
    fn bad_vectors_are_never_feasible_and_problems_need_points() {
        let pr = problem(DesignSpace::seven());
        let v = pr.values(&[0.3, 0.2]);
        assert!(v.max_violation().is_infinite() && !v.forces_defined);
        assert!(pr.values_and_gradients(&[f64::NAN; 7]).max_violation() > 0.0);
        assert_eq!(
            pr.constraint_at(13),
            Some((pr.times()[1], Constraint::Singularity))
        );
        let robot = Robot::upv_3ups_rpu();
        let e = DesignProblem::new(
            robot.clone(),
            DesignSpace::seven(),
            Limits::of(&robot),
            &Samples::default(),
            ExternalLoad::paper(),
            StaticsOptions::default(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("no via points"));
    }
}
