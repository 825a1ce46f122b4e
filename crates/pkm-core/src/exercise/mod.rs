//! Exercises as clinicians prescribe them: knee angles turned into platform poses.
//!
//! # The leg model
//! The patient's leg lies in the robot's sagittal XZ plane; the foot is strapped in the boot on the
//! platform with the ankle locked, so the shank and foot move with the platform. A [`Patient`]
//! gives the hip centre H = (hx, 0, hz) in the fixed frame, the thigh length Lf (hip to knee
//! centre), the tibia length Lt (knee to ankle centre), the ankle centre `a` and the tibia's unit
//! direction `e` (ankle to knee) in the platform frame. For a platform pose x = (xm, zm, θ, ψ),
//! with O = (xm, 0, zm) and R = Ry(θ)·Rz(ψ):
//! - ankle A = O + R·a, knee K = A + Lt·R·e (a point fixed to the platform);
//! - the pose is **reachable by the leg** when |K − H| = Lf;
//! - knee flexion φ is the angle between the thigh K − H and the tibia A − K (0° = straight);
//! - hip flexion is the thigh's angle from the downward vertical (90° = thigh horizontal, seated);
//! - tibial rotation is ψ, internal positive for the right leg and mirrored for the left.
//!
//! The hip lies behind the foot along X (the patient faces the robot) and the knee bends upwards,
//! above the hip–ankle line, as a seated or supine patient's does.
//!
//! # Prescriptions
//! A [`Prescription`] (TOML, flags or Python keywords) is one of
//! - `knee-extension`: seated, thigh held (hip angle fixed), knee flexion from φ1 to φ2 and back;
//! - `heel-slide`: supine, the foot's height fixed and the hip angle following;
//! - `targets`: a list of knee angles each reached and held (proprioception);
//! - `tibial-rotation`: ψ swept at a fixed knee angle, thigh held;
//! - `drawer`: at a fixed knee angle the tibia is translated anteriorly by d (the femur's knee
//!   point stays on |K − d·n − H| = Lf, n the anterior normal to the tibia in the XZ plane) while a
//!   force F along n is ramped and held.
//!
//! Each sweep follows a [`Motion`] shape (minimum jerk, trapezoidal or sinusoidal) given by its
//! peak speed or its duration. [`generate()`] turns a prescription for a patient into 100 Hz
//! samples satisfying the identities above exactly (to rounding) and a recorded
//! [`Trajectory`](crate::trajectory::Trajectory) every command can check; [`inspect()`] reads the
//! knee and hip angles and the thigh-length residual of any exercise.

pub mod generate;
pub mod inspect;
pub mod library;
pub mod motion;
pub mod patient;
pub mod prescription;

pub use generate::{generate, Derived, Exercise, ExerciseSamples};
pub use inspect::{inspect, Inspection, REACH_TOLERANCE_M};
pub use library::{robot_exercise, robot_exercises, RobotExercise};
pub use motion::{Motion, Sweep};
pub use patient::{LegState, Masses, Patient, Seating, Side, EXAMPLE_PATIENT_TOML};
pub use prescription::{Kind, PatientSource, Prescription};
// The seat stands beside the robot (a robot file states it too): its range lives there.
pub use crate::robot::seat;
pub use crate::robot::seat::{SeatPosition, SeatRange};
