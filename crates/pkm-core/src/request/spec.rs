//! The parts requests share: which robot and layout, which exercise, which time grid, which
//! load, which limits. Each resolves itself against the library and reports a fault as a
//! [`RequestError`] naming its field.

use crate::error::{Error, RequestError, Result};
use crate::feasibility::{Limits, Margins, Profile, Tolerance};
use crate::model::Model;
use crate::robot::{Geometry, JointLimitsChoice, LayoutChanges, Robot};
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::{
    dense_window, read_triplet, DenseGrid, ForceSeries, Recorded, Samples, Trajectory,
    DENSE_STEP_S, MAX_SAMPLES,
};
use crate::wrench::{WrenchBox, WrenchFrame};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The robot preset a request without one gets.
pub const DEFAULT_ROBOT: &str = "upv-3ups-rpu";

/// A robot: a preset name or a robot file (TOML), or the description itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum RobotSpec {
    /// A preset (`upv-3ups-rpu`, `upv-5p`) or the path of a robot file.
    Named(String),
    /// A whole robot description.
    Inline(Box<Robot>),
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec::Named(DEFAULT_ROBOT.into())
    }
}

/// Which robot, with which joint limits, on which anchor layout.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "ModelSpecJson", into = "ModelSpecJson")]
pub struct ModelSpec {
    /// The robot (default `upv-3ups-rpu`).
    pub robot: RobotSpec,
    /// Joint-angle limits (default the robot file's).
    pub joint_limits: Option<JointLimitsChoice>,
    /// The anchor layout (default the robot's default layout).
    pub layout: Option<LayoutSource>,
    /// Changes to the layout's numbers.
    pub set: Option<LayoutChanges>,
    /// The layout's name in answers (default: the preset's or the file's name).
    pub label: Option<String>,
}

/// Which anchor layout: exactly one of these.
#[derive(Debug, Clone, PartialEq)]
pub enum LayoutSource {
    /// One of the robot's hole configurations by name (`cf1`, `original` …).
    Preset(String),
    /// A layout file (TOML: `preset = …`, `[anchors]` or `[design]`).
    File(PathBuf),
    /// The layout's 11 numbers.
    Values(Geometry),
}

/// The JSON form of [`ModelSpec`]: one key per layout source, at most one given.
#[derive(Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct ModelSpecJson {
    /// The robot (default `upv-3ups-rpu`).
    robot: RobotSpec,
    /// Joint-angle limits: `paper`, `lab`, or four numbers in degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    joint_limits: Option<JointLimitsChoice>,
    /// One of the robot's hole configurations by name (default: the robot's default layout).
    #[serde(skip_serializing_if = "Option::is_none")]
    geometry: Option<String>,
    /// A layout file (TOML: `preset = …`, `[anchors]` or `[design]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    geometry_file: Option<PathBuf>,
    /// The layout's 11 numbers R1..R4, β2, β3, r1..r3, α2, α3 (m and rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    geometry_values: Option<Geometry>,
    /// Changes to the layout: `{"R": 0.3, "betaFD": 1.5708}` (m, rad) or the command line's
    /// `"R=0.3,ds=0.1,betaFD=90deg"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    set: Option<LayoutChanges>,
    /// The layout's name in answers (default: the preset's or the file's name).
    #[serde(skip_serializing_if = "Option::is_none")]
    label: Option<String>,
}

impl TryFrom<ModelSpecJson> for ModelSpec {
    type Error = String;
    fn try_from(j: ModelSpecJson) -> std::result::Result<ModelSpec, String> {
        // The parser names the field (`model`); the reason is enough after it.
        let layout =
            one_layout(j.geometry, j.geometry_file, j.geometry_values).map_err(|e| e.reason)?;
        Ok(ModelSpec {
            robot: j.robot,
            joint_limits: j.joint_limits,
            layout,
            set: j.set,
            label: j.label,
        })
    }
}

impl From<ModelSpec> for ModelSpecJson {
    fn from(m: ModelSpec) -> ModelSpecJson {
        let mut j = ModelSpecJson {
            robot: m.robot,
            joint_limits: m.joint_limits,
            set: m.set,
            label: m.label,
            ..ModelSpecJson::default()
        };
        match m.layout {
            Some(LayoutSource::Preset(p)) => j.geometry = Some(p),
            Some(LayoutSource::File(f)) => j.geometry_file = Some(f),
            Some(LayoutSource::Values(v)) => j.geometry_values = Some(v),
            None => {}
        }
        j
    }
}

/// The one layout of a preset, a layout file and the 11 numbers (more than one refused).
pub fn one_layout(
    preset: Option<String>,
    file: Option<PathBuf>,
    values: Option<Geometry>,
) -> std::result::Result<Option<LayoutSource>, RequestError> {
    let given = [
        preset.map(LayoutSource::Preset),
        file.map(LayoutSource::File),
        values.map(LayoutSource::Values),
    ];
    let mut given = given.into_iter().flatten();
    let first = given.next();
    if given.next().is_some() {
        return Err(RequestError::new(
            "model.geometry",
            "",
            "give only one of: a layout preset, a layout file, the 11 numbers",
        ));
    }
    Ok(first)
}

impl ModelSpec {
    /// The robot with its joint limits.
    pub fn robot(&self) -> Result<Robot> {
        let robot = match &self.robot {
            RobotSpec::Named(spec) => {
                Robot::load(spec).map_err(|e| RequestError::from_error("model.robot", "", &e))?
            }
            RobotSpec::Inline(r) => {
                r.validate()
                    .map_err(|e| RequestError::from_error("model.robot", "", &e))?;
                (**r).clone()
            }
        };
        match &self.joint_limits {
            Some(choice) => robot
                .with_joint_limits(choice)
                .map_err(|e| RequestError::from_error("model.joint_limits", "", &e).into()),
            None => Ok(robot),
        }
    }

    /// True when a layout is named (otherwise the robot's default layout is used).
    pub fn any_layout(&self) -> bool {
        self.layout.is_some() || self.set.is_some()
    }

    /// The layout of `robot` the request names (the robot's default when none), labelled.
    pub fn geometry_for(&self, robot: &Robot) -> Result<(Geometry, String)> {
        let (mut g, mut label) = match &self.layout {
            Some(LayoutSource::Preset(p)) => (
                robot
                    .layout(p)
                    .map_err(|e| RequestError::from_error("model.geometry", "", &e))?,
                p.to_ascii_lowercase(),
            ),
            Some(LayoutSource::File(f)) => {
                let named = |e| in_field_of("model.geometry_file", e);
                let text = crate::files::read_text(f).map_err(named)?;
                (
                    Geometry::from_toml_str_with(&text, &f.display().to_string(), &|n| {
                        robot.layout(n)
                    })
                    .map_err(named)?,
                    // The file's stem names the layout (`opt7.toml` → `opt7`).
                    f.file_stem()
                        .and_then(|s| s.to_str())
                        .map_or_else(|| f.display().to_string(), str::to_string),
                )
            }
            Some(LayoutSource::Values(v)) => {
                v.validate()
                    .map_err(|e| RequestError::from_error("model.geometry_values", "", &e))?;
                (*v, "custom".to_string())
            }
            None => robot.default_layout()?,
        };
        if let Some(s) = &self.set {
            g.apply_changes_checked(s)
                .map_err(|e| RequestError::from_error("model.set", "", &e))?;
            label = format!("{label} with {s}");
        }
        if let Some(name) = &self.label {
            // A name shown in answers, reports and file headers: one short line.
            if name.trim().is_empty()
                || name.chars().count() > MAX_LABEL_CHARS
                || name.chars().any(char::is_control)
            {
                return Err(RequestError::new(
                    "model.label",
                    format!("{} characters", name.chars().count()),
                    format!(
                        "a layout's name is one line of 1 to {MAX_LABEL_CHARS} characters, not \
                         blank"
                    ),
                )
                .into());
            }
        }
        Ok((g, self.label.clone().unwrap_or(label)))
    }

    /// The same robot and joint limits, without a layout (for a question that searches its
    /// own layouts).
    pub fn robot_only(&self) -> ModelSpec {
        ModelSpec {
            robot: self.robot.clone(),
            joint_limits: self.joint_limits,
            ..ModelSpec::default()
        }
    }

    /// Refuse a layout (or changes to one) where the question searches its own layouts.
    pub fn refuse_layout(&self, why: &str) -> Result<()> {
        if self.any_layout() {
            let field = if self.layout.is_some() {
                "model.geometry"
            } else {
                "model.set"
            };
            return Err(RequestError::new(field, "", format!("no layout here: {why}")).into());
        }
        Ok(())
    }

    /// The robot's preset layout `name`.
    pub fn preset(robot: RobotSpec, name: impl Into<String>) -> ModelSpec {
        ModelSpec {
            robot,
            layout: Some(LayoutSource::Preset(name.into())),
            ..ModelSpec::default()
        }
    }

    /// The same robot and joint limits on the layout of these 11 numbers, named `label` (a
    /// layout found by a search).
    pub fn on_values(&self, geometry: Geometry, label: Option<String>) -> ModelSpec {
        ModelSpec {
            robot: self.robot.clone(),
            joint_limits: self.joint_limits,
            layout: Some(LayoutSource::Values(geometry)),
            label,
            ..ModelSpec::default()
        }
    }

    /// The robot on its layout, labelled.
    pub fn model(&self) -> Result<Model> {
        let robot = self.robot()?;
        let (g, label) = self.geometry_for(&robot)?;
        Ok(Model::new(robot, g)?.with_label(label))
    }
}

/// Which exercise (one source, or none: the question's default or a refusal), and optionally the
/// patient's force along it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "ExerciseSpecJson", into = "ExerciseSpecJson")]
pub struct ExerciseSpec {
    /// Where the exercise comes from.
    pub source: Option<ExerciseSource>,
    /// The patient's force along the exercise (lab 4 or 6 columns, one row per pose row),
    /// replacing the constant load.
    pub force_file: Option<PathBuf>,
}

/// Where an exercise comes from: exactly one of these.
#[derive(Debug, Clone, PartialEq)]
pub enum ExerciseSource {
    /// A built-in exercise, a trajectory file (`.toml`, or a lab pose file) or a lab folder.
    Named(String),
    /// A lab `ref_cart` file (rows x z θ ψ at 100 Hz, m and rad).
    Cart(PathBuf),
    /// A lab `ref_qinde` file (rows q13 q23 q33 q42 at 100 Hz, m), solved by forward
    /// kinematics with continuation on the chosen layout.
    Qinde(PathBuf),
    /// A lab exercise folder: pose, length and force files of equal row counts.
    LabDir(PathBuf),
    /// The trajectory itself.
    Inline(Box<Trajectory>),
    /// A prescription, generated for its patient.
    Prescription(Box<crate::exercise::Prescription>),
}

impl ExerciseSource {
    /// The request field that gives it (`exercise.name`, `exercise.cart` …).
    pub fn field(&self) -> &'static str {
        match self {
            ExerciseSource::Named(_) => "exercise.name",
            ExerciseSource::Cart(_) => "exercise.cart",
            ExerciseSource::Qinde(_) => "exercise.qinde",
            ExerciseSource::LabDir(_) => "exercise.lab_dir",
            ExerciseSource::Inline(_) => "exercise.inline",
            ExerciseSource::Prescription(_) => "exercise.prescription",
        }
    }
}

/// `error` as a fault of `field`: a file or value error named by the field that gave it, a
/// request error (already named) kept, a path the confinement refused named `field`.
fn in_field_of(field: &str, error: Error) -> Error {
    match error {
        Error::Request(_) => error.in_field(field),
        Error::Interrupted => error,
        other => RequestError::from_error(field, "", &other).into(),
    }
}

/// The JSON form of [`ExerciseSpec`]: one key per source, at most one given.
#[derive(Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct ExerciseSpecJson {
    /// A built-in exercise, a trajectory file (`.toml`, or a lab pose file) or a lab folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    /// A lab `ref_cart` file (rows x z θ ψ at 100 Hz, m and rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    cart: Option<PathBuf>,
    /// A lab `ref_qinde` file (rows q13 q23 q33 q42 at 100 Hz, m), turned into poses by forward
    /// kinematics with continuation on the chosen layout.
    #[serde(skip_serializing_if = "Option::is_none")]
    qinde: Option<PathBuf>,
    /// A lab exercise folder: pose, length and force files of equal row counts.
    #[serde(skip_serializing_if = "Option::is_none")]
    lab_dir: Option<PathBuf>,
    /// The trajectory itself.
    #[serde(skip_serializing_if = "Option::is_none")]
    inline: Option<Trajectory>,
    /// A prescription, generated for its patient (inline, or a patient file's path): the page's
    /// and scripts' way to run a prescription through any question.
    #[serde(skip_serializing_if = "Option::is_none")]
    prescription: Option<crate::exercise::Prescription>,
    /// The patient's force along the exercise (lab 4 or 6 columns, one row per pose row),
    /// replacing the constant load.
    #[serde(skip_serializing_if = "Option::is_none")]
    force_file: Option<PathBuf>,
}

impl TryFrom<ExerciseSpecJson> for ExerciseSpec {
    type Error = String;
    fn try_from(j: ExerciseSpecJson) -> std::result::Result<ExerciseSpec, String> {
        let source = [
            j.name.map(ExerciseSource::Named),
            j.cart.map(ExerciseSource::Cart),
            j.qinde.map(ExerciseSource::Qinde),
            j.lab_dir.map(ExerciseSource::LabDir),
            j.inline.map(|t| ExerciseSource::Inline(Box::new(t))),
            j.prescription
                .map(|p| ExerciseSource::Prescription(Box::new(p))),
        ];
        // The parser names the field (`exercise`); the reason is enough after it.
        let source = one_source(source).map_err(|e| e.reason)?;
        Ok(ExerciseSpec {
            source,
            force_file: j.force_file,
        })
    }
}

impl From<ExerciseSpec> for ExerciseSpecJson {
    fn from(e: ExerciseSpec) -> ExerciseSpecJson {
        let mut j = ExerciseSpecJson {
            force_file: e.force_file,
            ..ExerciseSpecJson::default()
        };
        match e.source {
            Some(ExerciseSource::Named(n)) => j.name = Some(n),
            Some(ExerciseSource::Cart(f)) => j.cart = Some(f),
            Some(ExerciseSource::Qinde(f)) => j.qinde = Some(f),
            Some(ExerciseSource::LabDir(d)) => j.lab_dir = Some(d),
            Some(ExerciseSource::Inline(t)) => j.inline = Some(*t),
            Some(ExerciseSource::Prescription(p)) => j.prescription = Some(*p),
            None => {}
        }
        j
    }
}

/// The one exercise source of those given (more than one refused, naming the second).
pub fn one_source<const N: usize>(
    given: [Option<ExerciseSource>; N],
) -> std::result::Result<Option<ExerciseSource>, RequestError> {
    let mut given = given.into_iter().flatten();
    let first = given.next();
    if let Some(second) = given.next() {
        return Err(RequestError::new(
            second.field(),
            "",
            "give only one of: an exercise name, a lab pose file, a lab length file, a lab \
             folder, a trajectory or a prescription",
        ));
    }
    Ok(first)
}

/// An exercise and what was noticed while reading it (e.g. which layout a lab folder's lengths
/// match).
#[derive(Debug, Clone)]
pub struct ResolvedExercise {
    /// The exercise.
    pub trajectory: Trajectory,
    /// Notes for the user.
    pub notes: Vec<String>,
}

impl ExerciseSpec {
    /// The exercise called `name` (a built-in, a file or a lab folder).
    pub fn named(name: impl Into<String>) -> ExerciseSpec {
        ExerciseSpec::from_source(ExerciseSource::Named(name.into()))
    }

    /// This trajectory.
    pub fn inline(trajectory: Trajectory) -> ExerciseSpec {
        ExerciseSpec::from_source(ExerciseSource::Inline(Box::new(trajectory)))
    }

    /// The exercise from `source`, without a force file.
    pub fn from_source(source: ExerciseSource) -> ExerciseSpec {
        ExerciseSpec {
            source: Some(source),
            force_file: None,
        }
    }

    /// True when an exercise is named.
    pub fn given(&self) -> bool {
        self.source.is_some()
    }

    /// Read the exercise for `model` (a length file is solved on its layout; a lab folder's
    /// lengths are checked against it, or else against the robot's configurations). A path the
    /// file confinement refuses is named as `exercise`.
    pub fn resolve(&self, model: &Model) -> Result<ResolvedExercise> {
        self.read(model).map_err(|e| e.in_field("exercise"))
    }

    fn read(&self, model: &Model) -> Result<ResolvedExercise> {
        let mut notes = Vec::new();
        let Some(source) = &self.source else {
            return Err(RequestError::new(
                "exercise",
                "",
                "no exercise: name a built-in exercise, a trajectory file, a lab pose or length \
                 file, or a lab folder",
            )
            .into());
        };
        let traj = self
            .read_source(source, model, &mut notes)
            .map_err(|e| in_field_of(source.field(), e))?;
        let trajectory = match &self.force_file {
            None => traj,
            Some(f) => {
                let series = ForceSeries::from_file(f)
                    .map_err(|e| RequestError::from_error("exercise.force_file", "", &e))?;
                traj.with_force(series)
                    .map_err(|e| RequestError::from_error("exercise.force_file", "", &e))?
            }
        };
        Ok(ResolvedExercise { trajectory, notes })
    }

    /// A lab folder's exercise (its force file included), with what was noticed reading it.
    fn read_folder(
        &self,
        d: &std::path::Path,
        model: &Model,
        notes: &mut Vec<String>,
    ) -> Result<Trajectory> {
        if self.force_file.is_some() {
            return Err(RequestError::new(
                "exercise.force_file",
                d.display(),
                "a lab folder brings its own force file",
            )
            .into());
        }
        let (t, report) = read_triplet(d, Some(model.robot()), Some(model))
            .map_err(|e| e.context(d.display()))?;
        notes.push(report.summary());
        Ok(t)
    }

    /// The trajectory of `source`; a name that is a folder (and not a built-in's name) is a lab
    /// folder.
    fn read_source(
        &self,
        source: &ExerciseSource,
        model: &Model,
        notes: &mut Vec<String>,
    ) -> Result<Trajectory> {
        let is_folder = |n: &str| {
            crate::files::is_dir(std::path::Path::new(n))
                && !crate::trajectory::builtin_names().contains(&n.to_ascii_lowercase().as_str())
        };
        match source {
            ExerciseSource::LabDir(d) => self.read_folder(d, model, notes),
            ExerciseSource::Named(n) if is_folder(n) => {
                self.read_folder(std::path::Path::new(n), model, notes)
            }
            ExerciseSource::Named(t) => match crate::exercise::robot_exercise(model.robot(), t)? {
                Some(made) => Ok(made),
                None => Trajectory::resolve(t).map_err(|e| {
                    // A robot with exercises of its own names them too.
                    let own: Vec<&str> = crate::exercise::robot_exercises(model.robot())
                        .unwrap_or_default()
                        .iter()
                        .map(|x| x.name)
                        .collect();
                    if own.is_empty() {
                        e
                    } else {
                        e.context(format!(
                            "{} has exercises of its own: {}",
                            model.robot().name,
                            own.join(", ")
                        ))
                    }
                }),
            },
            ExerciseSource::Cart(c) => Ok(Trajectory::Recorded(Recorded::from_cart_file(c)?)),
            ExerciseSource::Qinde(q) => {
                Ok(Trajectory::Recorded(Recorded::from_qinde_file(q, model)?))
            }
            ExerciseSource::Prescription(p) => p
                .patient_in(None)
                .and_then(|patient| crate::exercise::generate(p, &patient))
                .and_then(|e| e.trajectory())
                .map_err(|e| RequestError::from_error("exercise.prescription", "", &e).into()),
            ExerciseSource::Inline(t) => Ok((**t).clone()),
        }
    }
}

/// The time grid: a step (default the controller's 10 ms) or a number of samples, over a
/// window of the exercise (default all of it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SamplingSpec {
    /// Step (s); default 0.01.
    #[serde(rename = "dt_s", alias = "dt", skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Instead of a step, this many samples evenly in time (both ends included).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Start of the window (s).
    #[serde(
        rename = "from_s",
        alias = "from",
        skip_serializing_if = "Option::is_none"
    )]
    pub from: Option<f64>,
    /// End of the window (s).
    #[serde(rename = "to_s", alias = "to", skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
}

/// The longest name a request may give its layout (`model.label`), in characters.
pub const MAX_LABEL_CHARS: usize = 1000;

/// The smallest time step a request may ask for (s): 10 µs, a thousandth of the controller's
/// tick.
pub const MIN_DT_S: f64 = 1e-5;

impl SamplingSpec {
    /// Check what can be checked without the exercise.
    pub fn validate(&self) -> std::result::Result<(), RequestError> {
        if self.dt.is_some() && self.samples.is_some() {
            return Err(RequestError::new(
                "sampling.samples",
                "",
                "give a step or a number of samples, not both",
            ));
        }
        if let Some(dt) = self.dt {
            if !(dt.is_finite() && dt >= MIN_DT_S) {
                return Err(RequestError::new(
                    "sampling.dt_s",
                    crate::text::number(dt),
                    format!("must be a time step of at least {MIN_DT_S} s"),
                ));
            }
        }
        for (given, field) in [(self.from, "sampling.from_s"), (self.to, "sampling.to_s")] {
            if let Some(t) = given {
                if !(t.is_finite() && t >= 0.0) {
                    return Err(RequestError::new(
                        field,
                        crate::text::number(t),
                        "must be a time of at least 0 s into the exercise",
                    ));
                }
            }
        }
        if let (Some(a), Some(b)) = (self.from, self.to) {
            if a >= b {
                return Err(RequestError::new(
                    "sampling.from_s",
                    format!("{} to {} s", crate::text::number(a), crate::text::number(b)),
                    "the window must end after it starts",
                ));
            }
        }
        if let Some(n) = self.samples {
            if !(2..=MAX_SAMPLES).contains(&n) {
                return Err(RequestError::new(
                    "sampling.samples",
                    n,
                    format!("must be at least 2 and at most {MAX_SAMPLES}"),
                ));
            }
        }
        Ok(())
    }

    /// The grid of a question that checks the whole exercise (an optimization's verification,
    /// a hole search): a step or a number of samples. A window is refused, naming `why`.
    pub fn whole_exercise(&self, why: &str) -> std::result::Result<DenseGrid, RequestError> {
        self.validate()?;
        for (given, field) in [(self.from, "sampling.from_s"), (self.to, "sampling.to_s")] {
            if let Some(t) = given {
                return Err(RequestError::new(
                    field,
                    crate::text::number(t),
                    format!("no window here: {why} (check a window of the exercise on its own)"),
                ));
            }
        }
        Ok(match self.samples {
            Some(n) => DenseGrid::Count(n),
            None => DenseGrid::Step(self.dt.unwrap_or(DENSE_STEP_S)),
        })
    }

    /// Sample `traj` on this grid.
    pub fn sample(&self, traj: &Trajectory) -> Result<Samples> {
        self.validate()?;
        let t_end = traj.duration();
        let t0 = self.from.unwrap_or(0.0);
        let t1 = self.to.unwrap_or(t_end);
        if !(t0.is_finite() && t1.is_finite() && t0 >= 0.0 && t1 <= t_end + 1e-12 && t0 < t1) {
            return Err(RequestError::new(
                "sampling.from_s",
                format!("{t0} to {t1} s"),
                format!("the window must satisfy 0 ≤ from < to ≤ {t_end} s"),
            )
            .into());
        }
        let sampled = match self.samples {
            Some(n) => crate::trajectory::sampling::evenly(traj, t0, t1, n),
            None => {
                // A window shorter than the default step is checked at its ends; a step given
                // past the window would check its two ends only, and call it checked.
                let dt = self.dt.unwrap_or(DENSE_STEP_S.min(t1 - t0));
                if dt > t1 - t0 + 1e-9 {
                    return Err(RequestError::new(
                        "sampling.dt_s",
                        crate::text::number(dt),
                        format!(
                            "must be at most the {} s checked (a longer step checks its ends \
                             only)",
                            crate::text::number(t1 - t0)
                        ),
                    )
                    .into());
                }
                dense_window(traj, dt.min(t1 - t0), t0, t1.min(t_end))
            }
        };
        // The sample limit, named by the option that reached it.
        let field = if self.samples.is_some() {
            "sampling.samples"
        } else {
            "sampling.dt_s"
        };
        sampled.map_err(|e| RequestError::from_error(field, "", &e).into())
    }

    /// The grid of a whole exercise checked against it before any work: a step no longer than
    /// the exercise, no more samples than the limit, and (a hole search's) a step within
    /// `step_range` s. Named by the option given.
    pub fn check_grid(
        grid: DenseGrid,
        traj: &Trajectory,
        step_range: Option<[f64; 2]>,
    ) -> std::result::Result<(), RequestError> {
        let t = traj.duration();
        let (step, field, value) = match grid {
            DenseGrid::Step(dt) => (dt, "sampling.dt_s", crate::text::number(dt)),
            DenseGrid::Count(n) => (t / (n.max(2) - 1) as f64, "sampling.samples", n.to_string()),
        };
        if let DenseGrid::Step(dt) = grid {
            if dt > t + 1e-9 {
                return Err(RequestError::new(
                    field,
                    value,
                    format!(
                        "must be at most {}'s {} s (a longer step checks its ends only)",
                        traj.name(),
                        crate::text::number(t)
                    ),
                ));
            }
        }
        let count = (t / step).round() + 1.0;
        let limit = crate::trajectory::sampling::sample_limit();
        if count > limit as f64 {
            return Err(RequestError::new(
                field,
                value,
                format!(
                    "{} samples of {} is more than the limit of {limit}",
                    count,
                    traj.name()
                ),
            ));
        }
        if let Some([lo, hi]) = step_range {
            if !(lo * (1.0 - 1e-9)..=hi * (1.0 + 1e-9)).contains(&step) {
                return Err(RequestError::new(
                    field,
                    value,
                    format!(
                        "a hole search's step must be between {lo} and {hi} s ({} s on {})",
                        crate::text::number(step),
                        traj.name()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The external wrench on the platform (platform frame) and the model switches. Without force,
/// torque or point, a request gets its question's default load.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "LoadSpecJson", into = "LoadSpecJson")]
pub struct LoadSpec {
    /// Force Fx, Fy, Fz (N, platform frame).
    pub force: Option<[f64; 3]>,
    /// Torque (N·m, platform frame).
    pub torque: Option<[f64; 3]>,
    /// Point of application of the force (m, platform frame); default the platform origin.
    pub point: Option<[f64; 3]>,
    /// Add the patient boot to the platform.
    pub payload: bool,
    /// Leave out actuator friction.
    pub no_friction: bool,
    /// The set of wrenches around the nominal one (a box or a polytope, in its frame) that the
    /// force limits must hold for; the margins then report the worst case.
    pub wrench_set: Option<WrenchBox>,
    /// The force model: quasi-static (default, the paper's) or full inverse dynamics.
    pub dynamics: Option<crate::dynamics::Dynamics>,
}

/// The JSON form of [`LoadSpec`]: the wrench set as a box or a polytope's vertices, with its
/// frame.
#[derive(Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
struct LoadSpecJson {
    /// Force Fx, Fy, Fz (N, platform frame).
    #[serde(
        rename = "force_N",
        alias = "force",
        skip_serializing_if = "Option::is_none"
    )]
    force: Option<[f64; 3]>,
    /// Torque (N·m, platform frame).
    #[serde(
        rename = "torque_N_m",
        alias = "torque",
        skip_serializing_if = "Option::is_none"
    )]
    torque: Option<[f64; 3]>,
    /// Point of application of the force (m, platform frame); default the platform origin.
    #[serde(
        rename = "point_m",
        alias = "point",
        skip_serializing_if = "Option::is_none"
    )]
    point: Option<[f64; 3]>,
    /// Add the patient boot to the platform.
    payload: bool,
    /// Leave out actuator friction.
    no_friction: bool,
    /// Half-widths of a box of wrenches around the nominal one (the load, or the exercise's
    /// force file): Fx, Fy, Fz (N), Tx, Ty, Tz (N·m). The force limits (a cap, the capacity)
    /// must then hold for every wrench in it, and the margins report the worst case.
    #[serde(skip_serializing_if = "Option::is_none")]
    wrench_box: Option<[f64; 6]>,
    /// Instead of a box, a polytope: the convex hull of these offsets from the nominal wrench
    /// (`[Fx, Fy, Fz, Tx, Ty, Tz]`, N and N·m); the force limits hold at every vertex, hence
    /// over the hull.
    #[serde(skip_serializing_if = "Option::is_none")]
    wrench_vertices: Option<Vec<[f64; 6]>>,
    /// The frame of the box's (or the polytope's) components (default the platform's, as the
    /// load's).
    #[serde(skip_serializing_if = "Option::is_none")]
    wrench_frame: Option<WrenchFrame>,
    /// The force model: quasi-static (default, the paper's) or full inverse dynamics.
    #[serde(skip_serializing_if = "Option::is_none")]
    dynamics: Option<crate::dynamics::Dynamics>,
}

impl TryFrom<LoadSpecJson> for LoadSpec {
    type Error = String;
    fn try_from(j: LoadSpecJson) -> std::result::Result<LoadSpec, String> {
        Ok(LoadSpec {
            force: j.force,
            torque: j.torque,
            point: j.point,
            payload: j.payload,
            no_friction: j.no_friction,
            // The parser names the field (`load`); the part is named in the reason.
            wrench_set: wrench_set(j.wrench_box, j.wrench_vertices, j.wrench_frame)
                .map_err(|e| e.message_as(e.field.trim_start_matches("load.")))?,
            dynamics: j.dynamics,
        })
    }
}

impl From<LoadSpec> for LoadSpecJson {
    fn from(l: LoadSpec) -> LoadSpecJson {
        let (wrench_box, wrench_vertices, wrench_frame) = match l.wrench_set {
            None => (None, None, None),
            Some(b) if b.is_polytope() => (None, Some(b.vertices), Some(b.frame)),
            Some(b) => (Some(b.half_widths), None, Some(b.frame)),
        };
        LoadSpecJson {
            force: l.force,
            torque: l.torque,
            point: l.point,
            payload: l.payload,
            no_friction: l.no_friction,
            wrench_box,
            wrench_vertices,
            wrench_frame,
            dynamics: l.dynamics,
        }
    }
}

/// The wrench set of a box's half-widths or a polytope's vertices (not both), in `frame`
/// (default the platform's), checked; a frame alone is refused.
pub fn wrench_set(
    half_widths: Option<[f64; 6]>,
    vertices: Option<Vec<[f64; 6]>>,
    frame: Option<WrenchFrame>,
) -> std::result::Result<Option<WrenchBox>, RequestError> {
    match (half_widths, vertices, frame) {
        (None, None, None) => Ok(None),
        (None, None, Some(_)) => Err(RequestError::new(
            "load.wrench_frame",
            "",
            "is the frame of a wrench box: give the box",
        )),
        (Some(_), Some(_), _) => Err(RequestError::new(
            "load.wrench_vertices",
            "",
            "a wrench set is a box or a polytope, not both",
        )),
        (Some(r), None, frame) => WrenchBox::new(r, frame.unwrap_or_default())
            .map(Some)
            .map_err(|e| RequestError::from_error("load.wrench_box", "", &e)),
        (None, Some(v), frame) => WrenchBox::polytope(v, frame.unwrap_or_default())
            .map(Some)
            .map_err(|e| RequestError::from_error("load.wrench_vertices", "", &e)),
    }
}

impl LoadSpec {
    /// The wrench set asked for, checked (a request made in code may hold any numbers).
    pub fn wrench_box(&self) -> Result<Option<WrenchBox>> {
        match &self.wrench_set {
            None => Ok(None),
            Some(b) => {
                let field = if b.is_polytope() {
                    "load.wrench_vertices"
                } else {
                    "load.wrench_box"
                };
                b.validate()
                    .map_err(|e| RequestError::from_error(field, "", &e))?;
                Ok(Some(b.clone()))
            }
        }
    }

    /// True when any part of the wrench is given.
    pub fn given(&self) -> bool {
        self.force.is_some() || self.torque.is_some() || self.point.is_some()
    }

    /// The wrench asked for, or `default` when none is given.
    pub fn load_or(&self, default: ExternalLoad) -> Result<ExternalLoad> {
        if !self.given() {
            return Ok(default);
        }
        let load = ExternalLoad {
            force_n: self.force.unwrap_or_default(),
            torque_n_m: self.torque.unwrap_or_default(),
            point_m: self.point.unwrap_or_default(),
        };
        load.validate()
            .map_err(|e| RequestError::from_error("load", "", &e))?;
        Ok(load)
    }

    /// Payload, friction and dynamics switches.
    pub fn statics(&self) -> StaticsOptions {
        StaticsOptions {
            payload: self.payload,
            friction: !self.no_friction,
            dynamics: self.dynamics.unwrap_or_default(),
        }
    }

    /// Refuse a constant load beside an exercise that carries the patient's force: the force
    /// file replaces it, and it would be silently ignored.
    pub fn refuse_beside_force<'a>(
        &self,
        exercises: impl IntoIterator<Item = &'a Trajectory>,
    ) -> Result<()> {
        if !self.given() {
            return Ok(());
        }
        match exercises.into_iter().find(|t| t.force().is_some()) {
            Some(t) => Err(RequestError::new(
                "load",
                "",
                format!(
                    "exercise {} carries the patient's force ({}), which replaces the constant \
                     load",
                    t.name(),
                    t.force().map_or("", |f| f.source.as_str())
                ),
            )
            .into()),
            None => Ok(()),
        }
    }
}

/// The limits an exercise must respect: a profile, margins on top, the actuator capacity, a
/// build tolerance.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsSpec {
    /// `paper` or `lab` (default: the question's, `paper` for most).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
    /// Keep every actuator this far from both ends of its stroke (mm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stroke_margin_mm: Option<f64>,
    /// Keep every joint angle this far below its limit (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_margin_deg: Option<f64>,
    /// Smallest OTS angle allowed at any instant (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_ots_deg: Option<f64>,
    /// Smallest |det Φx| allowed at any instant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_abs_det: Option<f64>,
    /// Largest |actuator force| allowed at any instant (N).
    #[serde(
        rename = "max_force_N",
        alias = "max_force_n",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_force_n: Option<f64>,
    /// Hold every actuator within the robot's capacity under any profile (`lab` always does).
    pub capacity: bool,
    /// Build tolerance: each of the 11 numbers off by up to ± mm (lengths) or ± deg (angles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<[f64; 2]>,
}

impl LimitsSpec {
    /// The margins asked for (zero when absent).
    pub fn margins(&self) -> Result<Margins> {
        // + 0.0 turns −0 into 0, which prints as "0 mm" rather than "-0 mm".
        let m = Margins {
            stroke_mm: self.stroke_margin_mm.unwrap_or(0.0) + 0.0,
            joint_angle_deg: self.angle_margin_deg.unwrap_or(0.0) + 0.0,
            min_ots_deg: self.min_ots_deg.unwrap_or(0.0) + 0.0,
            min_abs_det: self.min_abs_det.unwrap_or(0.0) + 0.0,
            max_force_n: self.max_force_n.map(|f| f + 0.0),
        };
        m.validate(&|field| {
            match field {
                "stroke_mm" => "limits.stroke_margin_mm",
                "joint_angle_deg" => "limits.angle_margin_deg",
                "min_ots_deg" => "limits.min_ots_deg",
                "min_abs_det" => "limits.min_abs_det",
                _ => "limits.max_force_N",
            }
            .to_string()
        })?;
        Ok(m)
    }

    /// The limits for `model`'s robot under the profile asked for (or `default`): an explicit
    /// joint-limit choice of the model wins over the profile's joint limits.
    pub fn limits(&self, spec: &ModelSpec, model: &Model, default: Profile) -> Result<Limits> {
        let mut limits = Limits::profile_of_layout(
            model.robot(),
            model.geometry(),
            self.profile.unwrap_or(default),
        );
        if spec.joint_limits.is_some() {
            limits.max_joint_angle_deg = model.robot().joint_limits.max_angle_deg;
        }
        if self.capacity {
            limits = limits
                .with_capacity(model.robot())
                .map_err(|e| RequestError::from_error("limits.capacity", "", &e))?;
        }
        Ok(limits
            .with_margins(self.margins()?)
            .map_err(|e| RequestError::from_error("limits", "", &e))?)
    }

    /// The build tolerance, when one is asked for.
    pub fn tolerance(&self) -> Result<Option<Tolerance>> {
        match self.tolerance {
            None => Ok(None),
            Some([mm, deg]) => Tolerance::new(mm, deg)
                .map(Some)
                .map_err(|e| RequestError::from_error("limits.tolerance", "", &e).into()),
        }
    }
}

/// A hole catalogue in a request: `built` (the holes bored for the robot's configurations) or
/// a catalogue file's path as a string, or a catalogue file's text (a page that was handed the
/// file has no path to give).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum CatalogueSpec {
    /// `built` or the path of a catalogue file (TOML).
    Named(String),
    /// A catalogue file's text.
    Text(CatalogueText),
}

/// A catalogue file handed over as text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CatalogueText {
    /// The name its messages cite (the file's name).
    pub source: String,
    /// The TOML text.
    pub toml: String,
}

impl<'de> Deserialize<'de> for CatalogueSpec {
    /// One message for any other shape (serde's own says only "did not match any variant").
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Given {
            Named(String),
            Text(CatalogueText),
        }
        match Given::deserialize(d) {
            Ok(Given::Named(s)) => Ok(CatalogueSpec::Named(s)),
            Ok(Given::Text(t)) => Ok(CatalogueSpec::Text(t)),
            Err(_) => Err(serde::de::Error::custom(
                "catalogue: `built`, a catalogue file's path, or a file's text as \
                 {\"source\": NAME, \"toml\": TEXT}",
            )),
        }
    }
}

impl Default for CatalogueSpec {
    fn default() -> Self {
        CatalogueSpec::Named("built".into())
    }
}

impl From<&str> for CatalogueSpec {
    fn from(s: &str) -> Self {
        CatalogueSpec::Named(s.to_string())
    }
}

impl CatalogueSpec {
    /// The catalogue, validated as a file is (errors cite the file, line and key); `field`
    /// names the request's field in other errors.
    pub fn catalogue(&self, robot: &Robot, field: &str) -> Result<crate::holes::Catalogue> {
        match self {
            CatalogueSpec::Named(s) => catalogue_for(s, robot, field),
            CatalogueSpec::Text(t) => {
                crate::error::refuse_control_chars(&format!("{field}.source"), &t.source)?;
                crate::holes::Catalogue::from_toml_str(&t.toml, &t.source)
            }
        }
    }
}

/// A hole catalogue: `built` (the holes bored for the robot's configurations), or the path of a
/// catalogue file (TOML).
pub fn catalogue_for(spec: &str, robot: &Robot, field: &str) -> Result<crate::holes::Catalogue> {
    catalogue_file(spec, robot, field).map_err(|e| e.in_field(field))
}

fn catalogue_file(spec: &str, robot: &Robot, field: &str) -> Result<crate::holes::Catalogue> {
    if spec.eq_ignore_ascii_case("built") {
        return Ok(crate::holes::Catalogue::built_for(robot));
    }
    let path = std::path::Path::new(spec);
    if !crate::files::exists(path) {
        return Err(RequestError::new(
            field,
            crate::error::quoted(spec),
            "neither `built` nor an existing file",
        )
        .into());
    }
    crate::holes::Catalogue::from_toml_str(&crate::files::read_text(path)?, spec)
}
