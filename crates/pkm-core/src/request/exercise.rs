//! `exercise`: a knee prescription generated for a patient and, when asked, checked on a layout.

use super::check::CheckAnswer;
use super::question::{Question, RunContext};
use super::seat::{SeatAnswer, SeatSpec, Seating, Target};
use super::spec::{CatalogueSpec, LimitsSpec, LoadSpec, ModelSpec};
use crate::acceptance::Acceptance;
use crate::error::{Error, RequestError, Result};
use crate::exercise::{generate, Exercise, Patient, Prescription, SeatPosition};
use crate::holes::UsedHole;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
    /// Run the exercise on the best layout of these holes instead of `model`'s layout (`built`:
    /// the holes the robot has; a catalogue file's path or text); implies the check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<CatalogueSpec>,
    /// The seat: the patient file's (default) or chosen (`auto`) with the layout.
    #[serde(default, skip_serializing_if = "SeatSpec::is_default")]
    pub seat: SeatSpec,
}

/// With a catalogue: the layout of the holes that runs the exercise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct OnHoles {
    /// The layout (its hole configuration's name when it is one); none when no layout runs it.
    pub layout: Option<String>,
    /// The hole of each anchor, keyed `base.limb1` … `mobile.limb3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holes: Option<BTreeMap<String, UsedHole>>,
    /// Why no layout of the holes runs it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The answer: the exercise (prescription, derived values, samples) and its check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExerciseAnswer {
    /// The generated exercise.
    #[serde(flatten)]
    pub exercise: Exercise,
    /// The check, when asked for (with a catalogue: on the layout of the holes found).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<CheckAnswer>,
    /// With a catalogue: the layout of the holes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_holes: Option<OnHoles>,
    /// With `seat.auto`: the seat chosen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat: Option<SeatAnswer>,
}

impl ExerciseAnswer {
    /// The verdict: the check's; not usable when no layout of the holes runs it; usable when
    /// nothing was checked.
    pub fn usable(&self) -> bool {
        match (&self.check, &self.on_holes) {
            (Some(c), _) => c.usable,
            (None, Some(_)) => false,
            (None, None) => true,
        }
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
            catalogue: None,
            seat: SeatSpec::default(),
        }
    }

    /// True when the exercise is run on a layout (a check, or a search of the holes).
    pub fn runs_on_a_layout(&self) -> bool {
        self.check || self.catalogue.is_some()
    }

    fn target(&self) -> Target<'_> {
        Target {
            model: &self.model,
            catalogue: self.catalogue.as_ref(),
            load: &self.load,
            limits: self.limits,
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
        self.seat.validate()?;
        if self.seat.auto && !self.runs_on_a_layout() {
            return Err(RequestError::new(
                "seat.auto",
                true,
                "chooses the seat for a layout: ask for the check or give a catalogue",
            )
            .into());
        }
        if self.catalogue.is_some() && self.model.any_layout() {
            return Err(RequestError::new(
                "catalogue",
                "",
                "searches the layouts of the holes: a layout of the model is not read beside it",
            )
            .into());
        }
        if self.runs_on_a_layout() {
            self.limits.margins()?;
            self.load.wrench_box()?;
        }
        Ok(())
    }

    /// Generate and, with `check` or a catalogue, run on the layout (the seat chosen first
    /// with `seat.auto`).
    fn compute(&self, cx: &RunContext) -> Result<ExerciseAnswer> {
        let patient = self.patient()?;
        let target = self.target();
        let (exercise, outcome, seat) = if self.seat.auto {
            let seating = Seating::new(&self.prescription, &patient, self.seat.range, &self.model)?;
            let (best, running) = seating.best(&target, None, cx)?;
            match best {
                Some(t) => {
                    let position = seating.positions[t.index];
                    let exercise = seating.exercise(&position, None)?.map_err(Error::Input)?;
                    let share = seating.share(&t.outcome);
                    let seat = seating.answer(position, running, share);
                    (exercise, Some(t.outcome), Some(seat))
                }
                None => {
                    // No seat runs it: the patient's own seat, and why it fails there.
                    let exercise = generate(&self.prescription, &patient)?;
                    let outcome = target.run(exercise.trajectory()?)?;
                    let own = SeatPosition {
                        hip_m: patient.hip_m,
                        hip_deg: None,
                    };
                    (exercise, Some(outcome), Some(seating.answer(own, 0, None)))
                }
            }
        } else {
            let exercise = generate(&self.prescription, &patient)?;
            let outcome = if self.runs_on_a_layout() {
                Some(target.run(exercise.trajectory()?)?)
            } else {
                None
            };
            (exercise, outcome, None)
        };
        let (check, on_holes) = match (&self.catalogue, outcome) {
            (Some(_), Some(o)) => (
                target.check_found(exercise.trajectory()?, &o)?,
                Some(OnHoles {
                    layout: o.layout,
                    holes: o.holes,
                    reason: o.reason,
                }),
            ),
            (_, o) => (o.and_then(|o| o.check), None),
        };
        Ok(ExerciseAnswer {
            exercise,
            check,
            on_holes,
            seat,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exercise::{Kind, PatientSource};
    use crate::request::LayoutSource;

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
        r.model.layout = Some(LayoutSource::Preset("cf1".into()));
        let json = serde_json::to_string(&r).unwrap();
        let back: ExerciseRequest = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        let answer = back.run(&RunContext::new()).unwrap();
        let check = answer.check.as_ref().unwrap();
        assert_eq!(check.report.samples, answer.exercise.derived.samples);
        assert_eq!(answer.usable(), check.usable);
    }

    fn field_of(e: crate::error::Error) -> String {
        match e {
            crate::error::Error::Request(e) => e.field,
            e => panic!("{e}"),
        }
    }

    #[test]
    fn the_seat_needs_a_layout_and_its_range_needs_auto() {
        let mut r = request();
        r.seat.auto = true;
        assert_eq!(field_of(r.validate().unwrap_err()), "seat.auto");
        let mut r = request();
        r.check = true;
        r.seat.range = Some(crate::exercise::SeatRange::around([0.45, 1.214], None));
        assert_eq!(field_of(r.validate().unwrap_err()), "seat.range");
        r.seat.auto = true;
        r.seat.range.as_mut().unwrap().hip_z_m = [1.3, 1.1];
        assert_eq!(field_of(r.validate().unwrap_err()), "seat.range.hip_z_m");
    }

    /// The seat chosen is the brute-force best: every position of a small range checked on its
    /// own, the largest smallest margin share wins, and the answer's exercise is seated there.
    #[test]
    fn the_seat_chosen_is_the_best_of_every_position_checked_alone() {
        let mut r = request();
        r.check = true;
        r.model.layout = Some(LayoutSource::Preset("cf1".into()));
        r.prescription.hip_deg = Some(90.0);
        r.seat = SeatSpec {
            auto: true,
            range: Some(crate::exercise::SeatRange {
                hip_z_m: [1.19, 1.23],
                hip_x_m: None,
                hip_deg: None,
            }),
        };
        let answer = r.run(&RunContext::new()).unwrap();
        let seat = answer.seat.as_ref().unwrap();
        assert_eq!(seat.tried, 4, "{seat:?}");
        let robot = crate::robot::Robot::preset("upv-3ups-rpu").unwrap();
        let mut best: Option<(f64, f64)> = None;
        let mut running = 0;
        for z in [1.19, 1.194, 1.214, 1.23] {
            let mut one = request();
            one.check = true;
            one.model.layout = Some(LayoutSource::Preset("cf1".into()));
            one.prescription.hip_deg = Some(90.0);
            let mut leg = Patient::example();
            leg.hip_m[1] = z;
            one.prescription.patient = Some(PatientSource::Inline(Box::new(leg)));
            let check = one.run(&RunContext::new()).unwrap().check.unwrap();
            if check.usable {
                running += 1;
                let share = check
                    .report
                    .margins
                    .least_share(&robot.strokes, &robot.near_singular);
                if best.is_none_or(|(s, _)| share > s) {
                    best = Some((share, z));
                }
            }
        }
        let (share, z) = best.expect("some seat of the range runs it");
        assert_eq!(seat.running, running);
        assert_eq!(seat.position.hip_m[1], z);
        assert!((seat.least_share.unwrap() - share).abs() < 1e-6);
        let PatientSource::Inline(p) = answer.exercise.prescription.patient.as_ref().unwrap()
        else {
            panic!("the exercise carries its patient")
        };
        assert_eq!(p.hip_m[1], z);
        assert!(answer.check.unwrap().usable);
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
