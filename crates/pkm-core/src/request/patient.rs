//! `patient`: a patient file from what a clinic measures (height, and mass for the leg's weight),
//! seated for a robot.

use super::question::{Question, RunContext};
use super::spec::{ModelSpec, RobotSpec};
use crate::error::{RequestError, Result};
use crate::exercise::{Patient, Seating, Side};
use serde::{Deserialize, Serialize};

/// A patient from height (`pkm exercise patient --height`): Winter's segment lengths, Dempster's
/// masses, the hip placed for the robot's home pose (see [`Patient::from_height`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PatientRequest {
    /// The robot the patient is seated for (default `upv-3ups-rpu`).
    #[serde(default)]
    pub robot: RobotSpec,
    /// Body height (m, 1..=2.3).
    pub height_m: f64,
    /// Body mass (kg, 20..=250): the shank's and foot's weight on the platform; none leaves the
    /// leg's weight out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// The leg in the boot.
    #[serde(default)]
    pub side: Side,
}

/// The patient and where it was seated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PatientAnswer {
    /// The patient (what a patient file holds, its `[seat]` range included).
    pub patient: Patient,
    /// The robot's home pose the hip was placed for.
    pub seating: Seating,
}

impl Question for PatientRequest {
    const NAME: &'static str = "patient";
    const SUMMARY: &'static str =
        "A patient from height and mass (Winter's lengths, Dempster's masses), seated for a robot";
    type Answer = PatientAnswer;

    fn validate(&self) -> Result<()> {
        use crate::exercise::patient::{HEIGHT_RANGE_M as H, MASS_RANGE_KG as M};
        let within = |field: &str, v: f64, (lo, hi): (f64, f64), unit: &str| -> Result<()> {
            if v.is_finite() && (lo..=hi).contains(&v) {
                return Ok(());
            }
            Err(RequestError::new(
                field,
                crate::text::number(v),
                format!("must be in [{lo}, {hi}] {unit}"),
            )
            .into())
        };
        within("height_m", self.height_m, H, "m")?;
        if let Some(m) = self.mass_kg {
            within("mass_kg", m, M, "kg")?;
        }
        Ok(())
    }

    fn compute(&self, _cx: &RunContext) -> Result<PatientAnswer> {
        let robot = ModelSpec {
            robot: self.robot.clone(),
            ..ModelSpec::default()
        }
        .robot()?;
        let (patient, seating) =
            Patient::from_height(self.height_m, self.mass_kg, self.side, &robot)?;
        Ok(PatientAnswer { patient, seating })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_patient_of_1_75_m_has_winters_segments_and_a_seat() {
        let r: PatientRequest =
            serde_json::from_str(r#"{"robot": "upv-5p", "height_m": 1.75, "side": "left"}"#)
                .unwrap();
        let a = r.run(&RunContext::new()).unwrap();
        assert!((a.patient.thigh_m - 0.245 * 1.75).abs() < 1e-6);
        assert!((a.patient.tibia_m - 0.246 * 1.75).abs() < 1e-6);
        assert_eq!(a.patient.side, Side::Left);
        let seat = a.patient.seat.unwrap();
        assert!((seat.hip_z_m[1] - seat.hip_z_m[0] - 0.3).abs() < 1e-9);
        assert_eq!(a.seating.robot, "upv-5p");
        let bad: PatientRequest = serde_json::from_str(r#"{"height_m": 3}"#).unwrap();
        match bad.run(&RunContext::new()).unwrap_err() {
            crate::error::Error::Request(e) => assert_eq!(e.field, "height_m"),
            e => panic!("{e}"),
        }
    }
}
