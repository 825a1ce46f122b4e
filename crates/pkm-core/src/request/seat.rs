//! `seat = auto`: the patient's seat chosen with the layout. Every seat position of the range
//! (hip height, fore-aft position when the seat slides, the thigh's angle for exercises that hold
//! it) is tried on one layout or on every layout of the bored holes, and the one whose smallest
//! margin share ([`MarginsAchieved::least_share`], the singularity by the robot's own
//! near-singular tests) is largest wins; a tie goes to the position
//! tried first (the patient's own, then the range's lower ends).
//!
//! Also the one place where an exercise is run on "a layout or the holes" for the questions that
//! generate exercises (exercise, reach).

use super::check::{CheckAnswer, CheckRequest};
use super::holes::{HolesReply, HolesRequest};
use super::question::{Question, RunContext};
use super::spec::{CatalogueSpec, ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec, SamplingSpec};
use crate::check::MarginsAchieved;
use crate::error::{Error, Result};
use crate::exercise::{generate, Exercise, Kind, Patient, Prescription, SeatPosition, SeatRange};
use crate::holes::UsedHole;
use crate::robot::{Geometry, Strokes};
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How the patient is seated: as the patient file says, or chosen (`auto`) within a range.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SeatSpec {
    /// Choose the seat (the hip's position and, for exercises that hold the thigh and leave its
    /// angle unstated, the thigh's angle) so that the layout runs the exercise with the largest
    /// margin; needs a layout to run on (a check or a catalogue).
    pub auto: bool,
    /// The range searched: default the patient file's `[seat]`, else the robot file's, else
    /// the patient's hip ± 0.15 m in height and the prescription's hip angle ± 20°.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<SeatRange>,
}

impl SeatSpec {
    /// True when nothing is asked of the seat.
    pub fn is_default(&self) -> bool {
        *self == SeatSpec::default()
    }

    /// Check the range.
    pub fn validate(&self) -> Result<()> {
        if let Some(r) = &self.range {
            r.validate("seat.range")?;
            if !self.auto {
                return Err(crate::error::RequestError::new(
                    "seat.range",
                    "",
                    "is searched by seat.auto only: ask for it, or leave the range out",
                )
                .into());
            }
        }
        Ok(())
    }
}

/// The seat chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SeatAnswer {
    /// The hip centre (m) and, when the seat set it, the thigh's angle (degrees): written into
    /// the exercise's patient and prescription.
    #[serde(flatten)]
    pub position: SeatPosition,
    /// The patient file's hip (m), for comparison.
    pub patient_hip_m: [f64; 2],
    /// The range searched.
    pub range: SeatRange,
    /// Where the range comes from.
    pub range_from: String,
    /// Seat positions tried.
    pub tried: usize,
    /// How many of them run the exercise.
    pub running: usize,
    /// The chosen seat's smallest margin share (none when no seat runs it).
    pub least_share: Option<f64>,
}

/// Where exercises are run: one layout, or any layout of a catalogue of holes.
#[derive(Clone, Copy)]
pub(crate) struct Target<'a> {
    pub model: &'a ModelSpec,
    pub catalogue: Option<&'a CatalogueSpec>,
    pub load: &'a LoadSpec,
    pub limits: LimitsSpec,
}

/// What running one exercise gives.
#[derive(Clone, Debug)]
pub(crate) struct Outcome {
    pub runs: bool,
    pub layout: Option<String>,
    pub geometry: Option<Geometry>,
    pub holes: Option<BTreeMap<String, UsedHole>>,
    pub margins: Option<MarginsAchieved>,
    pub reason: Option<String>,
    /// On one layout: its check.
    pub check: Option<CheckAnswer>,
}

impl Outcome {
    /// Nothing ran: why.
    pub fn not_run(reason: String) -> Outcome {
        Outcome {
            runs: false,
            layout: None,
            geometry: None,
            holes: None,
            margins: None,
            reason: Some(reason),
            check: None,
        }
    }
}

impl Target<'_> {
    /// Run `t` on the layout, or search the holes for it.
    pub fn run(&self, t: Trajectory) -> Result<Outcome> {
        let exercise = ExerciseSpec::inline(t);
        match self.catalogue {
            None => {
                let a: CheckAnswer = CheckRequest {
                    model: self.model.clone(),
                    exercise,
                    sampling: SamplingSpec::default(),
                    load: self.load.clone(),
                    limits: self.limits,
                    builds: None,
                    series: None,
                }
                .run(&RunContext::new())?;
                Ok(Outcome {
                    runs: a.usable,
                    layout: Some(a.report.geometry_label.clone()),
                    geometry: Some(a.report.geometry),
                    holes: None,
                    margins: Some(a.report.margins.clone()),
                    reason: a.reason.as_ref().map(|r| r.text.clone()),
                    check: Some(a),
                })
            }
            Some(catalogue) => {
                let reply = HolesRequest {
                    model: self.model.robot_only(),
                    catalogue: catalogue.clone(),
                    exercises: vec![exercise],
                    load: self.load.clone(),
                    limits: self.limits,
                    ranking: 0,
                    no_continuous: true,
                    ..HolesRequest::default()
                }
                .run(&RunContext::new())?;
                let HolesReply::Best(b) = reply else {
                    return Err(Error::input("the hole search suggested new holes"));
                };
                let best = b.answer.best.as_ref();
                Ok(Outcome {
                    runs: b.usable,
                    layout: best.map(|l| {
                        l.configuration
                            .clone()
                            .unwrap_or_else(|| "bored holes".to_string())
                    }),
                    geometry: best.map(|l| l.geometry),
                    holes: best.map(|l| l.holes.clone()),
                    margins: b.answer.margins.clone(),
                    reason: (!b.usable).then(|| {
                        format!(
                            "none of the {} layouts of the holes runs it ({} pass the dense check)",
                            b.answer.searched, b.answer.feasible
                        )
                    }),
                    check: None,
                })
            }
        }
    }

    /// The check of `t` on the layout `outcome` found on the holes, named after it.
    pub fn check_found(&self, t: Trajectory, outcome: &Outcome) -> Result<Option<CheckAnswer>> {
        let Some(g) = outcome.geometry else {
            return Ok(None);
        };
        CheckRequest {
            model: self.model.on_values(g, outcome.layout.clone()),
            exercise: ExerciseSpec::inline(t),
            sampling: SamplingSpec::default(),
            load: self.load.clone(),
            limits: self.limits,
            builds: None,
            series: None,
        }
        .run(&RunContext::new())
        .map(Some)
    }
}

/// The exercises whose thigh is held at the prescription's hip angle (a seat's thigh support
/// sets it); a heel slide's hip follows the foot.
fn holds_thigh(kind: Kind) -> bool {
    !matches!(kind, Kind::HeelSlide)
}

/// A seat search's setting: the prescription and patient, and the positions to try.
pub(crate) struct Seating {
    pub prescription: Prescription,
    pub patient: Patient,
    pub range: SeatRange,
    pub range_from: String,
    pub positions: Vec<SeatPosition>,
    strokes: Strokes,
    /// The robot's near-singular criterion (its tests count in the share).
    criterion: crate::singularity::LabCriterion,
}

/// One seat position tried.
pub(crate) struct Tried {
    pub index: usize,
    pub outcome: Outcome,
}

impl Seating {
    /// The range (the request's, the patient file's, the robot's, or the default) and the
    /// positions in it for `prescription` and `patient` on `model`'s robot.
    pub fn new(
        prescription: &Prescription,
        patient: &Patient,
        asked: Option<SeatRange>,
        model: &ModelSpec,
    ) -> Result<Seating> {
        let robot = model.robot()?;
        // The prescription's own hip angle when it states one; else the seat may set it,
        // around the default angle (the one that levels the platform at the start).
        let searched_hip = if holds_thigh(prescription.kind) && prescription.hip_deg.is_none() {
            generate(prescription, patient)?.prescription.hip_deg
        } else {
            None
        };
        let (range, range_from) = match (asked, patient.seat, robot.seat) {
            (Some(r), _, _) => (r, "the request".to_string()),
            (None, Some(r), _) => (r, "the patient's [seat]".to_string()),
            (None, None, Some(r)) => (r, format!("robot {}'s [seat]", robot.name)),
            (None, None, None) => (
                SeatRange::around(patient.hip_m, searched_hip),
                format!(
                    "pkm's default: the patient's hip ± {} m in height{}",
                    crate::exercise::seat::DEFAULT_SEAT_TRAVEL_M,
                    if searched_hip.is_some() {
                        format!(
                            ", the thigh's angle ± {}°",
                            crate::exercise::seat::DEFAULT_THIGH_TRAVEL_DEG
                        )
                    } else {
                        String::new()
                    }
                ),
            ),
        };
        range.validate_in_file()?;
        let positions = range.positions(patient.hip_m, searched_hip);
        Ok(Seating {
            prescription: prescription.clone(),
            patient: patient.clone(),
            range,
            range_from,
            positions,
            strokes: robot.strokes,
            criterion: robot.near_singular,
        })
    }

    /// The prescription and patient seated at `position`.
    pub fn seated(&self, position: &SeatPosition) -> (Prescription, Patient) {
        let mut p = self.prescription.clone();
        if position.hip_deg.is_some() {
            p.hip_deg = position.hip_deg;
        }
        let mut patient = self.patient.clone();
        patient.hip_m = position.hip_m;
        (p, patient)
    }

    /// The exercise seated at `position`, or why it cannot be made (the leg cannot reach).
    pub fn exercise(
        &self,
        position: &SeatPosition,
        to_deg: Option<f64>,
    ) -> Result<std::result::Result<Exercise, String>> {
        let (mut p, patient) = self.seated(position);
        if to_deg.is_some() {
            p.to_deg = to_deg;
        }
        match generate(&p, &patient) {
            Ok(e) => Ok(Ok(e)),
            Err(Error::Input(m)) => Ok(Err(m)),
            Err(e) => Err(e),
        }
    }

    fn try_one(&self, index: usize, target: &Target, to_deg: Option<f64>) -> Result<Tried> {
        crate::interrupt::check()?;
        let outcome = match self.exercise(&self.positions[index], to_deg)? {
            // A seat whose poses the robot cannot take (the platform below its base, a length
            // no pose has) does not run it; the request itself was validated before.
            Ok(e) => match target.run(e.trajectory()?) {
                Ok(o) => o,
                Err(e @ (Error::Input(_) | Error::Request(_))) => Outcome::not_run(e.to_string()),
                Err(e) => return Err(e),
            },
            Err(m) => Outcome::not_run(m),
        };
        Ok(Tried { index, outcome })
    }

    /// The smallest margin share of a running outcome.
    pub fn share(&self, o: &Outcome) -> Option<f64> {
        o.runs
            .then(|| {
                o.margins
                    .as_ref()
                    .map(|m| m.least_share(&self.strokes, &self.criterion))
            })
            .flatten()
    }

    /// Every position tried (in parallel): the one that runs with the largest margin share, and
    /// how many run. `to_deg` replaces the prescription's end (a reach's trial).
    pub fn best(
        &self,
        target: &Target,
        to_deg: Option<f64>,
        cx: &RunContext,
    ) -> Result<(Option<Tried>, usize)> {
        let done = AtomicUsize::new(0);
        let total = self.positions.len();
        let tried: Vec<Tried> = (0..total)
            .into_par_iter()
            .map(|i| {
                let t = self.try_one(i, target, to_deg);
                cx.stage("seat", done.fetch_add(1, Ordering::Relaxed) + 1, total);
                t
            })
            .collect::<Result<_>>()?;
        let running = tried.iter().filter(|t| t.outcome.runs).count();
        let best = tried
            .into_iter()
            .filter_map(|t| self.share(&t.outcome).map(|s| (s, t)))
            .fold(None::<(f64, Tried)>, |best, (s, t)| match best {
                Some((bs, bt)) if bs > s || (bs == s && bt.index < t.index) => Some((bs, bt)),
                _ => Some((s, t)),
            })
            .map(|(_, t)| t);
        Ok((best, running))
    }

    /// The first position (in the order given, from `start`) that runs, trying them in
    /// parallel: a reach's trial needs only one.
    pub fn first(&self, target: &Target, to_deg: f64, start: usize) -> Result<Option<Tried>> {
        let n = self.positions.len();
        let order: Vec<usize> = (0..n).map(|k| (start + k) % n).collect();
        let found = order
            .par_iter()
            .map(|&i| self.try_one(i, target, Some(to_deg)))
            .find_first(|t| t.as_ref().map_or(true, |t| t.outcome.runs));
        found.transpose()
    }

    /// The answer's record of the seat at `position`.
    pub fn answer(&self, position: SeatPosition, running: usize, share: Option<f64>) -> SeatAnswer {
        SeatAnswer {
            position,
            patient_hip_m: self.patient.hip_m,
            range: self.range,
            range_from: self.range_from.clone(),
            tried: self.positions.len(),
            running,
            least_share: share.map(|s| (s * 1e6).round() / 1e6),
        }
    }
}
