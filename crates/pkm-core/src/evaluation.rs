//! Everything the tool reports about one pose of one layout: the shared evaluation that `pkm
//! pose`, the trajectory check, the report and the optimizer's verification read.

use crate::dynamics::{inertial_forces, Dynamics};
use crate::error::Result;
use crate::feasibility::{Constraint, Limits, PointValues};
use crate::kinematics::Pose;
use crate::linalg::mat4_tr_vec;
use crate::linalg::{det_adjugate4, mat4_vec};
use crate::model::Model;
use crate::robot::Geometry;
use crate::scalar::Scalar;
use crate::singularity::{ots_angle, ots_from_adjugate, OtsIndex};
use crate::statics::{
    actuator_powers, forces_from_demand, forces_with_adjugate, generalized_forces, ExternalLoad,
    PoseMotion, StaticsOptions,
};
use crate::trajectory::MotionState;
use crate::wrench::{
    attaining_offset, force_sensitivities, worst_case_forces, WrenchBox, WrenchFrame,
};
use nalgebra::{Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Below this ratio of |det Φx| to Hadamard's bound (the product of the row norms) a pose counts
/// as numerically singular and its forces as undefined.
pub const SINGULAR_RATIO: f64 = 1e-12;

/// The evaluation of one pose (f64). Vectors serialize as arrays; `jacobian` as its 16 entries
/// column by column.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PoseEvaluation {
    /// The pose (m, rad).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose,
    /// Actuator lengths q (m).
    #[serde(rename = "q")]
    #[schemars(with = "[f64; 4]")]
    pub lengths: Vector4<f64>,
    /// Forward Jacobian Φx.
    #[schemars(with = "[f64; 16]")]
    pub jacobian: Matrix4<f64>,
    /// det Φx.
    pub det: f64,
    /// OTS angle index.
    pub ots: OtsIndex,
    /// Angle of each limb to the platform normal (deg).
    pub joint_angles_deg: [f64; 4],
    /// cos of each joint angle (u·n), what the joint-angle constraint reads.
    pub cos_joint_angles: [f64; 4],
    /// Unit limb axes u_i (fixed frame).
    #[schemars(with = "[[f64; 3]; 4]")]
    pub axes: [Vector3<f64>; 4],
    /// Actuator velocities q̇ (m/s).
    #[serde(rename = "qdot")]
    #[schemars(with = "[f64; 4]")]
    pub actuator_velocities: Vector4<f64>,
    /// Quasi-static actuator forces (N); `None` at a numerically singular pose.
    #[serde(rename = "forces_N")]
    #[schemars(with = "Option<[f64; 4]>")]
    pub forces: Option<Vector4<f64>>,
    /// Actuator powers f·q̇ (W); `None` with the forces.
    #[serde(rename = "power_W")]
    #[schemars(with = "Option<[f64; 4]>")]
    pub powers: Option<Vector4<f64>>,
    /// The share of each actuator force that the bodies' inertia asks, Φx⁻ᵀ·Q_in (N): part of
    /// `forces` under full dynamics, left out of them under the quasi-static model. `None` with
    /// the forces.
    #[serde(
        rename = "inertial_forces_N",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    #[schemars(with = "Option<[f64; 4]>")]
    pub inertial_forces: Option<Vector4<f64>>,
    /// The worst forces over a wrench box, when one was given (and the forces are defined).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_case: Option<WorstCase>,
}

/// The worst actuator forces over a wrench box at one pose (see [`crate::wrench`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WorstCase {
    /// The largest |f_i| over the box, per limb (N).
    #[serde(rename = "forces_N")]
    pub forces_n: [f64; 4],
    /// Per limb, the offset from the nominal wrench that attains it: the wrench by the patient
    /// on the platform, in the box's frame (Fx, Fy, Fz in N at the load's point, Tx, Ty, Tz in
    /// N·m).
    pub attaining_offsets: [[f64; 6]; 4],
    /// ∂f_i/∂w_k: row i a limb, column k a wrench component (N per N, N per N·m).
    pub sensitivities: [[f64; 6]; 4],
}

/// The worst case of nominal forces `f0` at a pose over box `b`.
fn worst_case_of(
    kin: &crate::kinematics::PoseKinematics<f64>,
    det: f64,
    adj: &Matrix4<f64>,
    f0: &Vector4<f64>,
    b: &WrenchBox,
    point: [f64; 3],
) -> WorstCase {
    let s = force_sensitivities(kin, det, adj, b.frame, point);
    WorstCase {
        forces_n: worst_case_forces(f0, &s, b).into(),
        attaining_offsets: std::array::from_fn(|i| attaining_offset(f0, &s, b, i)),
        sensitivities: s,
    }
}

/// The point the box's forces act at: the load's point, or the platform origin where the
/// exercise's own wrench (a force file's, about the origin) replaces the load.
fn box_point(load: &ExternalLoad, frame: WrenchFrame, exercise_wrench: bool) -> [f64; 3] {
    match frame {
        WrenchFrame::Platform if !exercise_wrench => load.point_m,
        _ => [0.0; 3],
    }
}

impl Model {
    /// Evaluate `pose` moving at `pose_rate` under `load`.
    #[inline]
    pub fn evaluate(
        &self,
        pose: &Pose,
        pose_rate: &Pose,
        load: &ExternalLoad,
        opts: &StaticsOptions,
    ) -> Result<PoseEvaluation> {
        self.evaluate_with(pose, pose_rate, load, None, opts)
    }

    /// Evaluate an exercise's state: its pose and velocity, under its own wrench when it carries
    /// one (a force file), else under `load`.
    #[inline]
    pub fn evaluate_state(
        &self,
        state: &MotionState,
        load: &ExternalLoad,
        opts: &StaticsOptions,
    ) -> Result<PoseEvaluation> {
        self.evaluate_state_over(state, load, opts, None)
    }

    /// [`Model::evaluate`] with the patient's wrench (fixed-frame axes, about the platform
    /// origin), when given, in place of `load`.
    #[inline]
    pub fn evaluate_with(
        &self,
        pose: &Pose,
        pose_rate: &Pose,
        load: &ExternalLoad,
        wrench: Option<&[f64; 6]>,
        opts: &StaticsOptions,
    ) -> Result<PoseEvaluation> {
        self.evaluate_over(
            pose,
            &PoseMotion::steady(*pose_rate),
            load,
            wrench,
            opts,
            None,
        )
    }

    /// [`Model::evaluate_with`] at a pose moving with rate and acceleration `motion`.
    #[inline]
    pub fn evaluate_motion(
        &self,
        pose: &Pose,
        motion: &PoseMotion<f64>,
        load: &ExternalLoad,
        wrench: Option<&[f64; 6]>,
        opts: &StaticsOptions,
        b: Option<&WrenchBox>,
    ) -> Result<PoseEvaluation> {
        self.evaluate_over(pose, motion, load, wrench, opts, b)
    }

    /// An exercise's state as [`Model::evaluate_state`], with the worst forces over the wrench
    /// box `b` when one is given (from the same adjugate).
    #[inline]
    pub fn evaluate_state_over(
        &self,
        state: &MotionState,
        load: &ExternalLoad,
        opts: &StaticsOptions,
        b: Option<&WrenchBox>,
    ) -> Result<PoseEvaluation> {
        let motion = PoseMotion {
            rate: state.velocity,
            acceleration: state.acceleration,
        };
        self.evaluate_over(&state.pose, &motion, load, state.wrench.as_ref(), opts, b)
    }

    #[inline]
    fn evaluate_over(
        &self,
        pose: &Pose,
        motion: &PoseMotion<f64>,
        load: &ExternalLoad,
        wrench: Option<&[f64; 6]>,
        opts: &StaticsOptions,
        b: Option<&WrenchBox>,
    ) -> Result<PoseEvaluation> {
        let k = self.checked_kinematics(pose)?;
        let qdot = mat4_vec(&k.jacobian, &motion.rate);
        let (det, adj) = det_adjugate4(&k.jacobian);
        // Q_in is computed whatever the model, so that a quasi-static answer can say how much
        // inertia it left out; at rest it is zero.
        let at_rest = motion.rate == Pose::zeros() && motion.acceleration == Pose::zeros();
        let q_in = if at_rest {
            Vector4::zeros()
        } else {
            inertial_forces(
                self.robot(),
                &k,
                &motion.rate,
                &motion.acceleration,
                opts.payload,
            )
        };
        let quasi_static = StaticsOptions {
            dynamics: Dynamics::QuasiStatic,
            ..*opts
        };
        let forces = checked_forces(
            self.robot(),
            &k.jacobian,
            det,
            &adj,
            &motion.rate,
            opts,
            || {
                let demand =
                    generalized_forces(self.robot(), &k, motion, load, wrench, &quasi_static)
                        .actuation_demand();
                match opts.dynamics {
                    Dynamics::QuasiStatic => demand,
                    Dynamics::Full => demand + q_in,
                }
            },
        );
        Ok(PoseEvaluation {
            pose: *pose,
            lengths: k.lengths,
            jacobian: k.jacobian,
            det,
            ots: ots_from_adjugate(&adj),
            joint_angles_deg: {
                let [a, b, c, d] = k.joint_angles();
                [
                    a.to_degrees(),
                    b.to_degrees(),
                    c.to_degrees(),
                    d.to_degrees(),
                ]
            },
            cos_joint_angles: k.cos_joint_angles(),
            axes: k.axes,
            actuator_velocities: qdot,
            powers: forces.map(|f| actuator_powers(&f, &qdot)),
            inertial_forces: forces.map(|_| mat4_tr_vec(&adj, &q_in) / det),
            worst_case: match (b, forces) {
                (Some(b), Some(f0)) => {
                    let point = box_point(load, b.frame, wrench.is_some());
                    Some(worst_case_of(&k, det, &adj, &f0, b, point))
                }
                _ => None,
            },
            forces,
        })
    }
}

/// The forces as the dense check reports them, from Φx, its det and adjugate and the demand
/// ∇ₓV − Q_ext: `None` at a numerically singular pose (|det| tiny against Hadamard's bound, the
/// product of the row norms) or where they are not finite.
pub(crate) fn checked_forces(
    robot: &crate::robot::Robot,
    jacobian: &Matrix4<f64>,
    det: f64,
    adj: &Matrix4<f64>,
    pose_rate: &Pose,
    opts: &StaticsOptions,
    demand: impl FnOnce() -> Vector4<f64>,
) -> Option<Vector4<f64>> {
    // The rows of Φx are short (unit limb axes, lever arms under a metre): only a tiny det
    // needs the bound.
    let singular = det.abs() < 1e-9
        && det.abs() <= SINGULAR_RATIO * (0..4).map(|i| jacobian.row(i).norm()).product::<f64>();
    if singular || det == 0.0 || !det.is_finite() {
        return None;
    }
    forces_from_demand(robot, jacobian, det, adj, &demand(), pose_rate, opts)
        .filter(|f| f.iter().all(|v| v.is_finite()))
}

/// What the constraints read at a pose of a model over any number type: the per-point half of
/// the one definition of feasibility. Forces are computed when `forces` is set (the objective
/// or a force cap needs them), the OTS angle when the limits need it.
pub fn point_values<T: Scalar>(
    model: &Model<T>,
    state: &MotionState,
    load: &ExternalLoad,
    statics: &StaticsOptions,
    limits: &Limits,
    forces: bool,
) -> PointValues<T> {
    let pose = state.pose.map(T::from_f64);
    let kin = model.kinematics(&pose);
    let (det, adj) = det_adjugate4(&kin.jacobian);
    let forces = (forces || limits.needs_forces()).then(|| {
        let motion = PoseMotion {
            rate: state.velocity.map(T::from_f64),
            acceleration: state.acceleration.map(T::from_f64),
        };
        let wrench = state.wrench.map(|w| w.map(T::from_f64));
        forces_with_adjugate(
            model.robot(),
            &kin,
            det,
            &adj,
            &motion,
            load,
            wrench.as_ref(),
            statics,
        )
        .filter(|f| f.iter().all(|v| v.is_finite()))
    });
    let worst_forces = match (&limits.wrench_box, forces) {
        (Some(b), Some(Some(f0))) => {
            let point = box_point(load, b.frame, state.wrench.is_some());
            let s = force_sensitivities(&kin, det, &adj, b.frame, point);
            Some(worst_case_forces(&f0, &s, b))
        }
        _ => None,
    };
    PointValues {
        det,
        lengths: kin.lengths,
        cos_joint_angles: kin.cos_joint_angles(),
        ots_angle: if limits.needs_ots() {
            ots_angle(&adj)
        } else {
            None
        },
        forces,
        worst_forces,
    }
}

impl PoseEvaluation {
    /// What the constraints read at this pose.
    pub fn point_values(&self) -> PointValues<f64> {
        PointValues {
            det: self.det,
            lengths: self.lengths,
            cos_joint_angles: self.cos_joint_angles,
            ots_angle: Some(self.ots.min_deg.to_radians()),
            forces: Some(self.forces),
            worst_forces: self.worst_case.map(|w| Vector4::from(w.forces_n)),
        }
    }

    /// The constraints this pose violates on its own. Alone, a pose is its own det_ref: it
    /// violates the singularity constraint when it is numerically singular (forces undefined).
    pub fn violated(&self, limits: &Limits) -> Vec<Constraint> {
        let p = self.point_values();
        limits
            .constraints()
            .into_iter()
            .filter(|c| match c {
                Constraint::Singularity => self.forces.is_none(),
                _ => c.value(limits, &p, self.det) < 0.0,
            })
            .collect()
    }

    /// Base universal-joint angles (q_i1, q_i2) of limbs 1-3 and q41 of limb 4 (deg), from the
    /// limb axes u = (cos q1·sin q2, −cos q2, sin q1·sin q2) and u4 = (−sin q41, 0, cos q41).
    pub fn base_joint_angles_deg(&self) -> ([[f64; 2]; 3], f64) {
        let ups = [0, 1, 2].map(|i| {
            let u = self.axes[i];
            let s = u.x.hypot(u.z);
            [u.z.atan2(u.x).to_degrees(), s.atan2(-u.y).to_degrees()]
        });
        let u4 = self.axes[3];
        (ups, (-u4.x).atan2(u4.z).to_degrees())
    }

    /// A robot's near-singular test (see [`crate::singularity::LabCriterion`]).
    pub fn near_singular_by(&self, c: &crate::singularity::LabCriterion) -> bool {
        c.near_singular(self.ots.min_deg, self.det.abs())
    }

    /// Per limb: how far the length lies outside its limits (m; negative below, positive above,
    /// 0 inside).
    pub fn stroke_excess(&self, limits: &Limits) -> [f64; 4] {
        std::array::from_fn(|i| {
            let q = self.lengths[i];
            if q < limits.min_length(i) {
                q - limits.min_length(i)
            } else if q > limits.max_length(i) {
                q - limits.max_length(i)
            } else {
                0.0
            }
        })
    }

    /// Per limb: how far the joint angle exceeds its limit (deg, 0 when within).
    pub fn angle_excess(&self, limits: &Limits) -> [f64; 4] {
        std::array::from_fn(|i| (self.joint_angles_deg[i] - limits.max_joint_angle(i)).max(0.0))
    }
}

/// Base universal-joint angles, as `pkm pose` reports them (deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BaseJointAngles {
    /// (q_i1, q_i2) of the UPS limbs 1-3.
    pub ups: [[f64; 2]; 3],
    /// q41 of the RPU limb.
    pub rpu_q41: f64,
}

/// The report of one pose (`pkm pose --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PoseReport {
    /// The layout's name.
    pub geometry_label: String,
    /// The layout's 11 numbers (m, rad).
    pub geometry: Geometry,
    /// The pose (m, rad).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose,
    /// Its rate (m/s, rad/s).
    #[schemars(with = "[f64; 4]")]
    pub velocity: Pose,
    /// Actuator lengths (m).
    #[schemars(with = "[f64; 4]")]
    pub q: Vector4<f64>,
    /// Actuator velocities (m/s).
    #[schemars(with = "[f64; 4]")]
    pub qdot: Vector4<f64>,
    /// det Φx.
    pub det: f64,
    /// Smallest OTS angle (deg).
    pub ots_min_deg: f64,
    /// Its limb pair.
    pub ots_pair: [usize; 2],
    /// The lab controller's near-singular test.
    pub near_singular: bool,
    /// Joint angles (deg).
    pub joint_angles_deg: [f64; 4],
    /// Their limits (deg).
    pub joint_angle_limits_deg: [f64; 4],
    /// Base universal-joint angles (deg).
    pub base_joint_angles_deg: BaseJointAngles,
    /// Length outside the stroke per limb (m, signed; 0 inside).
    pub stroke_excess_m: [f64; 4],
    /// Joint angle over its limit per limb (deg, 0 within).
    pub angle_excess_deg: [f64; 4],
    /// The constraints violated at this pose.
    pub violated: Vec<Constraint>,
    /// Quasi-static actuator forces (N), null at a singular pose.
    #[serde(rename = "forces_N")]
    #[schemars(with = "Option<[f64; 4]>")]
    pub forces_n: Option<Vector4<f64>>,
    /// Actuator powers (W), null with the forces.
    #[serde(rename = "power_W")]
    #[schemars(with = "Option<[f64; 4]>")]
    pub power_w: Option<Vector4<f64>>,
    /// What the forces are (or why they are missing).
    pub forces_note: String,
    /// The force model the forces come from.
    pub dynamics: Dynamics,
    /// Its acceleration (m/s², rad/s²).
    #[schemars(with = "[f64; 4]")]
    pub acceleration: Pose,
    /// Per limb, the force the bodies' inertia asks (N): included in `forces_N` under full
    /// dynamics, left out under the quasi-static model. Null with the forces.
    #[serde(rename = "inertial_forces_N")]
    #[schemars(with = "Option<[f64; 4]>")]
    pub inertial_forces_n: Option<Vector4<f64>>,
    /// Per limb, |inertial force| / |force| (the force under full dynamics); null with the
    /// forces or where a force is zero.
    pub inertial_share: Option<[Option<f64>; 4]>,
    /// Kinetic energy of every moving body (J).
    #[serde(rename = "kinetic_energy_J")]
    pub kinetic_energy_j: f64,
    /// Potential energy of every moving body in gravity (J, zero at the fixed frame's origin
    /// height).
    #[serde(rename = "potential_energy_J")]
    pub potential_energy_j: f64,
    /// The wrench box the worst case is taken over, when one was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_box: Option<WrenchBox>,
    /// The worst forces over it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_case: Option<WorstCase>,
    /// Per limb, the actuator's capacity minus |force| (N; the worst case over a box), when
    /// the robot states a capacity.
    #[serde(
        rename = "force_headroom_N",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub force_headroom_n: Option<[f64; 4]>,
}

impl PoseReport {
    /// The report of `eval` on `model` under `limits`, its forces from the force model
    /// `dynamics` (the energies are added by [`PoseReport::add_energies`]).
    pub fn new(
        model: &Model,
        eval: &PoseEvaluation,
        velocity: &Pose,
        limits: &Limits,
        dynamics: Dynamics,
    ) -> Self {
        let (ups, rpu_q41) = eval.base_joint_angles_deg();
        PoseReport {
            geometry_label: model.label().to_string(),
            geometry: *model.geometry(),
            pose: eval.pose,
            velocity: *velocity,
            q: eval.lengths,
            qdot: eval.actuator_velocities,
            det: eval.det,
            ots_min_deg: eval.ots.min_deg,
            ots_pair: eval.ots.pair,
            near_singular: eval
                .near_singular_by(&model.robot().near_singular_for(model.geometry())),
            joint_angles_deg: eval.joint_angles_deg,
            joint_angle_limits_deg: std::array::from_fn(|i| limits.max_joint_angle(i)),
            base_joint_angles_deg: BaseJointAngles { ups, rpu_q41 },
            stroke_excess_m: eval.stroke_excess(limits),
            angle_excess_deg: eval.angle_excess(limits),
            violated: eval.violated(limits),
            forces_n: eval.forces,
            power_w: eval.powers,
            forces_note: if eval.forces.is_none() {
                "undefined: Φx is singular at this pose".into()
            } else {
                match dynamics {
                    Dynamics::QuasiStatic => "quasi-static".into(),
                    Dynamics::Full => "full inverse dynamics".into(),
                }
            },
            dynamics,
            acceleration: Pose::zeros(),
            inertial_forces_n: eval.inertial_forces,
            inertial_share: match (eval.forces, eval.inertial_forces) {
                (Some(f), Some(fi)) => Some(std::array::from_fn(|i| {
                    let total = match dynamics {
                        Dynamics::Full => f[i],
                        Dynamics::QuasiStatic => f[i] + fi[i],
                    };
                    (total != 0.0).then(|| fi[i].abs() / total.abs())
                })),
                _ => None,
            },
            kinetic_energy_j: 0.0,
            potential_energy_j: 0.0,
            wrench_box: limits.wrench_box.clone(),
            worst_case: eval.worst_case,
            force_headroom_n: match (&model.robot().actuators, eval.forces) {
                (Some(a), Some(f)) => {
                    let judged = eval.worst_case.map_or(f.abs().into(), |w| w.forces_n);
                    Some(std::array::from_fn(|i| a.capacity_n[i] - judged[i]))
                }
                _ => None,
            },
        }
    }
}

impl PoseReport {
    /// Add the state's acceleration and the bodies' kinetic and potential energies.
    pub fn add_energies(&mut self, model: &Model, state: &MotionState, opts: &StaticsOptions) {
        let k = model.kinematics(&state.pose);
        self.acceleration = state.acceleration;
        self.kinetic_energy_j =
            crate::dynamics::kinetic_energy(model.robot(), &k, &state.velocity, opts.payload);
        self.potential_energy_j = crate::statics::potential_energy(model.robot(), &k, opts);
    }
}

/// One assembly mode of [`crate::forward::all_modes`] with feasibility's verdict on its joint
/// angles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JudgedMode {
    /// The solution.
    #[serde(flatten)]
    pub solution: crate::forward::ModeSolution,
    /// Every joint angle within the limits given.
    pub within_limits: bool,
}

/// Every assembly mode for four lengths (`pkm fk --all --json`), each judged against the limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JudgedModes {
    /// The solutions, by decreasing zm.
    pub solutions: Vec<JudgedMode>,
    /// True when the whole pose box was resolved: the list is every solution.
    pub complete: bool,
    /// The solution (index in `solutions`) Newton reaches from a level start.
    pub level_start: Option<usize>,
    /// Boxes examined.
    pub boxes: usize,
}

impl JudgedModes {
    /// Judge every mode's joint angles against `limits`.
    pub fn of(model: &Model, modes: crate::forward::AllModes, limits: &Limits) -> JudgedModes {
        JudgedModes {
            solutions: modes
                .solutions
                .into_iter()
                .map(|solution| JudgedMode {
                    within_limits: limits
                        .joint_angles_within(&model.kinematics(&solution.pose).cos_joint_angles()),
                    solution,
                })
                .collect(),
            complete: modes.complete,
            level_start: modes.level_start,
            boxes: modes.boxes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cf1_check_values_through_the_model() {
        let m = Model::preset("cf1").unwrap();
        let e = m
            .evaluate(
                &Pose::new(0.0, 0.70, 0.0, 0.0),
                &Pose::zeros(),
                &ExternalLoad::none(),
                &StaticsOptions::default(),
            )
            .unwrap();
        let f = e.forces.unwrap();
        for (a, b) in f.iter().zip([21.82, 33.91, -49.35, 139.18]) {
            assert!((a - b).abs() < 0.01, "{f:?}");
        }
        assert!((e.det - 0.0273146).abs() < 1e-6);
        assert!((e.ots.min_deg - 3.53).abs() < 0.01);
        // det 0.0273 and OTS 3.53° clear the lab's 0.015 and 2°; CF0 at Tr1's crossing does not.
        let lab = m.robot().near_singular;
        assert!(!e.near_singular_by(&lab));
        let cf0 = Model::preset("cf0").unwrap();
        let at_crossing = cf0
            .evaluate(
                &Pose::new(0.0, 0.72, 0.0, 0.0),
                &Pose::zeros(),
                &ExternalLoad::none(),
                &StaticsOptions::default(),
            )
            .unwrap();
        assert!(at_crossing.det.abs() < 1e-12 && at_crossing.near_singular_by(&lab));
        let limits = Limits::of(m.robot());
        assert!(e.violated(&limits).is_empty());
        let json = serde_json::to_string(&e).unwrap();
        let back: PoseEvaluation = serde_json::from_str(&json).unwrap();
        assert_eq!(back, e);
    }

    #[test]
    fn exactly_singular_pose_has_no_forces() {
        let m = Model::preset("cf0").unwrap();
        let e = m
            .evaluate(
                &Pose::new(0.0, 0.70, 0.0, 0.0),
                &Pose::zeros(),
                &ExternalLoad::paper(),
                &StaticsOptions::default(),
            )
            .unwrap();
        assert!(e.det.abs() < 1e-12);
        assert!(e.forces.is_none() && e.powers.is_none());
        assert!(e.ots.min_deg < 1e-6);
        let limits = Limits::of(m.robot());
        assert!(e.violated(&limits).contains(&Constraint::Singularity));
    }
}
