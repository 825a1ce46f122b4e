//! `exercise`: a knee prescription generated for a patient and, when asked, checked on a layout.

use super::check::{CheckAnswer, CheckRequest};
use super::question::{Question, RunContext};
use super::spec::{ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec, SamplingSpec};
use crate::acceptance::Acceptance;
use crate::error::{RequestError, Result};
use crate::exercise::{generate, Exercise, Patient, Prescription};
use serde::{Deserialize, Serialize};

/// Generate a prescription (`pkm exercise`); with `check`, run the exercise through the same
/// check as any other on the layout `model` names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ExerciseRequest {
    /// The prescription, its patient included (a patient file's path or the patient itself).
    pub prescription: Prescription,
    /// Check the generated exercise on this robot and layout.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub check: bool,
    /// Robot and layout of the check.
    #[serde(default)]
    pub model: ModelSpec,
    /// The check's load (a drawer or a patient file with masses carries its own force).
    #[serde(default)]
    pub load: LoadSpec,
    /// The check's limits (default profile `paper`).
    #[serde(default)]
    pub limits: LimitsSpec,
}

/// The answer: the exercise (prescription, derived values, samples) and its check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExerciseAnswer {
    /// The generated exercise.
    #[serde(flatten)]
    pub exercise: Exercise,
    /// The check, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckAnswer>,
}

impl ExerciseAnswer {
    /// The verdict: the check's, or usable when nothing was checked.
    pub fn usable(&self) -> bool {
        self.check.as_ref().is_none_or(|c| c.usable)
    }

    /// The acceptance behind the check (none without a check).
    pub fn acceptance(&self) -> Option<Acceptance> {
        self.check.as_ref().map(|c| c.acceptance())
    }
}

impl ExerciseRequest {
    /// A request for `prescription` alone.
    pub fn new(prescription: Prescription) -> ExerciseRequest {
        ExerciseRequest {
            prescription,
            check: false,
            model: ModelSpec::default(),
            load: LoadSpec::default(),
            limits: LimitsSpec::default(),
        }
    }

    /// The patient (read from its file when the prescription names one).
    pub fn patient(&self) -> Result<Patient> {
        self.prescription.patient_in(None)
    }
}

impl Question for ExerciseRequest {
    const NAME: &'static str = "exercise";
    const SUMMARY: &'static str =
        "A patient's prescription made into an exercise, checked on a layout";
    type Answer = ExerciseAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.prescription
            .validate()
            .map_err(|e| RequestError::new("prescription", "", e.to_string()))?;
        if self.prescription.patient.is_none() {
            return Err(RequestError::new(
                "prescription.patient",
                "",
                "a prescription needs the patient's leg: a patient file or the patient itself",
            )
            .into());
        }
        if self.check {
            self.limits.margins()?;
            self.load.wrench_box()?;
        }
        Ok(())
    }

    /// Generate and, with `check`, check.
    fn compute(&self, cx: &RunContext) -> Result<ExerciseAnswer> {
        let patient = self.patient()?;
        let exercise = generate(&self.prescription, &patient)?;
        let check = if self.check {
            let request = CheckRequest {
                model: self.model.clone(),
                exercise: ExerciseSpec {
                    inline: Some(exercise.trajectory()?),
                    ..ExerciseSpec::default()
                },
                sampling: SamplingSpec::default(),
                load: self.load.clone(),
                limits: self.limits,
                builds: None,
                series: None,
            };
            // On this job's threads already: validated, then computed here.
            request.validate()?;
            Some(request.compute(cx)?)
        } else {
            None
        };
        Ok(ExerciseAnswer { exercise, check })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exercise::{Kind, PatientSource};

    fn request() -> ExerciseRequest {
        let mut p = Prescription::new(Kind::KneeExtension);
        p.from_deg = Some(90.0);
        p.to_deg = Some(80.0);
        p.speed_deg_s = Some(10.0);
        p.patient = Some(PatientSource::Inline(Box::new(Patient::example())));
        ExerciseRequest::new(p)
    }

    #[test]
    fn requests_round_trip_and_check_the_exercise() {
        let mut r = request();
        r.check = true;
        r.model.geometry = Some("cf1".into());
        let json = serde_json::to_string(&r).unwrap();
        let back: ExerciseRequest = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        let answer = back.run(&RunContext::new()).unwrap();
        let check = answer.check.as_ref().unwrap();
        assert_eq!(check.report.samples, answer.exercise.derived.samples);
        assert_eq!(answer.usable(), check.usable);
    }

    #[test]
    fn a_request_without_patient_names_the_field() {
        let mut r = request();
        r.prescription.patient = None;
        let e = r.run(&RunContext::new()).unwrap_err();
        let crate::error::Error::Request(e) = e else {
            panic!("{e}")
        };
        assert_eq!(e.field, "prescription.patient");
    }
}
