//! A therapist's prescription: what the knee does, how fast, how often.

use super::motion::{Motion, Sweep};
use super::patient::Patient;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What the knee does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case", try_from = "String")]
pub enum Kind {
    /// Seated, thigh held (hip angle fixed): knee flexion from φ1 to φ2 and back.
    KneeExtension,
    /// Supine: the foot's height fixed, the hip angle following; knee flexion from φ1 to φ2 and
    /// back.
    HeelSlide,
    /// Knee angles each reached and held (proprioception), thigh held.
    Targets,
    /// Tibial rotation from r1 to r2 and back at a fixed knee angle, thigh held.
    TibialRotation,
    /// Anterior drawer (Lachman-like): the tibia translated anteriorly at a fixed knee angle
    /// with a force ramped along the anterior normal.
    Drawer,
}

impl Kind {
    /// The kinds pkm generates.
    pub const NAMES: [&'static str; 5] = [
        "knee-extension",
        "heel-slide",
        "targets",
        "tibial-rotation",
        "drawer",
    ];

    /// The kind's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::KneeExtension => "knee-extension",
            Kind::HeelSlide => "heel-slide",
            Kind::Targets => "targets",
            Kind::TibialRotation => "tibial-rotation",
            Kind::Drawer => "drawer",
        }
    }

    /// The fields a prescription of this kind takes (besides `kind`, `name`, `description`,
    /// `rate_hz`).
    fn fields(self) -> &'static [&'static str] {
        const SWEEP: [&str; 5] = [
            "speed_deg_s",
            "duration_s",
            "motion",
            "accel_deg_s2",
            "hold_s",
        ];
        match self {
            Kind::KneeExtension | Kind::HeelSlide | Kind::TibialRotation => &[
                "from_deg", "to_deg", "hip_deg", "knee_deg", SWEEP[0], SWEEP[1], SWEEP[2],
                SWEEP[3], SWEEP[4], "reps", "rest_s",
            ],
            Kind::Targets => &[
                "angles_deg",
                "start_deg",
                "return_to_start",
                "hip_deg",
                SWEEP[0],
                SWEEP[1],
                SWEEP[2],
                SWEEP[3],
                SWEEP[4],
                "reps",
                "rest_s",
            ],
            Kind::Drawer => &[
                "knee_deg", "hip_deg", "shift_mm", "force_N", "ramp_s", "motion", "hold_s", "reps",
                "rest_s",
            ],
        }
    }
}

/// What a 2T2R robot cannot do, with the reason.
fn impossible(kind: &str) -> Option<&'static str> {
    match kind {
        "varus" | "valgus" | "varus-valgus" | "abduction" | "adduction" => Some(
            "varus/valgus turns the tibia about the anterior-posterior axis (X), and the \
             3UPS-RPU moves in 2T2R only (translations in X and Z, rotations about Y and the \
             platform normal)",
        ),
        "axial-translation" | "distraction" | "compression" => Some(
            "moving the tibia along its own axis with the thigh held would pull the knee apart \
             or push it in: the leg model keeps the thigh's length, |K - H| = Lf, so the robot \
             can only move the tibia along its axis by moving the whole leg",
        ),
        _ => None,
    }
}

impl std::str::FromStr for Kind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Kind> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        match key.as_str() {
            "knee-extension" => Ok(Kind::KneeExtension),
            "heel-slide" => Ok(Kind::HeelSlide),
            "targets" => Ok(Kind::Targets),
            "tibial-rotation" => Ok(Kind::TibialRotation),
            "drawer" | "lachman" => Ok(Kind::Drawer),
            k => match impossible(k) {
                Some(reason) => Err(Error::input(format!(
                    "kind '{s}' cannot be generated: {reason}"
                ))),
                None => Err(Error::input(format!(
                    "unknown kind '{s}': expected {}",
                    Kind::NAMES.join(", ")
                ))),
            },
        }
    }
}

impl TryFrom<String> for Kind {
    type Error = Error;
    fn try_from(s: String) -> Result<Kind> {
        s.parse()
    }
}

/// Where a prescription's patient comes from: a patient file (a path, relative to the
/// prescription file) or the patient's table itself.
#[derive(Clone, Debug, PartialEq)]
pub enum PatientSource {
    /// A patient file.
    File(PathBuf),
    /// The patient.
    Inline(Box<Patient>),
}

impl Serialize for PatientSource {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            PatientSource::File(p) => p.serialize(s),
            PatientSource::Inline(p) => p.serialize(s),
        }
    }
}

impl schemars::JsonSchema for PatientSource {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "PatientSource".into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A patient file's path (relative to the prescription) or the patient",
            "anyOf": [{ "type": "string" }, g.subschema_for::<Patient>()],
        })
    }
}

impl<'de> Deserialize<'de> for PatientSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        match toml::Value::deserialize(d)? {
            toml::Value::String(s) => Ok(PatientSource::File(PathBuf::from(s))),
            v @ toml::Value::Table(_) => {
                let p = Patient::deserialize(v).map_err(D::Error::custom)?;
                let p = p.validated().map_err(D::Error::custom)?;
                Ok(PatientSource::Inline(Box::new(p)))
            }
            _ => Err(D::Error::custom(
                "patient must be a patient file's path or a [patient] table",
            )),
        }
    }
}

/// A prescription (TOML file, flags or keywords): angles in degrees, times in seconds. Only the
/// fields of its kind may be given; the others are refused. Defaults: `hip_deg` the hip angle
/// that puts the tibia along the platform normal at the start (θ = 0; for a seated patient at
/// 90° of knee flexion, the thigh horizontal), `motion` min-jerk, `accel_deg_s2` 20 (trapezoidal), `hold_s` 1, `reps` 1,
/// `rest_s` 0, `rate_hz` 100, `start_deg` 90 and `return_to_start` true (targets), `ramp_s` 2
/// (drawer).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Prescription {
    /// What the knee does.
    pub kind: Kind,
    /// The exercise's name (default the file's stem, or the kind).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A description (default one written from the prescription).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The patient (a file or a table); required to generate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patient: Option<PatientSource>,
    /// Sweep start: knee flexion (knee-extension, heel-slide) or tibial rotation, internal
    /// positive (tibial-rotation), degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_deg: Option<f64>,
    /// Sweep end (degrees), as `from_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_deg: Option<f64>,
    /// Targets: the knee angles reached and held in turn (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angles_deg: Option<Vec<f64>>,
    /// Targets: the knee angle the exercise starts from (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_deg: Option<f64>,
    /// Targets: return to the start angle after the last target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub return_to_start: Option<bool>,
    /// The fixed knee flexion of a tibial rotation or a drawer (degrees).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knee_deg: Option<f64>,
    /// Hip flexion (the thigh's angle from the downward vertical, degrees): held, or at the
    /// start of a heel slide. Default: the angle that puts the tibia along the platform normal
    /// (θ = 0) at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hip_deg: Option<f64>,
    /// Peak angular speed of each sweep (°/s); or give `duration_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_deg_s: Option<f64>,
    /// Duration of each sweep (s); or give `speed_deg_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// The sweeps' shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// Trapezoidal sweeps: the acceleration (°/s²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel_deg_s2: Option<f64>,
    /// Hold at each end of a sweep, or at each target (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold_s: Option<f64>,
    /// Repetitions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reps: Option<u32>,
    /// Extra rest at the start angle between repetitions (s); for targets, the hold at the start
    /// angle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_s: Option<f64>,
    /// Drawer: the tibia's anterior translation (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shift_mm: Option<f64>,
    /// Drawer: the anterior force reached with the translation (N).
    #[serde(
        default,
        rename = "force_N",
        alias = "force_N",
        skip_serializing_if = "Option::is_none"
    )]
    pub force_n: Option<f64>,
    /// Drawer: the duration of the ramp to full translation and force, and back (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<f64>,
    /// Samples per second (the lab's controller runs at 100 Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
}

/// The most samples one prescription may generate (two hours at 100 Hz).
pub const MAX_EXERCISE_SAMPLES: usize = 720_000;

/// The fastest a prescribed sweep may move (°/s), whether given by its speed or its duration.
pub const MAX_SPEED_DEG_S: f64 = 360.0;

/// One piece of the driven coordinate's schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Phase {
    /// Stay at `value` for `duration` s.
    Hold { value: f64, duration: f64 },
    /// Sweep.
    Move(Sweep),
}

impl Phase {
    pub(crate) fn duration(&self) -> f64 {
        match self {
            Phase::Hold { duration, .. } => *duration,
            Phase::Move(s) => s.duration,
        }
    }

    /// Value, rate and acceleration `t` s into the phase.
    pub(crate) fn at(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Phase::Hold { value, .. } => (*value, 0.0, 0.0),
            Phase::Move(s) => s.at(t),
        }
    }
}

fn range(field: &str, v: Option<f64>, lo: f64, hi: f64, unit: &str) -> Result<()> {
    match v {
        Some(v) if !(v.is_finite() && v >= lo && v <= hi) => Err(Error::input(format!(
            "{field} must be in [{lo}, {hi}] {unit}, got {}",
            crate::text::number(v)
        ))),
        _ => Ok(()),
    }
}

fn positive(field: &str, v: Option<f64>, hi: f64, unit: &str) -> Result<()> {
    match v {
        Some(v) if !(v.is_finite() && v > 0.0 && v <= hi) => Err(Error::input(format!(
            "{field} must be in (0, {hi}] {unit}, got {}",
            crate::text::number(v)
        ))),
        _ => Ok(()),
    }
}

/// Knee flexion accepted (degrees): straight to deep flexion; hyperextension is not prescribed.
pub const KNEE_RANGE_DEG: (f64, f64) = (0.0, 160.0);
/// Tibial rotation accepted (degrees, either way).
pub const TIBIAL_ROTATION_MAX_DEG: f64 = 45.0;
/// Drawer translation accepted (mm).
pub const DRAWER_SHIFT_MAX_MM: f64 = 30.0;

impl Prescription {
    /// An empty prescription of `kind` (every field at its default).
    pub fn new(kind: Kind) -> Prescription {
        Prescription {
            kind,
            name: None,
            description: None,
            patient: None,
            from_deg: None,
            to_deg: None,
            angles_deg: None,
            start_deg: None,
            return_to_start: None,
            knee_deg: None,
            hip_deg: None,
            speed_deg_s: None,
            duration_s: None,
            motion: None,
            accel_deg_s2: None,
            hold_s: None,
            reps: None,
            rest_s: None,
            shift_mm: None,
            force_n: None,
            ramp_s: None,
            rate_hz: None,
        }
    }

    /// Parse a prescription's TOML text; `source` names it in messages. The patient, when
    /// given as a path, stays a path (see [`Prescription::patient_in`]).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Prescription> {
        let p: Prescription =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        p.validate().map_err(|e| e.context(source))?;
        Ok(p)
    }

    /// Is this TOML text a prescription (a top-level `kind` string) rather than a path of
    /// segments?
    pub fn is_prescription_toml(text: &str) -> bool {
        text.parse::<toml::Table>()
            .ok()
            .and_then(|t| t.get("kind").map(|k| k.is_str()))
            .unwrap_or(false)
    }

    /// The patient: inline, or read from its file (a relative path taken from `dir`, the
    /// prescription file's folder).
    pub fn patient_in(&self, dir: Option<&Path>) -> Result<Patient> {
        match &self.patient {
            Some(PatientSource::Inline(p)) => Ok((**p).clone()),
            Some(PatientSource::File(f)) => {
                let path = match dir {
                    Some(d) if f.is_relative() => d.join(f),
                    _ => f.clone(),
                };
                Patient::from_file(&path).map_err(|e| e.context("patient"))
            }
            None => Err(Error::input(
                "patient: a prescription needs the patient's leg (a patient file or a \
                 [patient] table)",
            )),
        }
    }

    /// The fields given, by name.
    fn given(&self) -> Vec<&'static str> {
        let p = self;
        [
            ("from_deg", p.from_deg.is_some()),
            ("to_deg", p.to_deg.is_some()),
            ("angles_deg", p.angles_deg.is_some()),
            ("start_deg", p.start_deg.is_some()),
            ("return_to_start", p.return_to_start.is_some()),
            ("knee_deg", p.knee_deg.is_some()),
            ("hip_deg", p.hip_deg.is_some()),
            ("speed_deg_s", p.speed_deg_s.is_some()),
            ("duration_s", p.duration_s.is_some()),
            ("motion", p.motion.is_some()),
            ("accel_deg_s2", p.accel_deg_s2.is_some()),
            ("hold_s", p.hold_s.is_some()),
            ("reps", p.reps.is_some()),
            ("rest_s", p.rest_s.is_some()),
            ("shift_mm", p.shift_mm.is_some()),
            ("force_N", p.force_n.is_some()),
            ("ramp_s", p.ramp_s.is_some()),
        ]
        .into_iter()
        .filter(|(_, g)| *g)
        .map(|(n, _)| n)
        .collect()
    }

    /// Check the fields against the kind and their domains.
    pub fn validate(&self) -> Result<()> {
        let kind = self.kind;
        if let Some(f) = self
            .given()
            .into_iter()
            .find(|f| !kind.fields().contains(f))
        {
            return Err(Error::input(format!(
                "{f} does not apply to a {} prescription (it takes {})",
                kind.as_str(),
                kind.fields().join(", ")
            )));
        }
        for (f, v) in [("name", &self.name), ("description", &self.description)] {
            if let Some(v) = v {
                crate::error::refuse_control_chars(f, v)?;
            }
        }
        let (klo, khi) = KNEE_RANGE_DEG;
        let rotation = kind == Kind::TibialRotation;
        let (lo, hi) = if rotation {
            (-TIBIAL_ROTATION_MAX_DEG, TIBIAL_ROTATION_MAX_DEG)
        } else {
            (klo, khi)
        };
        range("from_deg", self.from_deg, lo, hi, "°")?;
        range("to_deg", self.to_deg, lo, hi, "°")?;
        range("start_deg", self.start_deg, klo, khi, "°")?;
        range("knee_deg", self.knee_deg, klo, khi, "°")?;
        range("hip_deg", self.hip_deg, 0.0, 180.0, "°")?;
        positive("speed_deg_s", self.speed_deg_s, MAX_SPEED_DEG_S, "°/s")?;
        positive("duration_s", self.duration_s, 3600.0, "s")?;
        positive("accel_deg_s2", self.accel_deg_s2, 10_000.0, "°/s²")?;
        range("hold_s", self.hold_s, 0.0, 3600.0, "s")?;
        range("rest_s", self.rest_s, 0.0, 3600.0, "s")?;
        positive("shift_mm", self.shift_mm, DRAWER_SHIFT_MAX_MM, "mm")?;
        positive(
            "force_N",
            self.force_n,
            crate::trajectory::force::MAX_PATIENT_FORCE_N,
            "N",
        )?;
        positive("ramp_s", self.ramp_s, 600.0, "s")?;
        positive("rate_hz", self.rate_hz, 1000.0, "Hz")?;
        if let Some(r) = self.reps {
            if !(1..=1000).contains(&r) {
                return Err(Error::input(format!("reps must be in 1..=1000, got {r}")));
            }
        }
        if let Some(a) = &self.angles_deg {
            if a.is_empty() || a.len() > 100 {
                return Err(Error::input(format!(
                    "angles_deg must hold 1 to 100 knee angles, got {}",
                    a.len()
                )));
            }
            for (i, v) in a.iter().enumerate() {
                range(&format!("angles_deg[{i}]"), Some(*v), klo, khi, "°")?;
            }
        }
        if self.speed_deg_s.is_some() && self.duration_s.is_some() {
            return Err(Error::input(
                "speed_deg_s and duration_s both given: a sweep is set by its peak speed or by \
                 its duration",
            ));
        }
        if self.accel_deg_s2.is_some() && self.motion != Some(Motion::Trapezoidal) {
            return Err(Error::input(
                "accel_deg_s2 applies to trapezoidal sweeps only (motion = \"trapezoidal\")",
            ));
        }
        let need = |f: &str, v: bool| -> Result<()> {
            if v {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "{f} is required for a {} prescription",
                    kind.as_str()
                )))
            }
        };
        match kind {
            Kind::KneeExtension | Kind::HeelSlide | Kind::TibialRotation => {
                need("from_deg", self.from_deg.is_some())?;
                need("to_deg", self.to_deg.is_some())?;
                if self.from_deg == self.to_deg {
                    return Err(Error::input("from_deg and to_deg are equal: nothing moves"));
                }
                if rotation {
                    need("knee_deg", self.knee_deg.is_some())?;
                } else if self.knee_deg.is_some() {
                    return Err(Error::input(format!(
                        "knee_deg does not apply to a {} (the knee angle is what it sweeps: \
                         from_deg, to_deg)",
                        kind.as_str()
                    )));
                }
                need(
                    "speed_deg_s or duration_s",
                    self.speed_deg_s.is_some() || self.duration_s.is_some(),
                )?;
            }
            Kind::Targets => {
                need("angles_deg", self.angles_deg.is_some())?;
                need(
                    "speed_deg_s or duration_s",
                    self.speed_deg_s.is_some() || self.duration_s.is_some(),
                )?;
            }
            Kind::Drawer => {
                need("knee_deg", self.knee_deg.is_some())?;
                need("shift_mm", self.shift_mm.is_some())?;
                need("force_N", self.force_n.is_some())?;
            }
        }
        Ok(())
    }

    /// The same prescription with every default of its kind written out.
    pub fn resolved(&self) -> Result<Prescription> {
        self.validate()?;
        let mut p = self.clone();
        let kind = p.kind;
        let has = |f: &str| kind.fields().contains(&f);
        if has("motion") {
            p.motion.get_or_insert(Motion::MinJerk);
        }
        if p.motion == Some(Motion::Trapezoidal) {
            p.accel_deg_s2.get_or_insert(20.0);
        }
        p.hold_s.get_or_insert(1.0);
        p.reps.get_or_insert(1);
        p.rest_s.get_or_insert(0.0);
        p.rate_hz
            .get_or_insert(crate::trajectory::lab::LAB_TICK_S.recip());
        match kind {
            Kind::Targets => {
                p.start_deg.get_or_insert(90.0);
                p.return_to_start.get_or_insert(true);
            }
            Kind::Drawer => {
                p.ramp_s.get_or_insert(2.0);
            }
            _ => {}
        }
        Ok(p)
    }

    /// The driven coordinate's schedule (degrees, or the drawer's fraction 0..1) of a
    /// [`resolved`](Prescription::resolved) prescription.
    pub(crate) fn phases(&self) -> Result<Vec<Phase>> {
        let motion = self.motion.unwrap_or_default();
        let accel = self.accel_deg_s2.unwrap_or(20.0);
        let hold = self.hold_s.unwrap_or(1.0);
        let rest = self.rest_s.unwrap_or(0.0);
        let reps = self.reps.unwrap_or(1);
        let sweep = |from: f64, to: f64| -> Result<Sweep> {
            match (self.speed_deg_s, self.duration_s) {
                (Some(v), _) => Sweep::by_speed(from, to, motion, v, accel),
                (None, Some(d)) => {
                    let s = Sweep::by_duration(from, to, motion, d, accel)?;
                    // A duration must not buy the speed that speed_deg_s refuses.
                    if s.peak_speed() > MAX_SPEED_DEG_S * (1.0 + 1e-12) {
                        return Err(Error::input(format!(
                            "duration_s = {} s makes the sweep from {}° to {}° peak at {} °/s \
                             ({}), more than the {MAX_SPEED_DEG_S} °/s a sweep may reach: give at \
                             least {} s",
                            crate::text::number(d),
                            crate::text::number(from),
                            crate::text::number(to),
                            crate::text::fixed(s.peak_speed(), 1),
                            motion.as_str(),
                            crate::text::fixed(d * s.peak_speed() / MAX_SPEED_DEG_S, 3)
                        )));
                    }
                    Ok(s)
                }
                (None, None) => Err(Error::input("speed_deg_s or duration_s is required")),
            }
        };
        let mut phases = Vec::new();
        let hold_at = |phases: &mut Vec<Phase>, value: f64, duration: f64| {
            if duration > 0.0 {
                phases.push(Phase::Hold { value, duration });
            }
        };
        match self.kind {
            Kind::KneeExtension | Kind::HeelSlide | Kind::TibialRotation => {
                let (a, b) = (self.from_deg.unwrap_or(0.0), self.to_deg.unwrap_or(0.0));
                hold_at(&mut phases, a, hold);
                for r in 0..reps {
                    phases.push(Phase::Move(sweep(a, b)?));
                    hold_at(&mut phases, b, hold);
                    phases.push(Phase::Move(sweep(b, a)?));
                    hold_at(&mut phases, a, hold + if r + 1 < reps { rest } else { 0.0 });
                }
            }
            Kind::Targets => {
                let start = self.start_deg.unwrap_or(90.0);
                let back = self.return_to_start.unwrap_or(true);
                let angles = self.angles_deg.clone().unwrap_or_default();
                hold_at(&mut phases, start, rest);
                let mut at = start;
                for _ in 0..reps {
                    for &target in &angles {
                        if target != at {
                            phases.push(Phase::Move(sweep(at, target)?));
                        }
                        hold_at(&mut phases, target, hold);
                        at = target;
                    }
                    if back && at != start {
                        phases.push(Phase::Move(sweep(at, start)?));
                        hold_at(&mut phases, start, rest);
                        at = start;
                    }
                }
            }
            Kind::Drawer => {
                let ramp = self.ramp_s.unwrap_or(2.0);
                for r in 0..reps {
                    phases.push(Phase::Move(Sweep::by_duration(
                        0.0, 1.0, motion, ramp, 0.0,
                    )?));
                    hold_at(&mut phases, 1.0, hold);
                    phases.push(Phase::Move(Sweep::by_duration(
                        1.0, 0.0, motion, ramp, 0.0,
                    )?));
                    if r + 1 < reps {
                        hold_at(&mut phases, 0.0, rest.max(hold));
                    }
                }
            }
        }
        if phases.is_empty() {
            return Err(Error::input(
                "the prescription moves nothing and holds nothing",
            ));
        }
        Ok(phases)
    }

    /// A one-line description of the prescription (resolved).
    pub fn summary(&self) -> String {
        let f = |v: Option<f64>| crate::text::number(v.unwrap_or(0.0));
        let pace = match (self.speed_deg_s, self.duration_s) {
            (Some(v), _) => format!("at {} °/s peak", crate::text::number(v)),
            (_, Some(d)) => format!("{} s per sweep", crate::text::number(d)),
            _ => String::new(),
        };
        let motion = self.motion.unwrap_or_default().as_str();
        let reps = self.reps.unwrap_or(1);
        let hold = f(self.hold_s);
        match self.kind {
            Kind::KneeExtension | Kind::HeelSlide => format!(
                "{} {}°→{}° knee flexion {pace} ({motion}), hold {hold} s, {reps} rep(s){}",
                self.kind.as_str(),
                f(self.from_deg),
                f(self.to_deg),
                self.hip_deg.map_or(String::new(), |h| format!(
                    ", hip {}°",
                    crate::text::number(h)
                ))
            ),
            Kind::TibialRotation => format!(
                "tibial rotation {}°→{}° (internal +) at knee {}° {pace} ({motion}), hold {hold} \
                 s, {reps} rep(s)",
                f(self.from_deg),
                f(self.to_deg),
                f(self.knee_deg)
            ),
            Kind::Targets => format!(
                "knee targets {:?}° from {}° {pace} ({motion}), hold {hold} s, {reps} rep(s)",
                self.angles_deg.clone().unwrap_or_default(),
                f(self.start_deg)
            ),
            Kind::Drawer => format!(
                "anterior drawer at knee {}°: {} mm and {} N over {} s ({motion}), hold {hold} s, \
                 {reps} rep(s)",
                f(self.knee_deg),
                f(self.shift_mm),
                f(self.force_n),
                f(self.ramp_s)
            ),
        }
    }

    /// The prescription file's text (TOML), the patient included as a `[patient]` table when
    /// inline.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self)
            .map_err(|e| Error::Output(format!("cannot write the prescription: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_and_impossible_ones() {
        assert_eq!(
            "Knee_Extension".parse::<Kind>().unwrap(),
            Kind::KneeExtension
        );
        for k in ["varus", "valgus", "varus-valgus"] {
            let e = k.parse::<Kind>().unwrap_err().to_string();
            assert!(
                e.contains("2T2R") && e.contains("cannot be generated"),
                "{e}"
            );
        }
        let e = "axial-translation".parse::<Kind>().unwrap_err().to_string();
        assert!(e.contains("|K - H| = Lf"), "{e}");
        let e = "squat".parse::<Kind>().unwrap_err().to_string();
        assert!(e.contains("unknown kind") && e.contains("drawer"), "{e}");
    }

    #[test]
    fn fields_are_checked_against_the_kind() {
        let text = "kind = \"knee-extension\"\nfrom_deg = 30\nto_deg = 90\nspeed_deg_s = 10\n";
        let p = Prescription::from_toml_str(text, "p.toml").unwrap();
        assert_eq!(p.from_deg, Some(30.0));
        for (extra, needle) in [
            (
                "shift_mm = 5\n",
                "shift_mm does not apply to a knee-extension",
            ),
            ("duration_s = 4\n", "both given"),
            ("accel_deg_s2 = 20\n", "trapezoidal sweeps only"),
            ("knee_deg = 30\n", "knee_deg does not apply"),
            ("reps = 0\n", "reps"),
            ("hold_s = -1\n", "hold_s"),
            ("colour = 3\n", "colour"),
        ] {
            let e = Prescription::from_toml_str(&format!("{text}{extra}"), "p.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("p.toml") && e.contains(needle), "{needle}: {e}");
        }
        let e = Prescription::from_toml_str("kind = \"varus\"\n", "p.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml:1") && e.contains("2T2R"), "{e}");
        let e = Prescription::from_toml_str("kind = \"knee-extension\"\nto_deg = 170\n", "p")
            .unwrap_err()
            .to_string();
        assert!(e.contains("to_deg must be in [0, 160]"), "{e}");
        let e = Prescription::from_toml_str("kind = \"drawer\"\nknee_deg = 25\n", "p")
            .unwrap_err()
            .to_string();
        assert!(e.contains("shift_mm is required"), "{e}");
        assert!(Prescription::is_prescription_toml(text));
        assert!(!Prescription::is_prescription_toml("[start]\nx_m = 0\n"));
    }

    #[test]
    fn schedule_of_a_knee_extension() {
        let mut p = Prescription::new(Kind::KneeExtension);
        p.from_deg = Some(30.0);
        p.to_deg = Some(90.0);
        p.speed_deg_s = Some(10.0);
        p.hold_s = Some(2.0);
        p.reps = Some(3);
        p.rest_s = Some(5.0);
        let phases = p.resolved().unwrap().phases().unwrap();
        // hold, then per rep: up, hold, down, hold (+ rest between reps).
        assert_eq!(phases.len(), 1 + 3 * 4);
        let total: f64 = phases.iter().map(|ph| ph.duration()).sum();
        assert!((total - (2.0 + 3.0 * (2.0 * 11.25 + 2.0 + 2.0) + 2.0 * 5.0)).abs() < 1e-9);
    }
}
