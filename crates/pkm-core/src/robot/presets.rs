//! The built-in robots: the UPV lab's 3UPS-RPU (the paper's robot) and its second prototype,
//! `robot_5p`.
//!
//! Physical data come from the lab controller's configuration
//! (`src/pr_bringup/config/config_params.yaml` of the lab's ROS 2 repository): per body the mass,
//! the centre of mass and the inertia about it ([`Body::from_lab`]), the stroke limits `q_lim`
//! and the hole configurations. The actuator capacity follows from the controller's force-to-voltage
//! factors (28.4628 N/V on limbs 1-3, 246.6779 N/V on limb 4) and its ±5 V clamp.

use super::defaults::{lab_capacity_n, upv_3ups_rpu_actuators, upv_3ups_rpu_layouts, SOURCE};
use super::description::{
    Actuators, Body, Friction, JointLimits, Layouts, MassModel, ProfileNotes, Robot, Strokes,
};
use crate::error::{Error, Result};

/// Names of the built-in robot presets.
pub const ROBOT_PRESETS: &[&str] = &["upv-3ups-rpu", "upv-5p"];

/// Limb 4's rod inertia from the lab's order (limb along y) to pkm's (limb along z): y and z
/// swapped.
pub(crate) fn rpu_rod_inertia_from_lab(i: [f64; 6]) -> [f64; 6] {
    let [xx, xy, xz, yy, yz, zz] = i;
    [xx, xz, xy, zz, yz, yy]
}

fn friction() -> Friction {
    Friction {
        coulomb_n: [10.0, 10.0, 10.0, 20.0],
        viscous_n_s_per_m: [50.0, 50.0, 50.0, 100.0],
        assumed: true,
        note: "assumed: the identified coefficients are not published".into(),
    }
}

/// The 3UPS-RPU: CAD bodies with their inertia, the lab's strokes, the paper's joint limits.
pub fn upv_3ups_rpu() -> Robot {
    let lab = |p: [f64; 10]| Body::from_lab(p);
    Robot {
        name: "upv-3ups-rpu".into(),
        description: format!(
            "UPV 3UPS-RPU knee rehabilitation robot: CAD masses, centres of mass and inertia, \
             lab stroke limits (0.28 m strokes), actuator capacity from the controller's ±5 V \
             clamp; from {SOURCE}"
        ),
        gravity_m_s2: [0.0, 0.0, -9.81],
        strokes: Strokes {
            min_length_m: [0.6537, 0.6474, 0.6502, 0.5490],
            stroke_m: [0.28; 4],
            provisional: false,
            note: format!("q_lim of robot_3ups_rpu in {SOURCE}"),
        },
        joint_limits: JointLimits {
            max_angle_deg: [45.0; 4],
            paper_deg: [45.0; 4],
            lab_deg: [38.0, 38.0, 38.0, 90.0],
        },
        mass: MassModel {
            ups_cylinders: [
                lab([
                    8.57287, -0.03389, 0.00102, 0.19460, 0.17087, -0.00050, 0.01739, 0.18719,
                    0.00007, 0.02096,
                ]),
                lab([
                    8.57287, 0.03389, -0.00102, 0.19460, 0.17087, -0.00050, -0.01739, 0.18719,
                    -0.00007, 0.02096,
                ]),
                lab([
                    8.57287, 0.03389, -0.00102, 0.19460, 0.17087, -0.00050, -0.01739, 0.18719,
                    -0.00007, 0.02096,
                ]),
            ],
            ups_rod: lab([
                0.86261, 0.0, 0.0, -0.26250, 0.02278, 0.0, 0.0, 0.02278, 0.0, 0.00004,
            ]),
            rpu_cylinder: lab([
                8.81275, 0.00098, 0.01742, 0.13758, 0.09592, 0.00044, 0.00021, 0.08853, -0.00208,
                0.01168,
            ]),
            rpu_rod_mass_kg: 1.73524,
            rpu_rod_offset_m: 0.15148,
            rpu_rod_inertia_kg_m2: Some(rpu_rod_inertia_from_lab([
                0.03115, 0.0, 0.0, 0.00056, 0.0, 0.03091,
            ])),
            platform: lab([
                9.82033, 0.00393, -0.00181, 0.03710, 0.26398, 0.01131, 0.00083, 0.21707, -0.00038,
                0.47887,
            ]),
            boot: Body::point(2.2816, [0.1201, 0.0007, 0.0453]),
        },
        friction: friction(),
        profiles: ProfileNotes::default(),
        layouts: upv_3ups_rpu_layouts(),
        near_singular: crate::singularity::LabCriterion::default(),
        near_singular_by_layout: upv_3ups_rpu_near_singular_by_layout(),
        near_singular_source: "the lab controller's sing.yaml (robot_3ups_rpu): lmin_FJac 0.015 \
                               for every configuration but CF3 (0.005), lmin_Ang_OTS 2°"
            .into(),
        actuators: upv_3ups_rpu_actuators(),
        calibration: None,
        seat: None,
    }
}

/// The 3UPS-RPU controller's per-configuration near-singular settings where they differ from
/// its 0.015 / 2°: CF3's `lmin_FJac` is 0.005 (`sing.yaml`).
pub(crate) fn upv_3ups_rpu_near_singular_by_layout(
) -> std::collections::BTreeMap<String, crate::singularity::LabCriterion> {
    std::collections::BTreeMap::from([(
        "cf3".to_string(),
        crate::singularity::LabCriterion {
            min_abs_det: 0.005,
            ..crate::singularity::LabCriterion::default()
        },
    )])
}

/// The 5p's hole configurations CF1-CF8 (it has no CF0): R1 = 0.5 m, R4 = 0.15 m,
/// r1 = r2 = r3 = 0.3 m, α2 = α3 = 10° in all.
pub(crate) fn upv_5p_layouts() -> Layouts {
    let cf =
        |r2: f64, r3: f64, b2: f64, b3: f64| [0.5, r2, r3, 0.15, b2, b3, 0.3, 0.3, 0.3, 10.0, 10.0];
    Layouts {
        default: "cf1".into(),
        // The paper's 7 variables need R1 = R2 = R3: CF2 is the first such configuration.
        design_start: "cf2".into(),
        hole_configs_deg: [
            ("cf1", cf(0.45, 0.45, 70.0, 70.0)),
            ("cf2", cf(0.5, 0.5, 100.0, 100.0)),
            ("cf3", cf(0.5, 0.5, 110.0, 110.0)),
            ("cf4", cf(0.4, 0.5, 120.0, 60.0)),
            ("cf5", cf(0.35, 0.35, 90.0, 90.0)),
            ("cf6", cf(0.5, 0.5, 100.0, 100.0)),
            ("cf7", cf(0.5, 0.5, 120.0, 120.0)),
            ("cf8", cf(0.45, 0.4, 90.0, 90.0)),
        ]
        .into_iter()
        .map(|(n, v)| (n.to_string(), v))
        .collect(),
        // The paper's bounds (16) stop at R = 0.5 m and Rm = 0.3 m, where every CF of the 5p
        // lies: pkm's bounds reach 0.1 m past its configurations on both platforms.
        design_bounds: Some([
            [0.25, 0.60],
            [0.15, 0.40],
            [-0.15, 0.15],
            [5.7, 180.0],
            [5.7, 180.0],
            [5.7, 180.0],
            [5.7, 180.0],
        ]),
        note: format!(
            "CF1-CF8 of robot_5p in {SOURCE} (CF6 = CF2 there); the optimizer starts from CF2, \
             the first in the paper's 7-variable family (R1 = R2 = R3); design bounds are pkm's choice \
             (the paper's R ≤ 0.5 m and Rm ≤ 0.3 m sit on the 5p's configurations): R 0.25-0.60 m, \
             Rm 0.15-0.40 m, ds ±0.15 m, angles 5.7°-180° (0.1 rad to π as the paper's)"
        ),
    }
}

/// The lab's second prototype `robot_5p`: the 3UPS-RPU's kinematic structure and inverse
/// kinematics with longer actuators and other bodies.
pub fn upv_5p() -> Robot {
    let lab = |p: [f64; 10]| Body::from_lab(p);
    let cylinder = lab([
        4.1050, -0.0364, -0.0350, 0.1918, 0.0882, 0.0040, 0.0052, 0.0890, 0.0049, 0.0105,
    ]);
    Robot {
        name: "upv-5p".into(),
        description: format!(
            "UPV second prototype robot_5p (the lab controller's robot since 2022, configuration \
             1): bodies with inertia and stroke limits (provisional) from {SOURCE}; the actuator \
             capacity is the 3UPS-RPU's (unverified)"
        ),
        gravity_m_s2: [0.0, 0.0, -9.81],
        strokes: Strokes {
            min_length_m: [0.791, 0.787, 0.789, 0.717],
            stroke_m: [0.36; 4],
            provisional: true,
            note: format!(
                "provisional: q_lim of robot_5p in {SOURCE} is marked there as still to be \
                 corrected (min 0.791, 0.787, 0.789, 0.717 m; max 1.151, 1.147, 1.149, 1.077 m)"
            ),
        },
        joint_limits: JointLimits {
            max_angle_deg: [45.0; 4],
            paper_deg: [45.0; 4],
            lab_deg: [45.0, 45.0, 45.0, 90.0],
        },
        mass: MassModel {
            // The lab's file gives the three cylinders the same numbers (not mirrored).
            ups_cylinders: [cylinder; 3],
            ups_rod: lab([
                1.2620, 0.0, 0.0, -0.1785, 0.0444, 0.0, 0.0, 0.0444, 0.0, 0.0001,
            ]),
            rpu_cylinder: lab([
                5.5890, 0.0006, 0.0110, 0.2575, 0.1889, 0.0002, -0.0003, 0.1856, -0.0082, 0.0067,
            ]),
            rpu_rod_mass_kg: 1.8450,
            rpu_rod_offset_m: 0.1922,
            rpu_rod_inertia_kg_m2: Some(rpu_rod_inertia_from_lab([
                0.0070, 0.0, 0.0, 0.0, 0.0, 0.0070,
            ])),
            platform: lab([
                8.5558, 0.0494, -0.0003, 0.0380, 0.0925, 0.0011, -0.0012, 0.3504, 0.0001, 0.4393,
            ]),
            // Not in the lab's file: the 3UPS-RPU's boot.
            boot: Body::point(2.2816, [0.1201, 0.0007, 0.0453]),
        },
        friction: friction(),
        profiles: ProfileNotes {
            lab: "the real robot: joint angles within joint_limits.lab_deg (45° for the spherical \
                  joints of limbs 1-3, 90° for limb 4's universal joint), strokes as built, the \
                  actuator capacity, and the near-singular criterion of near_singular as a hard \
                  limit at every instant: |det Φx| ≥ 0.015 (the OTS floor is not applied to this \
                  robot, see near_singular)"
                .into(),
            ..ProfileNotes::default()
        },
        layouts: upv_5p_layouts(),
        // Every configuration of the 5p but CF4 and CF8 is mirror-symmetric about the sagittal
        // plane: at ψ = 0 (all of the lab's 5p exercises) limbs 1 and 4 then drive parallel
        // rotations and the OTS angle is 0 at every pose, with det Φx far from 0. The lab runs
        // those exercises, so its controller cannot hold this robot to the 2° OTS floor: only the
        // det test is kept.
        near_singular: crate::singularity::LabCriterion {
            min_abs_det: crate::singularity::NEAR_SINGULAR_DET,
            min_ots_deg: 0.0,
        },
        near_singular_by_layout: Default::default(),
        near_singular_source: "pkm's own: the lab controller's sing.yaml sets lmin_FJac and \
                               lmin_Ang_OTS to 0 for robot_5p (it flags no pose); pkm keeps the \
                               3UPS-RPU's |det Φx| ≥ 0.015 and drops the OTS floor (0 at every \
                               pose of the mirror-symmetric configurations)"
            .into(),
        actuators: Some(Actuators {
            capacity_n: lab_capacity_n(),
            verified: false,
            note: "unverified: the 3UPS-RPU's force-to-voltage factors (28.4628 N/V limbs 1-3, \
                   246.6779 N/V limb 4) and ±5 V clamp, which the lab's controller reuses for \
                   robot_5p"
                .into(),
        }),
        calibration: None,
        seat: None,
    }
}

impl Robot {
    /// The UPV lab's 3UPS-RPU knee robot (CAD masses, lab strokes, paper joint limits).
    pub fn upv_3ups_rpu() -> Robot {
        upv_3ups_rpu()
    }

    /// The UPV lab's second prototype, `robot_5p` (the lab controller's data; strokes provisional).
    pub fn upv_5p() -> Robot {
        upv_5p()
    }

    /// A built-in preset by name (`upv` is the 3UPS-RPU).
    pub fn preset(name: &str) -> Result<Robot> {
        match name.to_ascii_lowercase().as_str() {
            "upv-3ups-rpu" | "upv" => Ok(Robot::upv_3ups_rpu()),
            "upv-5p" => Ok(Robot::upv_5p()),
            _ => Err(Error::input(format!(
                "unknown robot preset '{name}' (known: {})",
                ROBOT_PRESETS.join(", ")
            ))),
        }
    }

    /// Load a preset name or a TOML file path.
    pub fn load(spec: &str) -> Result<Robot> {
        if ROBOT_PRESETS.contains(&spec.to_ascii_lowercase().as_str())
            || spec.eq_ignore_ascii_case("upv")
        {
            return Robot::preset(spec);
        }
        let path = std::path::Path::new(spec);
        if crate::files::exists(path) {
            let text = crate::files::read_text(path)?;
            return Robot::from_toml_str(&text, spec);
        }
        Err(Error::input(format!(
            "robot '{spec}' is neither a preset ({}) nor an existing file",
            ROBOT_PRESETS.join(", ")
        )))
    }
}
