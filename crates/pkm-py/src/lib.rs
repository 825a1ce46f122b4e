//! Python bindings of `pkm-core` (the module `pkm._pkm`, re-exported by the `pkm` package).
//!
//! Names mirror the library; keyword arguments are the CLI's option names. Every result is a
//! [`PkmResult`] whose `to_dict()` is the CLI's JSON for the same inputs. Long calls release the
//! interpreter, report progress to an optional callback, and stop on Ctrl-C (the library's
//! cooperative [`pkm_core::interrupt`]).

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pkm_core::certify::DEFAULT_MAX_BOXES;
use pkm_core::design::SolverKind;
use pkm_core::request::{
    Question, RunContext, DEFAULT_DENSE_ROUNDS, DEFAULT_MAX_EVALS, DEFAULT_RANKING, DEFAULT_SEED,
    DEFAULT_STARTS, DEFAULT_VARS, DEFAULT_VIA,
};

use pkm_core::kinematics::Pose;
use pkm_core::request::CalibrateRequest;
use pkm_core::request::{
    CertifyRequest, CheckRequest, ExerciseSpec, FkRequest, HolesRequest, LayoutSource, LimitsSpec,
    LoadSpec, ModelSpec, OptimizeRequest, PlanRequest, RobotSpec, SamplingSpec, SessionRequest,
    StudyRequest,
};
use pkm_core::robot::{Design4, Design7, MobilePlatform};
use pkm_core::statics::{ExternalLoad, PoseMotion, StaticsOptions};
use pkm_core::trajectory::{dense, Trajectory as CoreTrajectory};

use pkm_core::{Error, Model};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A library error as a Python exception: bad input is `ValueError` with the library's message.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        Error::Request(r) => PyValueError::new_err(r.message_as(&keyword_of(&r.field))),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// The keyword argument that sets a request's field.
fn keyword_of(field: &str) -> String {
    match field {
        f if f.starts_with("exercise") => "exercise".into(),
        "model.robot" => "robot".into(),
        f if f.starts_with("model.") => "geometry".into(),
        "load" | "load.force_N" => "load".into(),
        "sampling.dt_s" => "dt".into(),
        "limits" => "margins".into(),
        // Python's keywords are lower case (`max_force_n` for `limits.max_force_N`).
        f => f.rsplit('.').next().unwrap_or(f).to_lowercase(),
    }
}

/// The robot part of a request, without a layout (a search's, or the default one).
fn robot_only(robot: &Robot) -> ModelSpec {
    ModelSpec {
        robot: RobotSpec::Inline(Box::new((*robot.inner).clone())),
        ..ModelSpec::default()
    }
}

/// The robot-and-layout part of a request for these objects.
fn model_spec(robot: &Robot, geometry: &Geometry) -> ModelSpec {
    ModelSpec {
        layout: Some(LayoutSource::Values(geometry.inner)),
        label: Some(geometry.label.clone()),
        ..robot_only(robot)
    }
}

/// The load part of a request from the keyword arguments shared by check, certify and
/// optimize: the constant force, payload, friction and the wrench box with its frame.
fn load_spec(
    force: Option<[f64; 3]>,
    payload: bool,
    no_friction: bool,
    wrench_box: Option<[f64; 6]>,
    wrench_frame: Option<String>,
    wrench_polytope: Option<std::path::PathBuf>,
    dynamics: Option<String>,
) -> PyResult<LoadSpec> {
    let frame = wrench_frame
        .map(|f| f.parse().map_err(|e: Error| e.context("wrench_frame")))
        .transpose()
        .map_err(py_err)?;
    let polytope = match wrench_polytope {
        None => None,
        Some(_) if wrench_box.is_some() || frame.is_some() => {
            return Err(PyValueError::new_err(
                "wrench_polytope: the polytope file states its frame, and a wrench set is a box \
                 or a polytope: give wrench_box (and wrench_frame) or wrench_polytope",
            ))
        }
        Some(path) => Some(
            pkm_core::wrench::WrenchBox::from_toml_file(&path)
                .map_err(|e| e.context("wrench_polytope"))
                .map_err(py_err)?,
        ),
    };
    let wrench_set = match polytope {
        Some(p) => Some(p),
        None => {
            pkm_core::request::wrench_set(wrench_box, None, frame).map_err(|e| py_err(e.into()))?
        }
    };
    Ok(LoadSpec {
        force,
        payload,
        no_friction,
        wrench_set,
        dynamics: dynamics_of(dynamics)?,
        ..LoadSpec::default()
    })
}

/// The `dynamics` keyword: `"quasi-static"` (default) or `"full"`.
fn dynamics_of(d: Option<String>) -> PyResult<Option<pkm_core::dynamics::Dynamics>> {
    d.map(|d| d.parse().map_err(|e: Error| e.context("dynamics")))
        .transpose()
        .map_err(py_err)
}

fn ok<T>(r: pkm_core::Result<T>) -> PyResult<T> {
    r.map_err(py_err)
}

/// A robot description (`pkm robot show`).
#[pyclass(module = "pkm", frozen)]
#[derive(Clone)]
struct Robot {
    inner: Arc<pkm_core::robot::Robot>,
}

#[pymethods]
impl Robot {
    /// A built-in robot by name (`upv-3ups-rpu`, the lab's).
    #[staticmethod]
    #[pyo3(signature = (name = "upv-3ups-rpu"))]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Robot {
            inner: Arc::new(ok(pkm_core::robot::Robot::preset(name))?),
        })
    }

    /// A robot from the text of a robot TOML file (`pkm robot show` prints one).
    #[staticmethod]
    #[pyo3(signature = (text, source = "robot.toml"))]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Ok(Robot {
            inner: Arc::new(ok(pkm_core::robot::Robot::from_toml_str(text, source))?),
        })
    }

    /// A robot from a dict of a robot file's keys (e.g. `calibrate(...)["calibrated_robot"]`).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = py.import("json")?.call_method1("dumps", (d,))?.extract()?;
        let robot: pkm_core::robot::Robot = serde_json::from_str(&text)
            .map_err(|e| PyValueError::new_err(format!("robot: {e}")))?;
        ok(robot.validate())?;
        Ok(Robot {
            inner: Arc::new(robot),
        })
    }

    /// The description as TOML.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    fn __repr__(&self) -> String {
        format!("Robot('{}')", self.inner.name)
    }
}

/// An anchor layout: the 11 numbers (m, rad) and a label.
#[pyclass(module = "pkm", frozen)]
#[derive(Clone)]
struct Geometry {
    inner: pkm_core::robot::Geometry,
    label: String,
}

#[pymethods]
impl Geometry {
    /// A hole configuration of `robot` (default the 3UPS-RPU: `cf0`..`cf8`, `original` =
    /// `cf0`; the 5p: `cf1`..`cf8`).
    #[staticmethod]
    #[pyo3(signature = (name, robot = None))]
    fn preset(name: &str, robot: Option<&Robot>) -> PyResult<Self> {
        let inner = match robot {
            Some(r) => ok(r.inner.layout(name))?,
            None => ok(pkm_core::robot::Geometry::preset(name))?,
        };
        Ok(Geometry {
            inner,
            label: name.to_ascii_lowercase(),
        })
    }

    /// The 11 numbers R1, R2, R3, R4, β2, β3, r1, r2, r3, α2, α3 (m, rad), as
    /// `--geometry-values`.
    #[staticmethod]
    fn from_values(values: Vec<f64>) -> PyResult<Self> {
        let text: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
        let g = ok(pkm_core::robot::Geometry::from_values(&text.join(",")))?;
        Ok(Geometry {
            inner: g,
            label: "custom".into(),
        })
    }

    /// The paper's 7 variables R, Rm, ds, β_FD, β_FI, β_MD, β_MI (m, rad).
    #[staticmethod]
    fn from_seven(values: Vec<f64>) -> PyResult<Self> {
        let [r, rm, ds, fd, fi, md, mi]: [f64; 7] = values.try_into().map_err(|v: Vec<f64>| {
            PyValueError::new_err(format!("from_seven: expected 7 numbers, got {}", v.len()))
        })?;
        let g = Design7 {
            base_radius: r,
            platform_radius: rm,
            strut_offset: ds,
            beta_fd: fd,
            beta_fi: fi,
            beta_md: md,
            beta_mi: mi,
        }
        .geometry();
        ok(g.validate())?;
        Ok(Geometry {
            inner: g,
            label: "custom".into(),
        })
    }

    /// The paper's 4 variables R, ds, β_FD, β_FI (m, rad) with a mobile platform
    /// (Rm, β_MD, β_MI) (m, rad; default the paper's median).
    #[staticmethod]
    #[pyo3(signature = (values, mobile = None))]
    fn from_four(values: Vec<f64>, mobile: Option<[f64; 3]>) -> PyResult<Self> {
        let [r, ds, fd, fi]: [f64; 4] = values.try_into().map_err(|v: Vec<f64>| {
            PyValueError::new_err(format!("from_four: expected 4 numbers, got {}", v.len()))
        })?;
        let m = match mobile {
            Some([rm, md, mi]) => MobilePlatform {
                platform_radius: rm,
                beta_md: md,
                beta_mi: mi,
            },
            None => pkm_core::robot::MobilePlatform::paper_median(),
        };
        let g = Design4 {
            base_radius: r,
            strut_offset: ds,
            beta_fd: fd,
            beta_fi: fi,
        }
        .with_mobile(&m)
        .geometry();
        ok(g.validate())?;
        Ok(Geometry {
            inner: g,
            label: "custom".into(),
        })
    }

    /// The 11 numbers (m, rad).
    fn values(&self) -> Vec<f64> {
        self.inner.to_array().to_vec()
    }

    /// The label reports use (`cf1`, or `custom`).
    #[getter]
    fn label(&self) -> String {
        self.label.clone()
    }

    fn __repr__(&self) -> String {
        format!("Geometry('{}', {:?})", self.label, self.inner.to_array())
    }
}

/// Sample times (N,) and poses (N, 4).
type TimesAndPoses<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// An exercise: analytic (built-in or TOML) or recorded (a lab file).
#[pyclass(module = "pkm", frozen)]
#[derive(Clone)]
struct Trajectory {
    inner: CoreTrajectory,
}

#[pymethods]
impl Trajectory {
    /// A built-in exercise (`tr1`..`tr8`, `tr8-paper`, `tr1-experiment`).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(Trajectory {
            inner: ok(pkm_core::trajectory::builtin(name))?,
        })
    }

    /// An analytic exercise from the text of a trajectory TOML file.
    #[staticmethod]
    #[pyo3(signature = (text, source = "trajectory.toml"))]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Ok(Trajectory {
            inner: CoreTrajectory::Analytic(ok(pkm_core::trajectory::Path::from_toml_str(
                text, source,
            ))?),
        })
    }

    /// A file: `*.toml` as an analytic exercise, anything else as a lab pose file (`ref_cart`).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Ok(Trajectory {
            inner: ok(CoreTrajectory::from_file(&path))?,
        })
    }

    /// A lab exercise folder (pose, length and force files of equal row counts); with
    /// `robot` and `geometry`, its lengths are checked against their inverse kinematics
    /// (within 0.1 mm), as `pkm check --lab-dir`.
    #[staticmethod]
    #[pyo3(signature = (folder, robot = None, geometry = None))]
    fn from_lab_dir(
        folder: std::path::PathBuf,
        robot: Option<&Robot>,
        geometry: Option<&Geometry>,
    ) -> PyResult<Self> {
        let model = match (robot, geometry) {
            (Some(r), Some(g)) => Some(model_of(r, g)?),
            (_, None) => None,
            (None, Some(_)) => {
                return Err(PyValueError::new_err(
                    "from_lab_dir: a geometry goes with its robot (robot=…)",
                ))
            }
        };
        let (inner, _) = ok(pkm_core::trajectory::read_triplet(
            &folder,
            robot.map(|r| &*r.inner),
            model.as_ref(),
        ))?;
        Ok(Trajectory { inner })
    }

    /// The same exercise with the patient's force along it from a force file (the lab's 4
    /// columns Fx Fz My Mz or 6 columns Fx Fy Fz Mx My Mz; by the patient on the platform,
    /// fixed-frame axes, about the platform origin), replacing the constant load.
    fn with_force_file(&self, path: std::path::PathBuf) -> PyResult<Self> {
        let series = ok(pkm_core::trajectory::ForceSeries::from_file(&path))?;
        Ok(Trajectory {
            inner: ok(self.inner.clone().with_force(series))?,
        })
    }

    /// True when the exercise carries the patient's force.
    #[getter]
    fn has_force(&self) -> bool {
        self.inner.force().is_some()
    }

    /// Its name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Sample every `dt` seconds (ending exactly at the end): times (N,) and poses (N, 4), in
    /// m and rad.
    #[pyo3(signature = (dt = 0.01))]
    fn sample<'py>(&self, py: Python<'py>, dt: f64) -> PyResult<TimesAndPoses<'py>> {
        let s = ok(dense(&self.inner, dt))?;
        let n = s.len();
        let poses: Vec<f64> = s
            .states
            .iter()
            .flat_map(|st| st.pose.iter().copied())
            .collect();
        Ok((
            s.times.into_pyarray(py),
            poses.into_pyarray(py).reshape([n, 4])?,
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory('{}', {:.2} s)",
            self.inner.name(),
            self.inner.duration()
        )
    }
}

/// A built-in exercise name, a trajectory file, or a `Trajectory`.
#[derive(FromPyObject)]
enum Exercise {
    Object(Py<Trajectory>),
    Name(String),
}

impl Exercise {
    /// The exercise part of a request.
    fn spec(self) -> ExerciseSpec {
        match self {
            Exercise::Object(t) => ExerciseSpec::inline(t.get().inner.clone()),
            Exercise::Name(n) => ExerciseSpec::named(n),
        }
    }
}

/// One exercise or a list of them.
#[derive(FromPyObject)]
enum Exercises {
    One(Exercise),
    Many(Vec<Exercise>),
}

impl Exercises {
    fn into_vec(self) -> Vec<Exercise> {
        match self {
            Exercises::One(e) => vec![e],
            Exercises::Many(v) => v,
        }
    }
}

/// A result: what the CLI prints with `--json`, and the honest verdict.
#[pyclass(module = "pkm", frozen)]
struct PkmResult {
    kind: &'static str,
    json: String,
    feasible: bool,
}

impl PkmResult {
    fn of<T: serde::Serialize>(kind: &'static str, value: &T, feasible: bool) -> PyResult<Self> {
        let json = serde_json::to_string(value)
            .map_err(|e| PyValueError::new_err(format!("cannot serialize the result: {e}")))?;
        Ok(PkmResult {
            kind,
            json,
            feasible,
        })
    }
}

#[pymethods]
impl PkmResult {
    /// The result as Python objects: equal to the CLI's JSON for the same inputs.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.json.as_str(),))
    }

    /// The CLI's JSON text.
    fn to_json(&self) -> String {
        self.json.clone()
    }

    /// The honest verdict: a feasible check, a usable layout, a certificate, every exercise
    /// served. False is an answer, not an error.
    #[getter]
    fn feasible(&self) -> bool {
        self.feasible
    }

    /// Which call produced it (`check`, `optimize`, ...).
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.to_dict(py)?.get_item(key)
    }

    fn __repr__(&self) -> String {
        format!(
            "PkmResult(kind='{}', feasible={})",
            self.kind, self.feasible
        )
    }
}

/// The load: `(fx, fy, fz)` N at the platform origin, the paper's (45, 0, −45) N by default.
fn load_of(load: Option<[f64; 3]>) -> PyResult<ExternalLoad> {
    let l = match load {
        Some(f) => ExternalLoad {
            force_n: f,
            ..ExternalLoad::none()
        },
        None => ExternalLoad::paper(),
    };
    ok(l.validate())?;
    Ok(l)
}

/// The limits options every command shares, named as the CLI's.
#[derive(Default)]
struct LimitsKw {
    profile: Option<String>,
    stroke_margin_mm: Option<f64>,
    angle_margin_deg: Option<f64>,
    min_ots_deg: Option<f64>,
    min_abs_det: Option<f64>,
    max_force_n: Option<f64>,
    tolerance: Option<(f64, f64)>,
    capacity: bool,
}

impl LimitsKw {
    /// The limits part of a request.
    fn spec(&self) -> PyResult<LimitsSpec> {
        Ok(LimitsSpec {
            profile: self
                .profile
                .as_deref()
                .map(|p| ok(p.parse().map_err(|e: Error| e.context("profile"))))
                .transpose()?,
            stroke_margin_mm: self.stroke_margin_mm,
            angle_margin_deg: self.angle_margin_deg,
            min_ots_deg: self.min_ots_deg,
            min_abs_det: self.min_abs_det,
            max_force_n: self.max_force_n,
            capacity: self.capacity,
            tolerance: self.tolerance.map(|(mm, deg)| [mm, deg]),
        })
    }
}

/// Progress and Ctrl-C while the interpreter is released: the callback (if any) gets the
/// number of steps done; a pending KeyboardInterrupt cancels this call's job (its own token:
/// nothing else running in the process is stopped).
struct Watch {
    callback: Option<Py<PyAny>>,
    done: std::sync::atomic::AtomicUsize,
    interrupted: AtomicBool,
    token: pkm_core::interrupt::CancelToken,
    /// The callback's exception (raised on a worker thread, re-raised by the caller).
    error: std::sync::Mutex<Option<PyErr>>,
}

/// The `progress` keyword checked before any work: a callable or None.
fn callable(py: Python<'_>, progress: Option<Py<PyAny>>) -> PyResult<Option<Py<PyAny>>> {
    match &progress {
        Some(p) if !p.bind(py).is_callable() => {
            Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "progress: expected a callable taking the number of steps done, got {}",
                p.bind(py)
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "an object".into())
            )))
        }
        _ => Ok(progress),
    }
}

impl Watch {
    fn new(callback: Option<Py<PyAny>>) -> Self {
        Watch {
            callback,
            done: Default::default(),
            interrupted: AtomicBool::new(false),
            token: Default::default(),
            error: std::sync::Mutex::new(None),
        }
    }

    fn stop(&self, error: Option<PyErr>) {
        if let (Some(e), Ok(mut slot)) = (error, self.error.lock()) {
            slot.get_or_insert(e);
        }
        self.interrupted.store(true, Ordering::SeqCst);
        self.token.cancel();
    }

    fn step(&self) {
        if self.interrupted.load(Ordering::Relaxed) {
            self.done.fetch_add(1, Ordering::Relaxed);
            return;
        }
        Python::attach(|py| {
            // Counted under the interpreter's lock, so that steps of several threads reach the
            // callback in order (counted before it, two threads could deliver 12 before 11).
            let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(cb) = &self.callback {
                // A failing callback stops the computation; its error is re-raised.
                if let Err(e) = cb.call1(py, (n,)) {
                    self.stop(Some(e));
                }
            }
        });
    }

    fn finish<T>(&self, r: pkm_core::Result<T>) -> PyResult<T> {
        if self.interrupted.load(Ordering::SeqCst) {
            if let Some(e) = self.error.lock().ok().and_then(|mut e| e.take()) {
                return Err(e);
            }
            return Err(PyKeyboardInterrupt::new_err("interrupted"));
        }
        ok(r)
    }
}

/// Run a long computation with the interpreter released, on a thread of its own, while this
/// (the main) thread watches for Ctrl-C: Python runs signal handlers on the main thread only.
fn run_released<T: Send>(
    py: Python<'_>,
    watch: &Watch,
    f: impl FnOnce() -> pkm_core::Result<T> + Send,
) -> PyResult<T> {
    let r = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            let worker = scope.spawn(move || {
                let _ = tx.send(());
                // On threads of its own that watch this call's token.
                pkm_core::interrupt::run_cancellable(&watch.token, 0, f).and_then(|r| r)
            });
            let _ = rx.recv();
            while !worker.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(10));
                Python::attach(|py| {
                    if let Err(e) = py.check_signals() {
                        watch.stop(Some(e));
                    }
                });
            }
            worker.join()
        })
    });
    match r {
        Ok(r) => watch.finish(r),
        Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "pkm: the computation failed unexpectedly (a panic); please report it",
        )),
    }
}

fn model_of(robot: &Robot, geometry: &Geometry) -> PyResult<Model> {
    Ok(ok(Model::new(robot.inner.clone(), geometry.inner))?.with_label(geometry.label.clone()))
}

/// The most poses one `evaluate` call takes (about 1.4 GB of outputs, a second or two).
const MAX_EVALUATE_POSES: usize = 10_000_000;

/// Evaluate N poses (an (N, 4) array, m and rad; at most 10,000,000 rows) of a layout: a dict of arrays `q` (N, 4),
/// `det` (N,), `ots_min_deg` (N,), `joint_angles_deg` (N, 4), `forces_N` (N, 4, NaN where Φx is
/// singular), `inertial_forces_N` (N, 4: the share of each force the bodies' inertia asks, part
/// of `forces_N` when `dynamics="full"`, left out of them by default). The load is the paper's
/// patient load F = (45, 0, −45) N unless `load` is given (`pkm pose` has none by default);
/// friction follows the velocities, inertia the velocities and `accelerations` (zero when
/// omitted); `dynamics` is `"quasi-static"` (default) or `"full"`.
#[pyfunction]
#[pyo3(signature = (robot, geometry, poses, velocities = None, load = None, payload = false, no_friction = false, accelerations = None, dynamics = None))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    robot: &Robot,
    geometry: &Geometry,
    poses: PyReadonlyArray2<'py, f64>,
    velocities: Option<PyReadonlyArray2<'py, f64>>,
    load: Option<[f64; 3]>,
    payload: bool,
    no_friction: bool,
    accelerations: Option<PyReadonlyArray2<'py, f64>>,
    dynamics: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(robot, geometry)?;
    let shape = poses.shape();
    if shape.len() != 2 || shape[1] != 4 {
        return Err(PyValueError::new_err(format!(
            "poses: expected an (N, 4) array of xm, zm, θ, ψ, got shape {shape:?}"
        )));
    }
    let n = shape[0];
    if n > MAX_EVALUATE_POSES {
        // Bounded like every other call (the outputs alone take 144 bytes a pose), before any
        // copy of the input.
        return Err(PyValueError::new_err(format!(
            "poses: at most {MAX_EVALUATE_POSES} rows per call (split the array), got {n}"
        )));
    }
    for (name, a) in [
        ("velocities", &velocities),
        ("accelerations", &accelerations),
    ] {
        if let Some(a) = a {
            if a.shape() != [n, 4] {
                return Err(PyValueError::new_err(format!(
                    "{name}: expected shape ({n}, 4) like the poses, got {:?}",
                    a.shape()
                )));
            }
        }
    }
    // Plain row-major slices index fastest: borrowed when the arrays already are, else copied.
    fn row_major<'a>(a: numpy::ndarray::ArrayView2<'a, f64>) -> Cow<'a, [f64]> {
        match a.to_slice() {
            Some(s) => Cow::Borrowed(s),
            None => Cow::Owned(a.iter().copied().collect()),
        }
    }
    let p = row_major(poses.as_array());
    let v = velocities.as_ref().map(|v| row_major(v.as_array()));
    if let Some(v) = &v {
        // The core's rule for the CLI's --velocity, row by row.
        for (i, row) in v.chunks(4).enumerate() {
            ok(pkm_core::request::check_rate(
                row,
                &format!("velocities row {i}"),
            ))?;
        }
    }
    let acc = accelerations.as_ref().map(|a| row_major(a.as_array()));
    if let Some(a) = &acc {
        // And for --acceleration.
        for (i, row) in a.chunks(4).enumerate() {
            ok(pkm_core::request::check_acceleration(
                row,
                &format!("accelerations row {i}"),
            ))?;
        }
    }
    let load = load_of(load)?;
    let statics = StaticsOptions {
        payload,
        friction: !no_friction,
        dynamics: dynamics_of(dynamics)?.unwrap_or_default(),
    };
    let (mut q, mut det, mut ots, mut angles, mut forces, mut inertial) = (
        vec![0.0; 4 * n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; 4 * n],
        vec![0.0; 4 * n],
        vec![0.0; 4 * n],
    );
    // Each block of poses writes its own slices of the five outputs: no rows to gather after.
    const BLOCK: usize = 256;
    let fill = |start: usize,
                q: &mut [f64],
                det: &mut [f64],
                ots: &mut [f64],
                angles: &mut [f64],
                (forces, inertial): (&mut [f64], &mut [f64])| {
        for k in 0..det.len() {
            let i = start + k;
            let pose = Pose::from_column_slice(&p[4 * i..4 * i + 4]);
            let row = |a: &Option<Cow<[f64]>>| {
                a.as_ref().map_or_else(Pose::zeros, |a| {
                    Pose::from_column_slice(&a[4 * i..4 * i + 4])
                })
            };
            let motion = PoseMotion {
                rate: row(&v),
                acceleration: row(&acc),
            };
            let e = model
                .evaluate_motion(&pose, &motion, &load, None, &statics, None)
                .map_err(|e| e.context(format!("poses row {i}")))?;
            inertial[4 * k..4 * k + 4]
                .copy_from_slice(&e.inertial_forces.map_or([f64::NAN; 4], |f| f.into()));
            q[4 * k..4 * k + 4].copy_from_slice(e.lengths.as_slice());
            det[k] = e.det;
            ots[k] = e.ots.min_deg;
            angles[4 * k..4 * k + 4].copy_from_slice(&e.joint_angles_deg);
            forces[4 * k..4 * k + 4].copy_from_slice(&e.forces.map_or([f64::NAN; 4], |f| f.into()));
        }
        Ok::<(), Error>(())
    };
    let out = py.detach(|| {
        let blocks = q
            .chunks_mut(4 * BLOCK)
            .zip(det.chunks_mut(BLOCK))
            .zip(ots.chunks_mut(BLOCK))
            .zip(angles.chunks_mut(4 * BLOCK))
            .zip(
                forces
                    .chunks_mut(4 * BLOCK)
                    .zip(inertial.chunks_mut(4 * BLOCK)),
            )
            .enumerate()
            .map(|(b, ((((q, d), o), a), f))| (b * BLOCK, q, d, o, a, f));
        // Threads pay off only for many poses.
        if n >= 2 * BLOCK {
            blocks
                .collect::<Vec<_>>()
                .into_par_iter()
                .try_for_each(|(s, q, d, o, a, f)| fill(s, q, d, o, a, f))
        } else {
            blocks
                .into_iter()
                .try_for_each(|(s, q, d, o, a, f)| fill(s, q, d, o, a, f))
        }
    });
    ok(out)?;
    let d = PyDict::new(py);
    d.set_item("q", q.into_pyarray(py).reshape([n, 4])?)?;
    d.set_item("det", det.into_pyarray(py))?;
    d.set_item("ots_min_deg", ots.into_pyarray(py))?;
    d.set_item("joint_angles_deg", angles.into_pyarray(py).reshape([n, 4])?)?;
    d.set_item("forces_N", forces.into_pyarray(py).reshape([n, 4])?)?;
    d.set_item(
        "inertial_forces_N",
        inertial.into_pyarray(py).reshape([n, 4])?,
    )?;
    Ok(d)
}

/// A question's Python function: its positional arguments and own keywords, then the keywords
/// every question of its kind shares, written here once — the limits' (named as the CLI's
/// options), the load's and, with `grid(...)`, the dense grid's — and the progress callback.
/// The body gets the limits and the load as request parts, the grid as a [`SamplingSpec`].
macro_rules! question_fn {
    (
        $(#[$meta:meta])*
        fn $name:ident($($pos:ident: $pty:ty $(= $pdef:tt)?),* $(,)?)
        keywords($($kw:ident: $kty:ty = $kdef:tt),* $(,)?)
        $(grid($dt:ident, $samples:ident => $sampling:ident))?
        |$py:ident, $limits:ident, $load:ident, $progress:ident| $body:block
    ) => {
        $(#[$meta])*
        #[pyfunction]
        #[pyo3(signature = ($($pos $(= $pdef)?,)* *, $($kw = $kdef,)* $($dt = None, $samples = None,)?
            profile = None, stroke_margin_mm = None, angle_margin_deg = None, min_ots_deg = None,
            min_abs_det = None, max_force_n = None, capacity = false, tolerance = None,
            load = None, payload = false, no_friction = false, wrench_box = None,
            wrench_frame = None, wrench_polytope = None, dynamics = None, progress = None))]
        #[allow(clippy::too_many_arguments)]
        fn $name(
            $py: Python<'_>,
            $($pos: $pty,)*
            $($kw: $kty,)*
            $($dt: Option<f64>, $samples: Option<usize>,)?
            profile: Option<String>,
            stroke_margin_mm: Option<f64>,
            angle_margin_deg: Option<f64>,
            min_ots_deg: Option<f64>,
            min_abs_det: Option<f64>,
            max_force_n: Option<f64>,
            capacity: bool,
            tolerance: Option<(f64, f64)>,
            load: Option<[f64; 3]>,
            payload: bool,
            no_friction: bool,
            wrench_box: Option<[f64; 6]>,
            wrench_frame: Option<String>,
            wrench_polytope: Option<std::path::PathBuf>,
            dynamics: Option<String>,
            $progress: Option<Py<PyAny>>,
        ) -> PyResult<PkmResult> {
            let $limits = LimitsKw {
                profile,
                stroke_margin_mm,
                angle_margin_deg,
                min_ots_deg,
                min_abs_det,
                max_force_n,
                tolerance,
                capacity,
            }
            .spec()?;
            let $load = load_spec(
                load,
                payload,
                no_friction,
                wrench_box,
                wrench_frame,
                wrench_polytope,
                dynamics,
            )?;
            $(let $sampling = SamplingSpec {
                dt: $dt,
                samples: $samples,
                ..SamplingSpec::default()
            };)?
            $body
        }
    };
}

/// Validate and run a question with the interpreter released; `progress(n)` after each step.
fn answer_of<Q: Question>(
    py: Python<'_>,
    request: &Q,
    progress: Option<Py<PyAny>>,
    usable: impl Fn(&Q::Answer) -> bool,
) -> PyResult<PkmResult> {
    ok(request.validate())?;
    let watch = Watch::new(callable(py, progress)?);
    let answer = run_released(py, &watch, || {
        request.run(&RunContext::new().on_progress(&|_| watch.step()))
    })?;
    PkmResult::of(Q::NAME, &answer, usable(&answer))
}

question_fn! {
    /// `pkm check`: can this layout run this exercise? `to_dict()` is `pkm check --json`;
    /// `progress(n)` is called after each block of 1,024 samples, then each build within the
    /// tolerance. The grid: every `dt` s (default 0.01) or `samples` instants.
    fn check(robot: &Robot, geometry: &Geometry, exercise: Exercise)
    keywords(builds: Option<usize> = None)
    grid(dt, samples => sampling)
    |py, limits, load, progress| {
        let request = CheckRequest {
            model: model_spec(robot, geometry),
            exercise: exercise.spec(),
            sampling,
            load,
            limits,
            builds,
            series: None,
        };
        answer_of(py, &request, progress, |a| a.usable)
    }
}

question_fn! {
    /// `pkm optimize`: the layout of least Σ F² for an exercise, with every option of the
    /// command (the search's `bounds`, `polish`, `screen_evals`, `hops`, `angle_corners`,
    /// `dense_rounds` too). `to_dict()` is `pkm optimize --json`; `progress(n)` is called after
    /// each start, up to every start the search solves (angle corners included).
    fn optimize(robot: &Robot, exercise: Exercise)
    keywords(vars: usize = DEFAULT_VARS, fixed_mobile: Option<[f64; 3]> = None,
        via: usize = DEFAULT_VIA, starts: usize = DEFAULT_STARTS, seed: u32 = DEFAULT_SEED, seeds: usize = 1, paper: bool = false,
        solver: &str = "slsqp", max_evals: usize = DEFAULT_MAX_EVALS, start: Option<Geometry> = None,
        certify: bool = false, objective: &str = "sum-squares",
        bounds: Option<Vec<[f64; 2]>> = None, polish: Option<usize> = None,
        screen_evals: Option<usize> = None, hops: Option<usize> = None,
        angle_corners: Option<usize> = None, dense_rounds: usize = DEFAULT_DENSE_ROUNDS)
    grid(dt, samples => sampling)
    |py, limits, load, progress| {
        // Every field given (no `..default()`): a field added to the request does not compile
        // until it is a keyword here.
        let request = OptimizeRequest {
            model: ModelSpec {
                layout: start.as_ref().map(|g| LayoutSource::Values(g.inner)),
                label: start.as_ref().map(|g| g.label.clone()),
                ..robot_only(robot)
            },
            exercise: exercise.spec(),
            load,
            limits,
            vars,
            fixed_mobile,
            via,
            starts,
            seed,
            seeds,
            paper,
            solver: ok(solver.parse::<SolverKind>())?,
            max_evals,
            bounds,
            polish,
            screen_evals,
            hops,
            angle_corners,
            dense_rounds,
            sampling,
            certify,
            objective: ok(objective.parse())?,
        };
        answer_of(py, &request, progress, |o| o.usable())
    }
}

question_fn! {
    /// `pkm study`: the paper's two-stage study over Tr1-Tr8 (or a study file's exercises).
    /// `to_dict()` is `results.json`; `progress(n)` is called after each start.
    fn study(robot: Option<Robot> = None)
    keywords(file: Option<std::path::PathBuf> = None, mobile: &str = "median",
        starts: Option<usize> = None, seed: Option<u32> = None, via: Option<usize> = None,
        solver: &str = "slsqp", no_buildable: bool = false, catalogue: &str = "built",
        objective: &str = "sum-squares")
    grid(dt, samples => sampling)
    |py, limits, load, progress| {
        let robot = match robot {
            Some(r) => r,
            None => Robot::preset("upv-3ups-rpu")?,
        };
        let request = StudyRequest {
            model: robot_only(&robot),
            file,
            mobile: ok(mobile.parse())?,
            starts,
            seed,
            via,
            solver: ok(solver.parse())?,
            limits,
            no_buildable,
            catalogue: catalogue.into(),
            load,
            objective: ok(objective.parse())?,
            sampling,
        };
        let setup = ok(request.setup(&robot.inner))?;
        let watch = Watch::new(callable(py, progress)?);
        let answer = run_released(py, &watch, || {
            StudyRequest::run_setup(&robot.inner, &setup, &|p| {
                if p.done > 0 {
                    watch.step()
                }
            })
        })?;
        let usable = answer.usable;
        PkmResult::of("study", &answer, usable)
    }
}

question_fn! {
    /// `pkm holes`: the best layout on a hole catalogue for an exercise (exact search).
    /// `to_dict()` is `pkm holes --json`; `feasible` is False when no layout of the catalogue
    /// runs it. With `suggest=True` (`pkm holes --suggest [--grid FILE]`): the fewest new holes
    /// to bore for one exercise or a list of them; `feasible` is False when some exercise stays
    /// unserved.
    fn holes(robot: &Robot, exercise: Exercises)
    keywords(catalogue: &str = "built", suggest: bool = false, grid: Option<String> = None,
        ranking: usize = DEFAULT_RANKING, no_continuous: bool = false, certify: bool = false,
        max_layouts: Option<f64> = None)
    grid(dt, samples => sampling)
    |py, limits, load, progress| {
        let request = HolesRequest {
            model: robot_only(robot),
            catalogue: catalogue.into(),
            exercises: exercise
                .into_vec()
                .into_iter()
                .map(Exercise::spec)
                .collect(),
            sampling,
            load,
            limits,
            ranking,
            suggest,
            grid,
            no_continuous,
            certify,
            max_layouts,
        };
        answer_of(py, &request, progress, |r| r.usable())
    }
}

question_fn! {
    /// `pkm plan`: the fewest catalogue layouts serving several exercises. `to_dict()` is `pkm
    /// plan --json`; `feasible` is False when some exercise is unserved.
    fn plan(robot: &Robot, exercises: Vec<Exercise>)
    keywords(catalogue: &str = "built", max_layouts: Option<f64> = None)
    grid(dt, samples => sampling)
    |py, limits, load, progress| {
        let request = PlanRequest {
            model: robot_only(robot),
            catalogue: catalogue.into(),
            exercises: exercises.into_iter().map(Exercise::spec).collect(),
            sampling,
            load,
            limits,
            max_layouts,
        };
        answer_of(py, &request, progress, |a| a.usable)
    }
}

question_fn! {
    /// `pkm certify`: an interval proof that the layout runs the exercise at every instant (and
    /// every build within `tolerance`). `to_dict()` is `pkm certify --json`.
    fn certify(robot: &Robot, geometry: &Geometry, exercise: Exercise)
    keywords(boxes: usize = DEFAULT_MAX_BOXES)
    |py, limits, load, progress| {
        let request = CertifyRequest {
            model: model_spec(robot, geometry),
            exercise: exercise.spec(),
            load,
            limits,
            boxes: Some(boxes),
        };
        ok(request.validate())?;
        if let Some(note) = ok(request.budget_note())? {
            // Said before a proof that may run for minutes, as the CLI does on stderr.
            let text = std::ffi::CString::new(format!("certify: {note} (boxes= sets the budget)"))
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                &text,
                1,
            )?;
        }
        answer_of(py, &request, progress, |a| a.usable)
    }
}

/// `pkm fk --all`: every forward-kinematics solution of four actuator lengths (m).
#[pyfunction]
#[pyo3(signature = (robot, geometry, lengths, *, profile = None))]
fn fk_all(
    py: Python<'_>,
    robot: &Robot,
    geometry: &Geometry,
    lengths: [f64; 4],
    profile: Option<String>,
) -> PyResult<PkmResult> {
    let request = FkRequest {
        model: model_spec(robot, geometry),
        lengths,
        all: true,
        profile: LimitsKw {
            profile,
            ..LimitsKw::default()
        }
        .spec()?
        .profile,
        ..FkRequest::default()
    };
    let answer = ok(py.detach(|| request.run(&RunContext::new())))?;
    let any = answer.found();
    PkmResult::of("fk_all", &answer, any)
}

/// `pkm session DIR --json`: a session the lab controller recorded (its recorder folder), read
/// back against the model: forward kinematics against the controller's, singularity margins
/// reached, tracking, the motion capture, the evader, the commanded forces. `feasible` is True
/// when no command reached the clamp.
#[pyfunction]
#[pyo3(signature = (robot, geometry, dir, *, from_s = None, to_s = None, newton_per_volt = None, traces = false))]
#[allow(clippy::too_many_arguments)]
fn session(
    py: Python<'_>,
    robot: &Robot,
    geometry: &Geometry,
    dir: std::path::PathBuf,
    from_s: Option<f64>,
    to_s: Option<f64>,
    newton_per_volt: Option<[f64; 4]>,
    traces: bool,
) -> PyResult<PkmResult> {
    let request = SessionRequest {
        model: model_spec(robot, geometry),
        dir,
        files: Vec::new(),
        name: None,
        from_s,
        to_s,
        newton_per_volt,
        traces,
    };
    let answer = ok(py.detach(|| request.run(&RunContext::new())))?;
    let clear = !answer.forces.as_ref().is_some_and(|f| f.saturated);
    PkmResult::of("session", &answer, clear)
}

/// `pkm calibrate DIR… --json`: the layout's 11 numbers and the encoders' offsets from
/// recorded sessions, judged on sessions the fit did not see (`validate`, or each session
/// left out in turn). `feasible` is True when the calibration was accepted; its robot is
/// `Robot.from_dict(result["calibrated_robot"])` (the CLI's `--out` writes it as TOML).
#[pyfunction]
#[pyo3(signature = (robot, geometry, sessions, *, validate = None, stride = None, registration = None, correlated_rows = None))]
#[allow(clippy::too_many_arguments)]
fn calibrate(
    py: Python<'_>,
    robot: &Robot,
    geometry: &Geometry,
    sessions: Vec<std::path::PathBuf>,
    validate: Option<Vec<std::path::PathBuf>>,
    stride: Option<usize>,
    registration: Option<bool>,
    correlated_rows: Option<f64>,
) -> PyResult<PkmResult> {
    let request = CalibrateRequest {
        model: model_spec(robot, geometry),
        sessions,
        validate: validate.unwrap_or_default(),
        stride,
        registration,
        correlated_rows,
    };
    let answer = ok(py.detach(|| request.run(&RunContext::new())))?;
    let accepted = answer.accepted;
    PkmResult::of("calibrate", &answer, accepted)
}

/// The module `pkm._pkm`.
/// A patient: a patient file's path, or a dict of its keys.
fn patient_of(py: Python<'_>, patient: &Bound<'_, PyAny>) -> PyResult<pkm_core::exercise::Patient> {
    if patient.is_instance_of::<PyDict>() {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (patient,))?
            .extract()?;
        let p: pkm_core::exercise::Patient = serde_json::from_str(&text)
            .map_err(|e| PyValueError::new_err(format!("patient: {e}")))?;
        return ok(p.validated().map_err(|e| e.context("patient")));
    }
    match patient.extract::<std::path::PathBuf>() {
        Ok(path) => ok(pkm_core::exercise::Patient::from_file(&path)),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(
            "patient: a patient file's path or a dict of its keys (hip_m, thigh_m, tibia_m, \
             ankle_m, ...)",
        )),
    }
}

/// Rows as an (N, 4) array.
fn rows4<'py>(py: Python<'py>, rows: &[[f64; 4]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    flat.into_pyarray(py).reshape([n, 4])
}

/// Generate a knee prescription for a patient (`pkm exercise KIND ... --json`): a dict with
/// the samples as numpy arrays (`t` (N,), `pose` (N, 4), `knee_deg`, `hip_deg`, `force` (N, 4)
/// or None), `derived` (duration, peaks, ranges), `prescription` (the TOML text with its
/// defaults and the patient, a file every command reads) and `trajectory` (a `Trajectory` for
/// check, holes, optimize ...). Keywords are the prescription file's keys.
#[pyfunction]
#[pyo3(signature = (kind, patient, *, from_deg = None, to_deg = None, angles_deg = None, start_deg = None, return_to_start = None, knee_deg = None, hip_deg = None, speed_deg_s = None, duration_s = None, motion = None, accel_deg_s2 = None, hold_s = None, reps = None, rest_s = None, shift_mm = None, force_n = None, ramp_s = None, rate_hz = None, name = None))]
#[allow(clippy::too_many_arguments)]
fn exercise<'py>(
    py: Python<'py>,
    kind: &str,
    patient: &Bound<'py, PyAny>,
    from_deg: Option<f64>,
    to_deg: Option<f64>,
    angles_deg: Option<Vec<f64>>,
    start_deg: Option<f64>,
    return_to_start: Option<bool>,
    knee_deg: Option<f64>,
    hip_deg: Option<f64>,
    speed_deg_s: Option<f64>,
    duration_s: Option<f64>,
    motion: Option<String>,
    accel_deg_s2: Option<f64>,
    hold_s: Option<f64>,
    reps: Option<u32>,
    rest_s: Option<f64>,
    shift_mm: Option<f64>,
    force_n: Option<f64>,
    ramp_s: Option<f64>,
    rate_hz: Option<f64>,
    name: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    use pkm_core::exercise::{PatientSource, Prescription};
    let leg = patient_of(py, patient)?;
    let mut p = Prescription::new(ok(kind.parse())?);
    p.from_deg = from_deg;
    p.to_deg = to_deg;
    p.angles_deg = angles_deg;
    p.start_deg = start_deg;
    p.return_to_start = return_to_start;
    p.knee_deg = knee_deg;
    p.hip_deg = hip_deg;
    p.speed_deg_s = speed_deg_s;
    p.duration_s = duration_s;
    p.motion = motion
        .as_deref()
        .map(|m| ok(m.parse().map_err(|e: Error| e.context("motion"))))
        .transpose()?;
    p.accel_deg_s2 = accel_deg_s2;
    p.hold_s = hold_s;
    p.reps = reps;
    p.rest_s = rest_s;
    p.shift_mm = shift_mm;
    p.force_n = force_n;
    p.ramp_s = ramp_s;
    p.rate_hz = rate_hz;
    p.name = name;
    p.patient = Some(PatientSource::Inline(Box::new(leg.clone())));
    let ex = py.detach(|| ok(pkm_core::exercise::generate(&p, &leg)))?;
    let traj = ok(ex.trajectory())?;
    let d = PyDict::new(py);
    d.set_item("name", &ex.name)?;
    d.set_item("description", &ex.description)?;
    d.set_item("t", ex.samples.t.clone().into_pyarray(py))?;
    d.set_item("pose", rows4(py, &ex.samples.pose)?)?;
    d.set_item("knee_deg", ex.samples.knee_deg.clone().into_pyarray(py))?;
    d.set_item("hip_deg", ex.samples.hip_deg.clone().into_pyarray(py))?;
    match &ex.samples.force {
        Some(f) => d.set_item("force", rows4(py, f)?)?,
        None => d.set_item("force", py.None())?,
    }
    let derived = serde_json::to_string(&ex.derived)
        .map_err(|e| PyValueError::new_err(format!("cannot serialize: {e}")))?;
    d.set_item(
        "derived",
        py.import("json")?.call_method1("loads", (derived,))?,
    )?;
    d.set_item("prescription", ok(ex.prescription.to_toml_string())?)?;
    d.set_item("trajectory", Trajectory { inner: traj })?;
    Ok(d)
}

/// The patient's knee and hip angles and the thigh-length residual along an exercise
/// (`pkm exercise inspect --json --series`): the summary's keys, with the series as arrays.
#[pyfunction]
fn inspect<'py>(
    py: Python<'py>,
    exercise: Exercise,
    patient: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let leg = patient_of(py, patient)?;
    let traj = match exercise {
        Exercise::Object(t) => t.get().inner.clone(),
        Exercise::Name(n) => ok(CoreTrajectory::resolve(&n))?,
    };
    let mut i = py.detach(|| ok(pkm_core::exercise::inspect(&traj, &leg, true)))?;
    let series = i.series.take();
    let json = serde_json::to_string(&i)
        .map_err(|e| PyValueError::new_err(format!("cannot serialize: {e}")))?;
    let d: Bound<'py, PyDict> = py
        .import("json")?
        .call_method1("loads", (json,))?
        .cast_into()?;
    if let Some(s) = series {
        d.set_item("t", s.t.into_pyarray(py))?;
        d.set_item("knee_deg_series", s.knee_deg.into_pyarray(py))?;
        d.set_item("hip_deg_series", s.hip_deg.into_pyarray(py))?;
        d.set_item(
            "tibial_rotation_deg_series",
            s.tibial_rotation_deg.into_pyarray(py),
        )?;
        d.set_item("thigh_residual_m", s.thigh_residual_m.into_pyarray(py))?;
    }
    Ok(d)
}

/// Ask any question by name with its request's fields as keyword arguments (the JSON the CLI's
/// `--print-request` prints: `model={"geometry": "cf1"}, exercise={"name": "tr1"}`); returns the
/// answer as Python objects, equal to `pkm <question> … --json`. The request's schema is
/// `pkm.schema(question)["request"]`. Long questions release the interpreter, accept
/// `progress=callable(n)` and stop on Ctrl-C (their own job alone).
#[pyfunction]
#[pyo3(signature = (question, /, *, progress = None, **fields))]
fn ask<'py>(
    py: Python<'py>,
    question: &str,
    progress: Option<Py<PyAny>>,
    fields: Option<&Bound<'py, pyo3::types::PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let q = question_named(question)?;
    let json = py.import("json")?;
    let body = request_body(&json, fields)?;
    let watch = Watch::new(callable(py, progress)?);
    let answer = run_released(py, &watch, || {
        Ok(q.answer_json(
            body.as_bytes(),
            &RunContext::new().on_progress(&|_| watch.step()),
        ))
    })?
    .map_err(by_path)?;
    json.call_method1("loads", (answer.to_string(),))
}

/// The keyword arguments as the request's JSON text; a number JSON cannot hold (NaN, an
/// infinity, an integer past a double's range) is refused by its field's path first, as the
/// JSON text would only say where in a text the caller never wrote.
fn request_body(
    json: &Bound<'_, PyModule>,
    fields: Option<&Bound<'_, pyo3::types::PyDict>>,
) -> PyResult<String> {
    match fields {
        Some(f) => {
            if let Some((path, value)) = unreadable_number(f.as_any(), "")? {
                return Err(PyValueError::new_err(format!(
                    "{path}: {value} is not a finite number (a request's numbers are finite \
                     doubles)"
                )));
            }
            json.call_method1("dumps", (f,))?.extract()
        }
        None => Ok("{}".into()),
    }
}

/// The path (`model.set.R`, `pose[2]`) and text of the first number in `v` that is not a
/// finite double.
fn unreadable_number(v: &Bound<'_, PyAny>, path: &str) -> PyResult<Option<(String, String)>> {
    use pyo3::types::{PyFloat, PyInt, PyList, PyTuple};
    let join = |key: String| {
        if path.is_empty() {
            key
        } else {
            format!("{path}.{key}")
        }
    };
    if let Ok(d) = v.cast::<PyDict>() {
        for (k, x) in d.iter() {
            if let Some(found) = unreadable_number(&x, &join(k.str()?.to_string()))? {
                return Ok(Some(found));
            }
        }
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        for (i, x) in v.try_iter()?.enumerate() {
            if let Some(found) = unreadable_number(&x?, &format!("{path}[{i}]"))? {
                return Ok(Some(found));
            }
        }
    } else if v.is_instance_of::<PyFloat>() || v.is_instance_of::<PyInt>() {
        let finite = v.extract::<f64>().is_ok_and(f64::is_finite);
        if !finite {
            let text = v.repr()?.to_string();
            // A 400-digit integer is named by its size, not printed whole.
            let text = if text.len() > 40 {
                format!("an integer of {} digits", text.len())
            } else {
                text
            };
            return Ok(Some((path.to_string(), text)));
        }
    }
    Ok(None)
}

/// A request's error with its field named by its path (`limits.tolerance`), as the server's
/// 400 does: `ask` and `request` take the request's own field names, not the typed functions'
/// keywords.
fn by_path(e: Error) -> PyErr {
    match e {
        Error::Request(r) => PyValueError::new_err(r.message_as(&r.field)),
        e => py_err(e),
    }
}

/// The request `ask(question, **fields)` would run, parsed, its defaults filled in (what the
/// CLI's `--print-request` prints), neither validated nor run.
#[pyfunction]
#[pyo3(signature = (question, /, **fields))]
fn request<'py>(
    py: Python<'py>,
    question: &str,
    fields: Option<&Bound<'py, pyo3::types::PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let q = question_named(question)?;
    let json = py.import("json")?;
    let body = request_body(&json, fields)?;
    let r = q.request_json(body.as_bytes()).map_err(by_path)?;
    json.call_method1("loads", (r.to_string(),))
}

fn question_named(question: &str) -> PyResult<&'static dyn pkm_core::request::AnyQuestion> {
    pkm_report::questions::question(question).ok_or_else(|| {
        let names: Vec<_> = pkm_report::questions::ALL_QUESTIONS
            .iter()
            .map(|q| q.name())
            .collect();
        PyValueError::new_err(format!(
            "question: not a question: expected one of {}, got {question}",
            names.join(", ")
        ))
    })
}

/// The JSON Schema of every question's request and answer, keyed by name (`pkm schema`, `GET
/// /api/schema`), or of the one named.
#[pyfunction]
#[pyo3(signature = (question = None))]
fn schema<'py>(py: Python<'py>, question: Option<&str>) -> PyResult<Bound<'py, PyAny>> {
    let doc = pkm_report::questions::schema_document();
    let v = match question {
        None => &doc,
        Some(q) => doc.get(q).ok_or_else(|| {
            question_named(q)
                .err()
                .unwrap_or_else(|| PyValueError::new_err(q.to_string()))
        })?,
    };
    py.import("json")?.call_method1("loads", (v.to_string(),))
}

#[pymodule]
fn _pkm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Robot>()?;
    m.add_class::<Geometry>()?;
    m.add_class::<Trajectory>()?;
    m.add_class::<PkmResult>()?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(holes, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(certify, m)?)?;
    m.add_function(wrap_pyfunction!(fk_all, m)?)?;
    m.add_function(wrap_pyfunction!(session, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(exercise, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(ask, m)?)?;
    m.add_function(wrap_pyfunction!(schema, m)?)?;
    m.add_function(wrap_pyfunction!(request, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
