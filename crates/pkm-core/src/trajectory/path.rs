//! Analytic trajectories: a start pose plus segments joined end to end, read from TOML.
//!
//! Each segment starts where the previous one ends and has a duration; the pose, velocity and
//! acceleration at any time are closed-form. Segment kinds:
//! - `line`: the origin `(xm, zm)` moves on a straight line to `(to_x_m, to_z_m)` at constant speed
//!   (`speed_m_s` or `duration_s`);
//! - `ellipse`: the paper's arc `xm = x_start + v·τ`, `zm = z0 + a·sqrt(1 − ((xm − xc)/b)²)`, with
//!   `z0_m, a_m, b_m, x_center_m (default 0), to_x_m` and `speed_x_m_s` (|v|) or `duration_s`;
//! - `hold`: the origin stays still for `duration_s`.
//!
//! Every kind takes, for each angle, at most one of `to_theta_deg`, `to_theta_rad` (linear in time
//! to a target), `theta_rate_deg_s`, `theta_rate_rad_s` (constant rate); likewise for `psi`. With
//! none, the angle stays constant.
//!
//! ```toml
//! name = "tr5"
//! description = "inclined line, constant orientation"
//! [start]
//! x_m = 0.05
//! z_m = 0.70
//! theta_deg = 20.0
//! psi_deg = -10.0
//! [[segment]]
//! kind = "line"
//! to_x_m = 0.15
//! to_z_m = 0.80
//! speed_m_s = 0.02
//! ```

use super::{check_time, ForceSeries, MotionState, Pose};
use crate::error::{Error, Result};
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// An ellipse segment's start (the previous end) must lie on its curve within this distance in
/// `zm` (m).
pub const ELLIPSE_START_TOL_M: f64 = 1e-6;

/// Shortest segment accepted (s): a shorter one is a typo (a speed in mm/s typed as m/s, …).
pub const MIN_SEGMENT_DURATION_S: f64 = 1e-3;

/// A line shorter than this (m) counts as zero length.
const MIN_LENGTH_M: f64 = 1e-12;

/// An arc whose end has `1 − ((xm − xc)/b)² ≤` this counts as touching `|xm − xc| = b`.
const MIN_ELLIPSE_MARGIN: f64 = 1e-12;

/// The TOML description of an analytic trajectory (field names carry the units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    /// Exercise name; defaults to the source's file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The pose at t = 0.
    pub start: StartSpec,
    /// The segments, in order (TOML `[[segment]]`).
    #[serde(default, rename = "segment")]
    pub segments: Vec<SegmentSpec>,
    /// The patient's force along the exercise: a force file (the lab's 4 columns or pkm's 6, one
    /// row per 10 ms from t = 0, see [`super::force`]), relative to the TOML file's folder.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_file: Option<String>,
}

/// The start pose (TOML `[start]`); each angle in degrees or radians (not both), default 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Platform origin x (m).
    pub x_m: f64,
    /// Platform origin z (m).
    pub z_m: f64,
    /// θ (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
    /// θ (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_rad: Option<f64>,
    /// ψ (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_deg: Option<f64>,
    /// ψ (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_rad: Option<f64>,
}

/// The kind of a segment (TOML `kind = "line" | "ellipse" | "hold"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// Straight line at constant speed.
    Line,
    /// Elliptic arc, constant x speed.
    Ellipse,
    /// The origin stays still.
    Hold,
}

impl SegmentKind {
    /// The TOML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            SegmentKind::Line => "line",
            SegmentKind::Ellipse => "ellipse",
            SegmentKind::Hold => "hold",
        }
    }
}

/// One segment (TOML `[[segment]]`). Which fields apply depends on `kind` (see the module docs);
/// a field that does not apply is an error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Segment kind.
    pub kind: SegmentKind,
    /// End x of the origin (m): line (default: unchanged) and ellipse (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_x_m: Option<f64>,
    /// End z of the origin (m): line only (default: unchanged).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_z_m: Option<f64>,
    /// Line speed of the origin (m/s, > 0); or give `duration_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_m_s: Option<f64>,
    /// Segment duration (s, > 0): hold (required), line or ellipse (instead of a speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Ellipse: `z0` (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z0_m: Option<f64>,
    /// Ellipse: semi-axis `a` along z (m); negative gives the lower half.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a_m: Option<f64>,
    /// Ellipse: semi-axis `b` along x (m, > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_m: Option<f64>,
    /// Ellipse: centre x `xc` (m, default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_center_m: Option<f64>,
    /// Ellipse: |dxm/dt| (m/s, > 0); or give `duration_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_x_m_s: Option<f64>,
    /// θ at the segment's end (deg), linear in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_theta_deg: Option<f64>,
    /// θ at the segment's end (rad), linear in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_theta_rad: Option<f64>,
    /// Constant θ rate (deg/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_rate_deg_s: Option<f64>,
    /// Constant θ rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_rate_rad_s: Option<f64>,
    /// ψ at the segment's end (deg), linear in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_psi_deg: Option<f64>,
    /// ψ at the segment's end (rad), linear in time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_psi_rad: Option<f64>,
    /// Constant ψ rate (deg/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_rate_deg_s: Option<f64>,
    /// Constant ψ rate (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi_rate_rad_s: Option<f64>,
}

impl SegmentSpec {
    /// A segment of `kind` with every optional field unset.
    pub fn new(kind: SegmentKind) -> SegmentSpec {
        SegmentSpec {
            kind,
            to_x_m: None,
            to_z_m: None,
            speed_m_s: None,
            duration_s: None,
            z0_m: None,
            a_m: None,
            b_m: None,
            x_center_m: None,
            speed_x_m_s: None,
            to_theta_deg: None,
            to_theta_rad: None,
            theta_rate_deg_s: None,
            theta_rate_rad_s: None,
            to_psi_deg: None,
            to_psi_rad: None,
            psi_rate_deg_s: None,
            psi_rate_rad_s: None,
        }
    }
}

/// The shape of the origin's motion in one segment (positions in m).
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Line {
        x0: f64,
        z0: f64,
        x1: f64,
        z1: f64,
    },
    Ellipse {
        x0: f64,
        x1: f64,
        z0: f64,
        a: f64,
        b: f64,
        xc: f64,
    },
    Hold {
        x: f64,
        z: f64,
    },
}

/// A resolved segment: absolute start time, duration and closed-form motion.
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    t0: f64,
    duration: f64,
    shape: Shape,
    theta0: f64,
    theta_rate: f64,
    psi0: f64,
    psi_rate: f64,
}

impl Segment {
    /// State at local time `tau ∈ [0, duration]`.
    fn eval(&self, tau: f64) -> MotionState {
        self.eval_at(tau)
    }

    /// State at local time `tau`, over any number type.
    fn eval_at<T: Scalar>(&self, tau: T) -> MotionState<T> {
        let c = T::from_f64;
        let d = self.duration;
        let s = tau / d;
        let (x, z, vx, vz, az) = match self.shape {
            Shape::Line { x0, z0, x1, z1 } => (
                s * (x1 - x0) + x0,
                s * (z1 - z0) + z0,
                c((x1 - x0) / d),
                c((z1 - z0) / d),
                T::zero(),
            ),
            Shape::Ellipse {
                x0,
                x1,
                z0,
                a,
                b,
                xc,
            } => {
                let x = s * (x1 - x0) + x0;
                let vx = (x1 - x0) / d;
                let u = (x - xc) / b;
                // Validation keeps 1 − u² > 0 on the whole arc.
                let r = (-u.sq() + 1.0).sqrt();
                let z = r * a + z0;
                let vz = u * (-a * vx / b) / r;
                let az = c(-a * vx * vx / (b * b)) / (r * r * r);
                (x, z, c(vx), vz, az)
            }
            Shape::Hold { x, z } => (c(x), c(z), T::zero(), T::zero(), T::zero()),
        };
        MotionState {
            pose: Pose::new(
                x,
                z,
                tau * self.theta_rate + self.theta0,
                tau * self.psi_rate + self.psi0,
            ),
            velocity: Pose::new(vx, vz, c(self.theta_rate), c(self.psi_rate)),
            acceleration: Pose::new(T::zero(), az, T::zero(), T::zero()),
            wrench: None,
        }
    }
}

/// An analytic trajectory: a start pose plus segments joined end to end. Serialized as its
/// [`PathSpec`]; deserializing validates the spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(into = "PathSpec", try_from = "PathSpec")]
pub struct Path {
    name: String,
    description: String,
    spec: PathSpec,
    start: Pose,
    segments: Vec<Segment>,
    duration: f64,
    force: Option<ForceSeries>,
}

fn finite(value: f64, ctx: &str, field: &str) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::input(format!(
            "{ctx}: {field} must be a finite number, got {value}"
        )))
    }
}

fn positive(value: f64, ctx: &str, field: &str) -> Result<f64> {
    let v = finite(value, ctx, field)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(Error::input(format!(
            "{ctx}: {field} must be positive, got {v}"
        )))
    }
}

/// A moving segment's duration: from its speed over `distance`, or given directly (exactly one).
/// A segment duration, at least [`MIN_SEGMENT_DURATION_S`].
fn long_enough(duration: f64, ctx: &str, field: &str) -> Result<f64> {
    let d = positive(duration, ctx, field)?;
    if d < MIN_SEGMENT_DURATION_S {
        return Err(Error::input(format!(
            "{ctx}: {field} = {d:e} s is shorter than {MIN_SEGMENT_DURATION_S} s: check the speed \
             or the duration"
        )));
    }
    Ok(d)
}

fn travel_duration(
    ctx: &str,
    what: &str,
    (speed_key, speed): (&'static str, Option<f64>),
    duration_s: Option<f64>,
    distance: f64,
    derived: &str,
) -> Result<f64> {
    match at_most_one(ctx, &[(speed_key, speed), ("duration_s", duration_s)])? {
        None => Err(Error::input(format!(
            "{ctx}: {what} needs {speed_key} or duration_s"
        ))),
        Some(("duration_s", v)) => long_enough(v, ctx, "duration_s"),
        Some((_, v)) => {
            let speed = positive(v, ctx, speed_key)?;
            long_enough(distance / speed, ctx, &format!("duration ({derived})"))
        }
    }
}

/// At most one of the given optional fields; returns it (name, value).
fn at_most_one(
    ctx: &str,
    fields: &[(&'static str, Option<f64>)],
) -> Result<Option<(&'static str, f64)>> {
    let given: Vec<(&'static str, f64)> = fields
        .iter()
        .filter_map(|(n, v)| v.map(|v| (*n, v)))
        .collect();
    match given.as_slice() {
        [] => Ok(None),
        [(n, v)] => Ok(Some((n, finite(*v, ctx, n)?))),
        _ => {
            let names: Vec<&str> = given.iter().map(|(n, _)| *n).collect();
            Err(Error::input(format!(
                "{ctx}: give at most one of {}",
                names.join(", ")
            )))
        }
    }
}

/// Fields that must not be set for this kind of segment.
fn reject_fields(
    ctx: &str,
    kind: SegmentKind,
    fields: &[(&'static str, Option<f64>)],
) -> Result<()> {
    for (name, value) in fields {
        if value.is_some() {
            return Err(Error::input(format!(
                "{ctx}: field {name} does not apply to a {} segment",
                kind.as_str()
            )));
        }
    }
    Ok(())
}

fn required(ctx: &str, kind: SegmentKind, field: &str, value: Option<f64>) -> Result<f64> {
    match value {
        Some(v) => finite(v, ctx, field),
        None => Err(Error::input(format!(
            "{ctx}: a {} segment needs {field}",
            kind.as_str()
        ))),
    }
}

/// Angle rate (rad/s) from the segment's orientation options for one angle.
fn angle_rate(
    ctx: &str,
    start: f64,
    duration: f64,
    fields: [(&'static str, Option<f64>); 4],
) -> Result<f64> {
    let Some((name, v)) = at_most_one(ctx, &fields)? else {
        return Ok(0.0);
    };
    let rate = if name == fields[0].0 {
        (v.to_radians() - start) / duration
    } else if name == fields[1].0 {
        (v - start) / duration
    } else if name == fields[2].0 {
        v.to_radians()
    } else {
        v
    };
    finite(rate, ctx, &format!("the angle rate (rad/s) from {name}"))
}

/// Resolve one segment spec starting at pose `start` and time `t0`.
fn build_segment(ctx: &str, spec: &SegmentSpec, start: &Pose, t0: f64) -> Result<Segment> {
    let kind = spec.kind;
    let (x0, z0) = (start[0], start[1]);
    let (shape, duration) = match kind {
        SegmentKind::Line => {
            reject_fields(
                ctx,
                kind,
                &[
                    ("z0_m", spec.z0_m),
                    ("a_m", spec.a_m),
                    ("b_m", spec.b_m),
                    ("x_center_m", spec.x_center_m),
                    ("speed_x_m_s", spec.speed_x_m_s),
                ],
            )?;
            let x1 = match spec.to_x_m {
                Some(v) => finite(v, ctx, "to_x_m")?,
                None => x0,
            };
            let z1 = match spec.to_z_m {
                Some(v) => finite(v, ctx, "to_z_m")?,
                None => z0,
            };
            let length = (x1 - x0).hypot(z1 - z0);
            if length.is_nan() || length <= MIN_LENGTH_M {
                return Err(Error::input(format!(
                    "{ctx}: zero length: to_x_m, to_z_m = ({x1}, {z1}) m is the segment's start \
                     point (use a hold segment to stay still)"
                )));
            }
            let duration = travel_duration(
                ctx,
                "a line segment",
                ("speed_m_s", spec.speed_m_s),
                spec.duration_s,
                length,
                "length / speed_m_s",
            )?;
            (Shape::Line { x0, z0, x1, z1 }, duration)
        }
        SegmentKind::Ellipse => {
            reject_fields(
                ctx,
                kind,
                &[("to_z_m", spec.to_z_m), ("speed_m_s", spec.speed_m_s)],
            )?;
            let ez0 = required(ctx, kind, "z0_m", spec.z0_m)?;
            let a = required(ctx, kind, "a_m", spec.a_m)?;
            let b = positive(required(ctx, kind, "b_m", spec.b_m)?, ctx, "b_m")?;
            let xc = match spec.x_center_m {
                Some(v) => finite(v, ctx, "x_center_m")?,
                None => 0.0,
            };
            let x1 = required(ctx, kind, "to_x_m", spec.to_x_m)?;
            for (what, x) in [("start", x0), ("end (to_x_m)", x1)] {
                let u = (x - xc) / b;
                let margin = 1.0 - u * u;
                if margin.is_nan() || margin <= MIN_ELLIPSE_MARGIN {
                    return Err(Error::input(format!(
                        "{ctx}: the arc's {what} xm = {x} m reaches |xm − x_center_m| ≥ b_m \
                         (x_center_m = {xc}, b_m = {b}), where the z velocity is infinite; keep \
                         the arc strictly inside"
                    )));
                }
            }
            let u0 = (x0 - xc) / b;
            let z_curve = ez0 + a * (1.0 - u0 * u0).sqrt();
            let off = z0 - z_curve;
            if off.is_nan() || off.abs() > ELLIPSE_START_TOL_M {
                return Err(Error::input(format!(
                    "{ctx}: the segment's start (xm = {x0}, zm = {z0}) m is not on the ellipse: \
                     z0_m + a_m·sqrt(1 − ((xm − x_center_m)/b_m)²) = {z_curve} m, off by {off:e} m \
                     (tolerance {ELLIPSE_START_TOL_M:e} m)"
                )));
            }
            let dx = (x1 - x0).abs();
            if dx.is_nan() || dx <= MIN_LENGTH_M {
                return Err(Error::input(format!(
                    "{ctx}: zero length: to_x_m = {x1} m is the segment's start x"
                )));
            }
            let duration = travel_duration(
                ctx,
                "an ellipse segment",
                ("speed_x_m_s", spec.speed_x_m_s),
                spec.duration_s,
                dx,
                "|to_x_m − x| / speed_x_m_s",
            )?;
            (
                Shape::Ellipse {
                    x0,
                    x1,
                    z0: ez0,
                    a,
                    b,
                    xc,
                },
                duration,
            )
        }
        SegmentKind::Hold => {
            reject_fields(
                ctx,
                kind,
                &[
                    ("to_x_m", spec.to_x_m),
                    ("to_z_m", spec.to_z_m),
                    ("speed_m_s", spec.speed_m_s),
                    ("z0_m", spec.z0_m),
                    ("a_m", spec.a_m),
                    ("b_m", spec.b_m),
                    ("x_center_m", spec.x_center_m),
                    ("speed_x_m_s", spec.speed_x_m_s),
                ],
            )?;
            let d = required(ctx, kind, "duration_s", spec.duration_s)?;
            (
                Shape::Hold { x: x0, z: z0 },
                long_enough(d, ctx, "duration_s")?,
            )
        }
    };
    let theta_rate = angle_rate(
        ctx,
        start[2],
        duration,
        [
            ("to_theta_deg", spec.to_theta_deg),
            ("to_theta_rad", spec.to_theta_rad),
            ("theta_rate_deg_s", spec.theta_rate_deg_s),
            ("theta_rate_rad_s", spec.theta_rate_rad_s),
        ],
    )?;
    let psi_rate = angle_rate(
        ctx,
        start[3],
        duration,
        [
            ("to_psi_deg", spec.to_psi_deg),
            ("to_psi_rad", spec.to_psi_rad),
            ("psi_rate_deg_s", spec.psi_rate_deg_s),
            ("psi_rate_rad_s", spec.psi_rate_rad_s),
        ],
    )?;
    let segment = Segment {
        t0,
        duration,
        shape,
        theta0: start[2],
        theta_rate,
        psi0: start[3],
        psi_rate,
    };
    let end = segment.eval(duration).pose;
    if !end.iter().all(|v| v.is_finite()) {
        return Err(Error::input(format!(
            "{ctx}: the segment's end pose is not finite ({}, {}, {}, {})",
            end[0], end[1], end[2], end[3]
        )));
    }
    Ok(segment)
}

/// Resolve an angle given in degrees or radians (at most one), default 0; result in rad.
fn start_angle(
    ctx: &str,
    deg: (&'static str, Option<f64>),
    rad: (&'static str, Option<f64>),
) -> Result<f64> {
    match at_most_one(ctx, &[deg, rad])? {
        None => Ok(0.0),
        Some((name, v)) if name == deg.0 => finite(v.to_radians(), ctx, name),
        Some((_, v)) => Ok(v),
    }
}

impl From<Path> for PathSpec {
    fn from(p: Path) -> PathSpec {
        p.spec
    }
}

impl TryFrom<PathSpec> for Path {
    type Error = Error;
    fn try_from(spec: PathSpec) -> Result<Path> {
        let source = spec.name.clone().unwrap_or_else(|| "trajectory".into());
        Path::from_spec(spec, &source)
    }
}

impl Path {
    /// Parse a TOML description; `source_name` (e.g. the file name) prefixes every error message
    /// and gives the default name (its file stem).
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Path> {
        let spec: PathSpec =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source_name, &e))?;
        Path::from_spec(spec, source_name)
    }

    /// Read and parse a TOML file (see [`Path::from_toml_str`]).
    pub fn from_toml_file(file: &std::path::Path) -> Result<Path> {
        let text = crate::files::read_text(file)?;
        let source = file.display().to_string();
        let spec: PathSpec =
            toml::from_str(&text).map_err(|e| crate::error::toml_error(&text, &source, &e))?;
        Path::from_spec_in(spec, &source, file.parent())
    }

    /// Validate a description and resolve its segments; `source_name` prefixes error messages.
    /// A `force_file` is read relative to the working folder.
    pub fn from_spec(spec: PathSpec, source_name: &str) -> Result<Path> {
        Path::from_spec_in(spec, source_name, None)
    }

    /// [`Path::from_spec`] with a `force_file` read relative to `folder`.
    pub fn from_spec_in(
        spec: PathSpec,
        source_name: &str,
        folder: Option<&std::path::Path>,
    ) -> Result<Path> {
        for (field, text) in [("name", &spec.name), ("description", &spec.description)] {
            if let Some(t) = text {
                crate::error::refuse_control_chars(&format!("{source_name}: {field}"), t)?;
            }
        }
        let force = match &spec.force_file {
            None => None,
            Some(f) if f.trim().is_empty() => {
                return Err(Error::input(format!(
                    "{source_name}: force_file: must name a file"
                )))
            }
            Some(f) => {
                let file = match folder {
                    Some(d) if std::path::Path::new(f).is_relative() => d.join(f),
                    _ => std::path::PathBuf::from(f),
                };
                if !crate::files::is_file(&file) {
                    return Err(Error::input(format!(
                        "{source_name}: force_file: {} is not a file",
                        file.display()
                    )));
                }
                Some(
                    ForceSeries::from_file(&file)
                        .map_err(|e| e.context(format!("{source_name}: force_file")))?,
                )
            }
        };
        let path = Path::build(spec, source_name)?;
        match force {
            Some(f) => path
                .with_force(f)
                .map_err(|e| e.context(format!("{source_name}: force_file"))),
            None => Ok(path),
        }
    }

    /// The same path with the patient's force along it: rows at the series' step from t = 0,
    /// covering the whole duration.
    pub fn with_force(mut self, force: ForceSeries) -> Result<Path> {
        force.validate()?;
        if force.duration() < self.duration - 1e-9 {
            return Err(Error::input(format!(
                "{}: {} rows at {} s cover {:.2} s, but the exercise {} lasts {:.2} s",
                force.source,
                force.len(),
                force.dt_s,
                force.duration(),
                self.name,
                self.duration
            )));
        }
        self.spec.force_file = Some(force.source.clone());
        self.force = Some(force);
        Ok(self)
    }

    /// The patient's force along the path, when it carries one.
    pub fn force(&self) -> Option<&ForceSeries> {
        self.force.as_ref()
    }

    fn build(mut spec: PathSpec, source_name: &str) -> Result<Path> {
        let name = match &spec.name {
            Some(n) if n.trim().is_empty() => {
                return Err(Error::input(format!(
                    "{source_name}: name must not be empty"
                )))
            }
            Some(n) => n.clone(),
            None => std::path::Path::new(source_name)
                .file_stem()
                .and_then(|s| s.to_str())
                .filter(|s| !s.is_empty())
                .unwrap_or("trajectory")
                .to_string(),
        };
        spec.name = Some(name.clone());
        let description = spec.description.clone().unwrap_or_default();
        let ctx = format!("{source_name}: [start]");
        let s = &spec.start;
        let start = Pose::new(
            finite(s.x_m, &ctx, "x_m")?,
            finite(s.z_m, &ctx, "z_m")?,
            start_angle(&ctx, ("theta_deg", s.theta_deg), ("theta_rad", s.theta_rad))?,
            start_angle(&ctx, ("psi_deg", s.psi_deg), ("psi_rad", s.psi_rad))?,
        );
        if spec.segments.is_empty() {
            return Err(Error::input(format!(
                "{source_name}: no segments: give at least one [[segment]]"
            )));
        }
        let mut segments = Vec::with_capacity(spec.segments.len());
        let mut pose = start;
        let mut t0 = 0.0;
        for (i, seg) in spec.segments.iter().enumerate() {
            let ctx = format!("{source_name}: segment {} ({})", i + 1, seg.kind.as_str());
            let segment = build_segment(&ctx, seg, &pose, t0)?;
            pose = segment.eval(segment.duration).pose;
            t0 += segment.duration;
            if !t0.is_finite() {
                return Err(Error::input(format!(
                    "{ctx}: the total duration is not finite"
                )));
            }
            segments.push(segment);
        }
        Ok(Path {
            name,
            description,
            spec,
            start,
            segments,
            duration: t0,
            force: None,
        })
    }

    /// The TOML description (with `name` filled in); parsing it gives back the same path.
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(&self.spec)
            .map_err(|e| Error::input(format!("{}: cannot write TOML: {e}", self.name)))
    }

    /// The description this path was built from (with `name` filled in).
    pub fn spec(&self) -> &PathSpec {
        &self.spec
    }

    /// Exercise name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One-line description (empty if none was given).
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Total duration `T` (s).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Pose at t = 0, (m, m, rad, rad).
    pub fn start_pose(&self) -> Pose {
        self.start
    }

    /// Pose at t = T, (m, m, rad, rad).
    pub fn end_pose(&self) -> Pose {
        match self.segments.last() {
            Some(s) => s.eval(s.duration).pose,
            None => self.start,
        }
    }

    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.segments.len()
    }

    /// `(start, end)` time of each segment (s).
    pub fn segment_spans(&self) -> Vec<(f64, f64)> {
        self.segments
            .iter()
            .map(|s| (s.t0, s.t0 + s.duration))
            .collect()
    }

    /// The exact range (min, max) of each pose coordinate (xm, zm, θ, ψ) over the whole path: the
    /// coordinates are linear in time on every segment except an ellipse's zm, whose extreme is
    /// at the arc's centre x when the arc passes over it.
    pub fn ranges(&self) -> [(f64, f64); 4] {
        let mut r = [(f64::INFINITY, f64::NEG_INFINITY); 4];
        let mut add = |p: &Pose| {
            for (i, v) in p.iter().enumerate() {
                r[i] = (r[i].0.min(*v), r[i].1.max(*v));
            }
        };
        add(&self.start);
        for s in &self.segments {
            add(&s.eval(0.0).pose);
            add(&s.eval(s.duration).pose);
            if let Shape::Ellipse { x0, x1, xc, .. } = s.shape {
                if (x0.min(x1)..=x0.max(x1)).contains(&xc) && x1 != x0 {
                    add(&s.eval((xc - x0) / (x1 - x0) * s.duration).pose);
                }
            }
        }
        r
    }

    /// Interior junction times (s), where one segment ends and the next begins.
    pub fn junction_times(&self) -> Vec<f64> {
        self.segments.iter().skip(1).map(|s| s.t0).collect()
    }

    /// Pose, velocity and acceleration at `t` (s), closed-form. At a junction the later segment is
    /// used; `t = T` gives the end of the last. `t` outside `[0, T]` is an error (a rounding slack
    /// of 1e-12·max(1, T) s is accepted and clamped).
    pub fn state(&self, t: f64) -> Result<MotionState> {
        self.state_at(t)
    }

    /// [`Path::state`] over any number type; the segment is chosen by `t.value()`.
    pub fn state_at<T: Scalar>(&self, t: T) -> Result<MotionState<T>> {
        let tv = check_time(&self.name, t.value(), self.duration)?;
        let index = self
            .segments
            .partition_point(|s| s.t0 <= tv)
            .saturating_sub(1);
        let segment = &self.segments[index];
        // The checked time may have been clamped into [0, T]: keep t's derivative or width.
        let tau = t + (tv - t.value()) - segment.t0;
        let mut state = segment.eval_at(tau);
        if let Some(f) = &self.force {
            state.wrench = Some(f.at(t + (tv - t.value())));
        }
        Ok(state)
    }
}

#[cfg(test)]
pub(crate) mod tests {

    #[test]
    fn exact_ranges_hold_every_sample_and_are_reached() {
        for name in crate::trajectory::builtin_names() {
            let t = crate::trajectory::builtin(name).unwrap();
            let crate::trajectory::Trajectory::Analytic(p) = &t else {
                continue;
            };
            let r = p.ranges();
            let s = crate::trajectory::dense(&t, 1e-3).unwrap();
            for i in 0..4 {
                let (lo, hi) = s
                    .states
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |a, st| {
                        (a.0.min(st.pose[i]), a.1.max(st.pose[i]))
                    });
                assert!(
                    r[i].0 <= lo + 1e-12 && hi <= r[i].1 + 1e-12,
                    "{name} {i}: {r:?}"
                );
                assert!(
                    lo - r[i].0 < 1e-6 && r[i].1 - hi < 1e-6,
                    "{name} {i}: {r:?} vs {lo}, {hi}"
                );
            }
        }
    }

    use super::*;

    /// Check analytic velocity/acceleration against central differences (h = 1e-6 s) at `n`
    /// times in (0, T), away from junctions.
    pub(crate) fn check_derivatives(path: &Path, n: usize) {
        let h = 1e-6;
        let t_end = path.duration();
        let junctions = path.junction_times();
        let mut checked = 0;
        for k in 0..n {
            let t = t_end * (k as f64 + 0.5) / n as f64;
            if junctions.iter().any(|j| (t - j).abs() < 1e-4) || t < 1e-4 || t > t_end - 1e-4 {
                continue;
            }
            let s = path.state(t).unwrap();
            let sp = path.state(t + h).unwrap();
            let sm = path.state(t - h).unwrap();
            let fd_v = (sp.pose - sm.pose) / (2.0 * h);
            let fd_a = (sp.velocity - sm.velocity) / (2.0 * h);
            for i in 0..4 {
                let tol_v = 1e-6 * s.velocity[i].abs() + 1e-9;
                assert!(
                    (fd_v[i] - s.velocity[i]).abs() <= tol_v,
                    "{}: t = {t}, coord {i}: v = {}, fd = {}",
                    path.name(),
                    s.velocity[i],
                    fd_v[i]
                );
                let tol_a = 1e-6 * s.acceleration[i].abs() + 1e-9;
                assert!(
                    (fd_a[i] - s.acceleration[i]).abs() <= tol_a,
                    "{}: t = {t}, coord {i}: a = {}, fd = {}",
                    path.name(),
                    s.acceleration[i],
                    fd_a[i]
                );
            }
            checked += 1;
        }
        assert!(checked > n / 2, "too few points checked: {checked}");
    }

    /// A user file with every segment kind and every orientation option.
    pub(crate) const ALL_KINDS: &str = r#"
name = "all-kinds"
description = "every segment kind"
[start]
x_m = -0.05
z_m = 0.7
theta_deg = 5.0
psi_rad = 0.0

[[segment]]
kind = "line"
to_x_m = 0.17
speed_m_s = 0.02
theta_rate_deg_s = 1.0
psi_rate_rad_s = -0.01

[[segment]]
kind = "ellipse"
z0_m = 0.3
a_m = 0.5
b_m = 0.2
x_center_m = 0.05
to_x_m = -0.1
speed_x_m_s = 0.01
to_theta_deg = -5.0
to_psi_rad = 0.05

[[segment]]
kind = "hold"
duration_s = 3
to_theta_deg = 0.0

[[segment]]
kind = "line"
to_z_m = 0.75
duration_s = 2.5
psi_rate_deg_s = 2.0
"#;

    fn err(text: &str) -> String {
        Path::from_toml_str(text, "bad.toml")
            .unwrap_err()
            .to_string()
    }

    const HEAD: &str = "[start]\nx_m = 0.0\nz_m = 0.7\n";

    #[test]
    fn all_kinds_values_and_derivatives() {
        let p = Path::from_toml_str(ALL_KINDS, "all.toml").unwrap();
        assert_eq!(p.name(), "all-kinds");
        assert_eq!(p.segment_count(), 4);
        let spans = p.segment_spans();
        assert!((spans[0].1 - 11.0).abs() < 1e-12);
        assert!((spans[1].1 - 38.0).abs() < 1e-12);
        assert!((p.duration() - 43.5).abs() < 1e-12);
        // End of the line: x = 0.17, θ = 5° + 11°, ψ = −0.11 rad.
        let s = p.state(11.0 - 1e-12).unwrap();
        assert!((s.pose[0] - 0.17).abs() < 1e-12);
        assert!((s.pose[2] - 16f64.to_radians()).abs() < 1e-12);
        assert!((s.pose[3] + 0.11).abs() < 1e-12);
        // On the ellipse at u = 0.6 (start) z = 0.3 + 0.5·0.8 = 0.7, at x = xc, z = 0.8.
        let t_centre = 11.0 + 0.12 / 0.01;
        let s = p.state(t_centre).unwrap();
        assert!((s.pose[0] - 0.05).abs() < 1e-12);
        assert!((s.pose[1] - 0.8).abs() < 1e-12);
        assert!(s.velocity[1].abs() < 1e-12);
        // z'' = −a v²/b² at the top.
        assert!((s.acceleration[1] + 0.5 * 1e-4 / 0.04).abs() < 1e-12);
        // Ellipse end: x = −0.1, u = −0.75, θ = −5°, ψ = 0.05.
        let s = p.state(38.0).unwrap();
        assert!((s.pose[0] + 0.1).abs() < 1e-12);
        assert!((s.pose[1] - (0.3 + 0.5 * (1.0f64 - 0.5625).sqrt())).abs() < 1e-12);
        assert!((s.pose[2] + 5f64.to_radians()).abs() < 1e-12);
        assert_eq!(s.velocity[0], 0.0, "the hold starts at t = 38 s");
        let before = p.state(38.0 - 1e-9).unwrap();
        assert!((before.pose[2] + 5f64.to_radians()).abs() < 1e-9);
        assert!((before.pose[3] - 0.05).abs() < 1e-9);
        // Hold: origin still, θ to 0 in 3 s.
        let s = p.state(39.5).unwrap();
        assert_eq!(s.velocity[0], 0.0);
        assert_eq!(s.velocity[1], 0.0);
        assert!((s.velocity[2] - 5f64.to_radians() / 3.0).abs() < 1e-12);
        // Last line: vertical, 0.05 m in 2.5 s, ψ at 2°/s.
        let e = p.end_pose();
        assert!((e[1] - 0.75).abs() < 1e-12 && (e[0] + 0.1).abs() < 1e-12);
        assert!((e[2]).abs() < 1e-12);
        assert!((e[3] - (0.05 + 5f64.to_radians())).abs() < 1e-12);
        let s = p.state(p.duration()).unwrap();
        assert_eq!(s.pose, e);
        let z_ellipse_end = 0.3 + 0.5 * (1.0f64 - 0.5625).sqrt();
        assert!((s.velocity[1] - (0.75 - z_ellipse_end) / 2.5).abs() < 1e-12);
        check_derivatives(&p, 400);
    }

    #[test]
    fn evaluation_over_dual_time_gives_the_analytic_velocity() {
        use num_dual::Dual64;
        let p = Path::from_toml_str(ALL_KINDS, "all.toml").unwrap();
        for t in [1.3, 12.7, 25.0, 39.1, 42.0] {
            let exact = p.state(t).unwrap();
            let dual = p.state_at(Dual64::new(t, 1.0)).unwrap();
            for i in 0..4 {
                assert!((dual.pose[i].re - exact.pose[i]).abs() < 1e-15);
                assert!(
                    (dual.pose[i].eps - exact.velocity[i]).abs() < 1e-12,
                    "t = {t}, coord {i}: {} vs {}",
                    dual.pose[i].eps,
                    exact.velocity[i]
                );
                assert!((dual.velocity[i].eps - exact.acceleration[i]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn junction_takes_later_segment() {
        let p = Path::from_toml_str(ALL_KINDS, "all.toml").unwrap();
        let j = p.junction_times();
        assert_eq!(j.len(), 3);
        let s = p.state(j[0]).unwrap();
        // The ellipse starts moving towards −x.
        assert!((s.velocity[0] + 0.01).abs() < 1e-12);
        let s = p.state(j[1]).unwrap();
        assert_eq!(s.velocity[0], 0.0);
    }

    #[test]
    fn toml_round_trip() {
        let p = Path::from_toml_str(ALL_KINDS, "all.toml").unwrap();
        let text = p.to_toml_string().unwrap();
        let q = Path::from_toml_str(&text, "again.toml").unwrap();
        assert_eq!(p, q);
        assert_eq!(q.to_toml_string().unwrap(), text);
        // Without a name, the name comes from the file stem and survives the round trip.
        let r = Path::from_toml_str(
            &format!("{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\n"),
            "dir/my-hold.toml",
        )
        .unwrap();
        assert_eq!(r.name(), "my-hold");
        let r2 = Path::from_toml_str(&r.to_toml_string().unwrap(), "x.toml").unwrap();
        assert_eq!(r2.name(), "my-hold");
        assert_eq!(r, r2);
    }

    #[test]
    fn integers_are_accepted_for_floats() {
        let p = Path::from_toml_str(
            "[start]\nx_m = 0\nz_m = 1\n[[segment]]\nkind = \"line\"\nto_x_m = 1\nduration_s = 10\n",
            "int.toml",
        )
        .unwrap();
        assert!((p.state(5.0).unwrap().pose[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn unknown_keys_name_the_key_source_and_line() {
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspead_m_s = 0.02\n"
        ));
        assert!(m.starts_with("bad.toml:7:"), "{m}");
        assert!(m.contains("spead_m_s"), "{m}");
        assert!(!m.contains('\n'), "{m}");
        let m = err("[start]\nx_m = 0.0\nz_m = 0.7\ny_m = 0\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n");
        assert!(m.contains("y_m") && m.starts_with("bad.toml:4:"), "{m}");
        let m = err(&format!("colour = 1\n{HEAD}"));
        assert!(m.contains("colour"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"circle\"\nduration_s = 1\n"
        ));
        assert!(m.contains("circle"), "{m}");
        let m = err(&format!("{HEAD}[[segment]]\nduration_s = 1\n"));
        assert!(m.contains("kind"), "{m}");
        let m = err("[start]\nx_m = 0.0\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n");
        assert!(m.contains("z_m"), "{m}");
        let m = err("this is not toml = = =");
        assert!(m.starts_with("bad.toml:1:"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = \"long\"\n"
        ));
        assert!(m.starts_with("bad.toml:6:14: duration_s: "), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"arc\"\nduration_s = 1\n"
        ));
        assert!(
            m.starts_with("bad.toml:5:8: kind: ") && m.contains("`arc`"),
            "{m}"
        );
    }

    #[test]
    fn non_finite_values_name_the_field() {
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = nan\n"
        ));
        assert!(
            m.contains("segment 1 (line)") && m.contains("speed_m_s") && m.contains("finite"),
            "{m}"
        );
        let m =
            err("[start]\nx_m = nan\nz_m = 0.7\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n");
        assert!(m.contains("[start]") && m.contains("x_m"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = inf\n"
        ));
        assert!(m.contains("duration_s"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\nto_theta_deg = -inf\n"
        ));
        assert!(m.contains("to_theta_deg"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 1e308\nspeed_m_s = 1e-308\n"
        ));
        assert!(m.contains("duration"), "{m}");
    }

    #[test]
    fn bad_segments_are_rejected() {
        // Empty segment list.
        let m = err(HEAD);
        assert!(m.contains("segment") && m.starts_with("bad.toml"), "{m}");
        // Zero-length line.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.0\nto_z_m = 0.7\nspeed_m_s = 0.02\n"
        ));
        assert!(m.contains("zero length") && m.contains("to_x_m"), "{m}");
        // Zero and negative durations and speeds.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 0\n"
        ));
        assert!(m.contains("duration_s") && m.contains("positive"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = -0.02\n"
        ));
        assert!(m.contains("speed_m_s") && m.contains("positive"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nduration_s = 0.0\n"
        ));
        assert!(m.contains("duration_s"), "{m}");
        // Both or neither of speed / duration.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = 0.02\nduration_s = 5\n"
        ));
        assert!(m.contains("speed_m_s") && m.contains("duration_s"), "{m}");
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\n"
        ));
        assert!(m.contains("speed_m_s or duration_s"), "{m}");
        // Fields that do not apply.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\nspeed_m_s = 0.02\n"
        ));
        assert!(
            m.contains("speed_m_s") && m.contains("does not apply"),
            "{m}"
        );
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = 0.02\nb_m = 0.2\n"
        ));
        assert!(m.contains("b_m") && m.contains("does not apply"), "{m}");
        // Conflicting orientation options.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\nto_psi_deg = 1\npsi_rate_deg_s = 1\n"
        ));
        assert!(
            m.contains("to_psi_deg") && m.contains("psi_rate_deg_s"),
            "{m}"
        );
        let m = err("[start]\nx_m = 0\nz_m = 0.7\ntheta_deg = 1\ntheta_rad = 0.1\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n");
        assert!(m.contains("theta_deg") && m.contains("theta_rad"), "{m}");
        // Empty name.
        let m = err(&format!(
            "name = \"\"\n{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\n"
        ));
        assert!(m.contains("name"), "{m}");
        // The second segment's error names its index.
        let m = err(&format!(
            "{HEAD}[[segment]]\nkind = \"hold\"\nduration_s = 1\n[[segment]]\nkind = \"hold\"\nduration_s = -1\n"
        ));
        assert!(m.contains("segment 2 (hold)"), "{m}");
    }

    #[test]
    fn ellipse_errors() {
        let on = "[start]\nx_m = 0.0\nz_m = 0.8\n[[segment]]\nkind = \"ellipse\"\nz0_m = 0.3\na_m = 0.5\nb_m = 0.2\n";
        assert!(
            Path::from_toml_str(&format!("{on}to_x_m = 0.1\nspeed_x_m_s = 0.01\n"), "ok").is_ok()
        );
        // Within the tolerance (1e-6 m) the start is taken as on the curve; beyond, it is not.
        let near = on.replace("z_m = 0.8", "z_m = 0.8000005");
        assert!(
            Path::from_toml_str(&format!("{near}to_x_m = 0.1\nspeed_x_m_s = 0.01\n"), "ok").is_ok()
        );
        // Start off the curve.
        let off = on.replace("z_m = 0.8", "z_m = 0.80001");
        let m = err(&format!("{off}to_x_m = 0.1\nspeed_x_m_s = 0.01\n"));
        assert!(
            m.contains("not on the ellipse")
                && m.contains("z0_m")
                && m.contains("segment 1 (ellipse)"),
            "{m}"
        );
        // Touching |x − xc| = b.
        let m = err(&format!("{on}to_x_m = 0.2\nspeed_x_m_s = 0.01\n"));
        assert!(m.contains("b_m") && m.contains("infinite"), "{m}");
        let m = err(&format!("{on}to_x_m = -0.3\nspeed_x_m_s = 0.01\n"));
        assert!(m.contains("b_m"), "{m}");
        // Missing and bad parameters.
        let m = err("[start]\nx_m = 0.0\nz_m = 0.8\n[[segment]]\nkind = \"ellipse\"\nz0_m = 0.3\nb_m = 0.2\nto_x_m = 0.1\nspeed_x_m_s = 0.01\n");
        assert!(m.contains("a_m"), "{m}");
        let m = err(&format!(
            "{}to_x_m = 0.1\nspeed_x_m_s = 0.01\n",
            on.replace("b_m = 0.2", "b_m = 0.0")
        ));
        assert!(m.contains("b_m") && m.contains("positive"), "{m}");
        let m = err(&format!("{on}to_x_m = 0.0\nspeed_x_m_s = 0.01\n"));
        assert!(m.contains("zero length"), "{m}");
        let m = err(&format!("{on}to_x_m = 0.1\nspeed_x_m_s = 0\n"));
        assert!(m.contains("speed_x_m_s"), "{m}");
        let m = err(&format!(
            "{on}to_x_m = 0.1\nspeed_x_m_s = 0.01\nto_z_m = 0.7\n"
        ));
        assert!(m.contains("to_z_m") && m.contains("does not apply"), "{m}");
        // Start outside the ellipse's x range.
        let far = "[start]\nx_m = 0.5\nz_m = 0.8\n[[segment]]\nkind = \"ellipse\"\nz0_m = 0.3\na_m = 0.5\nb_m = 0.2\nto_x_m = 0.1\nspeed_x_m_s = 0.01\n";
        let m = err(far);
        assert!(m.contains("start") && m.contains("b_m"), "{m}");
    }

    #[test]
    fn no_panic_on_truncated_or_mangled_input() {
        for cut in 0..ALL_KINDS.len() {
            if ALL_KINDS.is_char_boundary(cut) {
                let _ = Path::from_toml_str(&ALL_KINDS[..cut], "cut.toml");
            }
        }
        for (from, to) in [
            ("0.", "-"),
            ("=", "= nan #"),
            ("\"", ""),
            ("5", "1e999"),
            ("_", ""),
        ] {
            let _ = Path::from_toml_str(&ALL_KINDS.replace(from, to), "mangled.toml");
        }
    }
}
