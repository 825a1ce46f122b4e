//! `reach`: how far this patient can go on this robot — the farthest end angle of a sweep
//! (knee extension, heel slide, tibial rotation) from its start that a layout runs, on one
//! layout or on any layout of the bored holes, with what stops it going further.

use super::question::{Question, RunContext};
use super::seat::{Outcome, SeatAnswer, SeatSpec, Seating, Target};
use super::spec::{CatalogueSpec, LimitsSpec, LoadSpec, ModelSpec};
use crate::check::MarginsAchieved;
use crate::error::{Error, RequestError, Result};
use crate::exercise::prescription::{KNEE_RANGE_DEG, TIBIAL_ROTATION_MAX_DEG};
use crate::exercise::{generate, Kind, Prescription, SeatPosition};
use crate::robot::Geometry;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The default resolution of the reach (degrees).
pub const DEFAULT_REACH_STEP_DEG: f64 = 0.25;

/// The farthest end angle of a sweep (`pkm exercise reach`): the prescription's `from_deg` is
/// the start; its `to_deg`, if given, the farthest angle tried (default full extension, 0°, for
/// a knee extension, the knee's flexion limit, 160°, for a heel slide; required for a tibial
/// rotation). Every other field of the prescription (pace, holds, repetitions, patient) is the
/// exercise's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReachRequest {
    /// The sweep, its patient included.
    pub prescription: Prescription,
    /// Robot and layout (the layout is the one tried unless `catalogue` is given).
    #[serde(default)]
    pub model: ModelSpec,
    /// Search every layout of these holes instead of one layout (`built`: the holes the robot
    /// has; a catalogue file's path or text).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<CatalogueSpec>,
    /// The load (a patient file with masses carries its own force).
    #[serde(default)]
    pub load: LoadSpec,
    /// The limits (default profile `paper`).
    #[serde(default)]
    pub limits: LimitsSpec,
    /// The resolution of the answer (degrees, default 0.25, 0.05..=5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_deg: Option<f64>,
    /// The seat: the patient file's (default) or chosen (`auto`): then an end is reached when
    /// some seat of the range runs it, and the answer's seat is the one with the largest margin
    /// at the reach.
    #[serde(default, skip_serializing_if = "SeatSpec::is_default")]
    pub seat: SeatSpec,
}

/// One end angle tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReachTrial {
    /// The sweep's end (degrees).
    pub to_deg: f64,
    /// A layout runs it.
    pub runs: bool,
}

/// The answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReachAnswer {
    /// The sweep's kind.
    pub kind: Kind,
    /// Its start (degrees).
    pub from_deg: f64,
    /// The farthest end tried (degrees).
    pub limit_deg: f64,
    /// The farthest end a layout runs (degrees), within `step_deg`; none when not even a sweep
    /// of one step runs.
    pub reach_deg: Option<f64>,
    /// The layout that runs it (its preset's or configuration's name when it is one).
    pub layout: Option<String>,
    /// Its 11 numbers (m and rad).
    pub geometry: Option<Geometry>,
    /// With a catalogue: the hole of each anchor, keyed `base.limb1` … `mobile.limb3`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holes: Option<std::collections::BTreeMap<String, crate::holes::UsedHole>>,
    /// The hip's position of the patient (x, z in m, the robot's fixed frame): the patient
    /// file's, or with `seat.auto` the seat chosen at the reach.
    pub hip_m: [f64; 2],
    /// With `seat.auto`: the seat chosen at the reach (none when no seat runs a step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat: Option<SeatAnswer>,
    /// The margins the layout keeps over the sweep to `reach_deg`.
    pub margins: Option<MarginsAchieved>,
    /// What stops it going further: the core's reason at the first end that fails (none when
    /// the whole range runs).
    pub reason: Option<String>,
    /// The first end that fails beyond the reach (degrees), if any.
    pub fails_at_deg: Option<f64>,
    /// Every end tried, in order.
    pub trials: Vec<ReachTrial>,
}

impl ReachAnswer {
    /// A sweep runs (the gate's verdict for the command's exit code).
    pub fn reached(&self) -> bool {
        self.reach_deg.is_some()
    }
}

impl ReachRequest {
    fn limit(&self) -> Result<f64> {
        let p = &self.prescription;
        let from = p.from_deg.unwrap_or(f64::NAN);
        match (p.kind, p.to_deg) {
            (_, Some(to)) => Ok(to),
            (Kind::KneeExtension, None) => Ok(KNEE_RANGE_DEG.0),
            (Kind::HeelSlide, None) => Ok(KNEE_RANGE_DEG.1),
            (Kind::TibialRotation, None) => Ok(if from < 0.0 {
                TIBIAL_ROTATION_MAX_DEG
            } else {
                -TIBIAL_ROTATION_MAX_DEG
            }),
            _ => Err(RequestError::new(
                "prescription.kind",
                p.kind.as_str(),
                "has no sweep to reach",
            )
            .into()),
        }
    }

    fn target(&self) -> Target<'_> {
        Target {
            model: &self.model,
            catalogue: self.catalogue.as_ref(),
            load: &self.load,
            limits: self.limits,
        }
    }

    /// Why the layout of the reach, at the seat of the reach, cannot go on to `to`: its
    /// check's reason there.
    fn reason_on(
        &self,
        geometry: Geometry,
        seat: Option<(&Seating, &SeatPosition)>,
        to: f64,
    ) -> Result<Option<String>> {
        let model = self.model.on_values(geometry, None);
        let one = Target {
            model: &model,
            catalogue: None,
            ..self.target()
        };
        let exercise = match seat {
            Some((seating, position)) => seating.exercise(position, Some(to))?,
            None => {
                let mut p = self.prescription.clone();
                p.to_deg = Some(to);
                match generate(&p, &p.patient_in(None)?) {
                    Ok(e) => Ok(e),
                    Err(Error::Input(m)) => Err(m),
                    Err(e) => return Err(e),
                }
            }
        };
        match exercise {
            Ok(e) => Ok(one.run(e.trajectory()?)?.reason),
            Err(m) => Ok(Some(m)),
        }
    }

    /// Does a layout (at some seat, with `seat.auto`) run the sweep from `from_deg` to `to`?
    /// `last` is the seat that ran last, tried first.
    fn trial(
        &self,
        seating: Option<&Seating>,
        last: &AtomicUsize,
        to: f64,
    ) -> Result<(Outcome, Option<usize>)> {
        match seating {
            None => {
                let mut p = self.prescription.clone();
                p.to_deg = Some(to);
                let patient = p.patient_in(None)?;
                let t = generate(&p, &patient)?.trajectory()?;
                Ok((self.target().run(t)?, None))
            }
            Some(seating) => {
                let start = last.load(Ordering::Relaxed);
                match seating.first(&self.target(), to, start)? {
                    Some(t) => {
                        last.store(t.index, Ordering::Relaxed);
                        Ok((t.outcome, Some(t.index)))
                    }
                    None => Ok((
                        Outcome::not_run(format!(
                            "no seat of the {} tried runs it ({})",
                            seating.positions.len(),
                            seating.range_from
                        )),
                        None,
                    )),
                }
            }
        }
    }
}

impl Question for ReachRequest {
    const NAME: &'static str = "reach";
    const SUMMARY: &'static str =
        "How far this patient can go: the farthest end of a sweep a layout (or the bored holes) runs";
    // On the holes each end tried is a hole search (seconds): it takes the long place, so that
    // it never runs beside another search.
    const LONG: bool = true;
    type Answer = ReachAnswer;

    fn validate(&self) -> Result<()> {
        let p = &self.prescription;
        if !matches!(
            p.kind,
            Kind::KneeExtension | Kind::HeelSlide | Kind::TibialRotation
        ) {
            return Err(RequestError::new(
                "prescription.kind",
                p.kind.as_str(),
                "reach searches a sweep's end: knee-extension, heel-slide or tibial-rotation",
            )
            .into());
        }
        if p.from_deg.is_none() {
            return Err(RequestError::new(
                "prescription.from_deg",
                "",
                "the sweep's start is needed",
            )
            .into());
        }
        if p.kind == Kind::TibialRotation && p.to_deg.is_none() && p.from_deg == Some(0.0) {
            return Err(RequestError::new(
                "prescription.to_deg",
                "",
                "from 0° a tibial rotation goes either way: give the farthest end to try",
            )
            .into());
        }
        if let Some(s) = self.step_deg {
            if !(s.is_finite() && (0.05..=5.0).contains(&s)) {
                return Err(RequestError::new("step_deg", s, "must be in 0.05..=5 degrees").into());
            }
        }
        let mut whole = p.clone();
        whole.to_deg = Some(self.limit()?);
        whole.validate()?;
        if whole.patient.is_none() {
            return Err(
                RequestError::new("prescription.patient", "", "the patient is needed").into(),
            );
        }
        if (self.limit()? - p.from_deg.unwrap_or(0.0)).abs() < self.step() {
            return Err(RequestError::new(
                "prescription.to_deg",
                self.limit()?,
                "is within one step of the start: nothing to search",
            )
            .into());
        }
        self.seat.validate()?;
        self.limits.margins()?;
        self.load.wrench_box()?;
        Ok(())
    }

    fn compute(&self, cx: &RunContext) -> Result<ReachAnswer> {
        let from = self.prescription.from_deg.unwrap_or(0.0);
        let limit = self.limit()?;
        let step = self.step();
        let dir = (limit - from).signum();
        let patient = self.prescription.patient_in(None)?;
        let seating = if self.seat.auto {
            // The seat's default thigh angle is the start's (to_deg does not change it).
            let mut whole = self.prescription.clone();
            whole.to_deg = Some(limit);
            Some(Seating::new(
                &whole,
                &patient,
                self.seat.range,
                &self.model,
            )?)
        } else {
            None
        };
        let last_seat = AtomicUsize::new(0);
        let mut trials = Vec::new();
        let mut ask = |to: f64| -> Result<(Outcome, Option<usize>)> {
            crate::interrupt::check()?;
            let t = self.trial(seating.as_ref(), &last_seat, to)?;
            trials.push(ReachTrial {
                to_deg: to,
                runs: t.0.runs,
            });
            cx.progress(trials.len(), 0);
            Ok(t)
        };
        let first = from + dir * step;
        let mut answer = ReachAnswer {
            kind: self.prescription.kind,
            from_deg: from,
            limit_deg: limit,
            reach_deg: None,
            layout: None,
            geometry: None,
            holes: None,
            hip_m: patient.hip_m,
            seat: None,
            margins: None,
            reason: None,
            fails_at_deg: None,
            trials: Vec::new(),
        };
        let at_first = ask(first)?;
        if !at_first.0.runs {
            answer.reason = at_first.0.reason;
            if seating.is_some() {
                // What stops it at the patient's own seat.
                let own = self.trial(None, &last_seat, first)?.0;
                if let Some(r) = own.reason {
                    answer.reason = Some(format!(
                        "{}; at the patient's own seat: {r}",
                        answer.reason.unwrap_or_default()
                    ));
                }
            }
            answer.fails_at_deg = Some(first);
            answer.trials = trials;
            if let Some(seating) = &seating {
                let own = SeatPosition {
                    hip_m: patient.hip_m,
                    hip_deg: None,
                };
                answer.seat = Some(seating.answer(own, 0, None));
            }
            return Ok(answer);
        }
        let whole = ask(limit)?;
        let (mut lo, mut best, mut hi, mut failing) = if whole.0.runs {
            (limit, whole, limit, None)
        } else {
            (first, at_first, limit, Some(whole))
        };
        // Bisection on the end angle; then a look a few degrees beyond, so that a sweep which
        // fails on the way and runs again farther on is not taken for the reach.
        while failing.is_some() {
            while (hi - lo).abs() > step {
                let mid = lo + (hi - lo) / 2.0;
                let t = ask(mid)?;
                if t.0.runs {
                    (lo, best) = (mid, t);
                } else {
                    (hi, failing) = (mid, Some(t));
                }
            }
            let mut farther = None;
            let mut k = 1.0;
            while (hi + dir * (k - 1.0) - from).abs() < (limit - from).abs() && k <= 4.0 {
                let to = (hi + dir * k).clamp(from.min(limit), from.max(limit));
                let t = ask(to)?;
                if t.0.runs {
                    farther = Some((to, t));
                    break;
                }
                k += 1.0;
            }
            match farther {
                Some((to, t)) => {
                    (lo, best) = (to, t);
                    if (limit - to).abs() <= step / 2.0 {
                        failing = None;
                        hi = limit;
                    } else {
                        let end = ask(limit)?;
                        if end.0.runs {
                            (lo, best, failing, hi) = (limit, end, None, limit);
                        } else {
                            (hi, failing) = (limit, Some(end));
                        }
                    }
                }
                None => break,
            }
        }
        let round = |x: f64| (x * 1e6).round() / 1e6;
        answer.reach_deg = Some(round(lo));
        let mut seat_of_reach = None;
        if let Some(seating) = &seating {
            // At the reach, the seat with the largest margin (the search above stopped at the
            // first seat that ran each end).
            let (chosen, running) = seating.best(&self.target(), Some(lo), cx)?;
            let chosen = match chosen {
                Some(t) => t,
                None => super::seat::Tried {
                    index: best.1.unwrap_or(0),
                    outcome: best.0.clone(),
                },
            };
            let position = seating.positions[chosen.index];
            let share = seating.share(&chosen.outcome);
            answer.hip_m = position.hip_m;
            answer.seat = Some(seating.answer(position, running, share));
            seat_of_reach = Some(position);
            best.0 = chosen.outcome;
        }
        let best = best.0;
        answer.layout = best.layout;
        answer.geometry = best.geometry;
        answer.holes = best.holes;
        answer.margins = best.margins;
        if let Some((f, _)) = failing {
            answer.reason = match (
                self.catalogue.is_some() || seating.is_some(),
                answer.geometry,
            ) {
                // On the holes or over the seats: the search's count, and what stops the
                // reach's own layout at the reach's seat.
                (true, Some(g)) => Some(format!(
                    "{}; on the layout {}of the reach: {}",
                    f.reason.unwrap_or_default(),
                    if seating.is_some() { "and seat " } else { "" },
                    self.reason_on(g, seating.as_ref().zip(seat_of_reach.as_ref()), hi)?
                        .unwrap_or_else(|| "it runs".into())
                )),
                _ => f.reason,
            };
            answer.fails_at_deg = Some(round(hi));
        }
        answer.trials = trials;
        Ok(answer)
    }
}

impl ReachRequest {
    fn step(&self) -> f64 {
        self.step_deg.unwrap_or(DEFAULT_REACH_STEP_DEG)
    }
}
