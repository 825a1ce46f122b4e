//! Exercises made for a robot: the lab's exercise kinds prescribed for a standard seated
//! patient on that robot, for robots whose hole configurations the paper's Tr1-Tr8 do not fit
//! (the lab's `upv-5p`: every built-in exercise leaves its strokes on all its layouts).

use super::{generate, Kind, Patient, PatientSource, Prescription, Side};
use crate::error::Result;
use crate::robot::Robot;
use crate::trajectory::Trajectory;

/// The standard patient of a robot's exercises: 1.75 m, 75 kg, right leg (Winter's segment
/// lengths, Dempster's masses), seated for the robot's home pose.
pub const STANDARD_HEIGHT_M: f64 = 1.75;
/// Its body mass (kg).
pub const STANDARD_MASS_KG: f64 = 75.0;

/// One exercise made for a robot.
#[derive(Debug, Clone)]
pub struct RobotExercise {
    /// Its name (`5p-knee-extension`, …).
    pub name: &'static str,
    /// What it is, for a person.
    pub description: &'static str,
    /// The prescription (its patient inline).
    pub prescription: Prescription,
    /// The patient.
    pub patient: Patient,
}

/// The exercises made for `robot`, when it has its own (the lab's `upv-5p`, a robot file named
/// after it too); none for the 3UPS-RPU, whose built-ins are the paper's Tr1-Tr8.
pub fn robot_exercises(robot: &Robot) -> Result<Vec<RobotExercise>> {
    let base = robot.name.split('-').take(2).collect::<Vec<_>>().join("-");
    if base != "upv-5p" {
        return Ok(Vec::new());
    }
    let (patient, _) = Patient::from_height(
        STANDARD_HEIGHT_M,
        Some(STANDARD_MASS_KG),
        Side::Right,
        robot,
    )?;
    let with = |name: &'static str,
                description: &'static str,
                kind: Kind,
                set: &dyn Fn(&mut Prescription)| {
        let mut p = Prescription::new(kind);
        p.name = Some(name.to_string());
        p.description = Some(description.to_string());
        p.patient = Some(PatientSource::Inline(Box::new(patient.clone())));
        set(&mut p);
        RobotExercise {
            name,
            description,
            prescription: p,
            patient: patient.clone(),
        }
    };
    Ok(vec![
        with(
            "5p-knee-extension",
            "seated knee extension 90° → 75° flexion at 10 °/s, 1 s holds, 3 repetitions",
            Kind::KneeExtension,
            &|p| {
                p.from_deg = Some(90.0);
                p.to_deg = Some(75.0);
                p.speed_deg_s = Some(10.0);
                p.hold_s = Some(1.0);
                p.reps = Some(3);
            },
        ),
        with(
            "5p-heel-slide",
            "supine heel slide 90° → 80° knee flexion at 10 °/s, 3 repetitions",
            Kind::HeelSlide,
            &|p| {
                p.from_deg = Some(90.0);
                p.to_deg = Some(80.0);
                p.speed_deg_s = Some(10.0);
                p.reps = Some(3);
            },
        ),
        with(
            "5p-targets",
            "knee angles 85°, 80°, 75° reached and held in turn at 10 °/s (proprioception)",
            Kind::Targets,
            &|p| {
                p.angles_deg = Some(vec![85.0, 80.0, 75.0]);
                p.speed_deg_s = Some(10.0);
            },
        ),
        with(
            "5p-tibial-rotation",
            "tibial rotation −10° → 10° at 90° knee flexion, 5 °/s",
            Kind::TibialRotation,
            &|p| {
                p.from_deg = Some(-10.0);
                p.to_deg = Some(10.0);
                p.knee_deg = Some(90.0);
                p.speed_deg_s = Some(5.0);
            },
        ),
        with(
            "5p-drawer",
            "anterior drawer at 90° knee flexion: 5 mm shift, the force ramped to 50 N",
            Kind::Drawer,
            &|p| {
                p.knee_deg = Some(90.0);
                p.shift_mm = Some(5.0);
                p.force_n = Some(50.0);
            },
        ),
    ])
}

/// The exercise `name` made for `robot`, generated, when it is one (case-insensitive).
pub fn robot_exercise(robot: &Robot, name: &str) -> Result<Option<Trajectory>> {
    let key = name.trim().to_ascii_lowercase();
    if !key.starts_with("5p-") {
        return Ok(None);
    }
    let Some(e) = robot_exercises(robot)?.into_iter().find(|e| e.name == key) else {
        return Ok(None);
    };
    Ok(Some(generate(&e.prescription, &e.patient)?.trajectory()?))
}
