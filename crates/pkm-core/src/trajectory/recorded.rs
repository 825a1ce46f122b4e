//! Recorded exercises: poses sampled in time (the lab's files are at a fixed 100 Hz; a timed pose
//! file gives its own increasing times).
//!
//! Between samples the pose is interpolated linearly. Velocities at the samples come from the poses
//! by central differences (one-sided at the two ends). Accelerations, which a second difference
//! would amplify the recording's rounding into, come from a smoothing filter: at each sample, the
//! second derivative of the quadratic fitted by least squares to the
//! [`ACCELERATION_WINDOW`] samples around it (a Savitzky–Golay filter at a fixed step; near the
//! ends the window keeps its length and shifts inwards; its error bound is stated there). Both are
//! interpolated linearly between samples too. A sampled exercise whose source is analytic (a
//! generated prescription) carries its exact velocities and accelerations instead
//! ([`Recorded::with_derivatives`]): only recordings are differentiated and filtered.

use super::{check_time, lab, ForceSeries, MotionState, Pose};
use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// A recorded exercise: `n ≥ 2` poses at strictly increasing times starting at 0. Serialized as
/// its name, description, times and poses; deserializing validates them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(into = "RecordedData", try_from = "RecordedData")]
pub struct Recorded {
    name: String,
    description: String,
    times: Vec<f64>,
    poses: Vec<Pose>,
    velocities: Vec<Pose>,
    accelerations: Vec<Pose>,
    /// The velocities and accelerations were given by the exercise's source (a prescription's
    /// analytic schedule), not computed from the poses.
    exact: bool,
    force: Option<ForceSeries>,
}

/// The stored form of a recording: the derivatives are recomputed from the poses unless the
/// source gave them (`velocities` and `accelerations`, one row per pose).
#[derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct RecordedData {
    name: String,
    description: String,
    times: Vec<f64>,
    poses: Vec<[f64; 4]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    velocities: Option<Vec<[f64; 4]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    accelerations: Option<Vec<[f64; 4]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    force: Option<ForceSeries>,
}

impl From<Recorded> for RecordedData {
    fn from(r: Recorded) -> Self {
        let rows = |v: &[Pose]| v.iter().map(|p| (*p).into()).collect::<Vec<[f64; 4]>>();
        RecordedData {
            force: r.force,
            poses: rows(&r.poses),
            velocities: r.exact.then(|| rows(&r.velocities)),
            accelerations: r.exact.then(|| rows(&r.accelerations)),
            name: r.name,
            description: r.description,
            times: r.times,
        }
    }
}

impl TryFrom<RecordedData> for Recorded {
    type Error = Error;
    fn try_from(d: RecordedData) -> Result<Recorded> {
        let poses = d.poses.into_iter().map(Pose::from).collect();
        let r = Recorded::from_timed_poses(d.name, d.times, poses)?.with_description(d.description);
        let r = match (d.velocities, d.accelerations) {
            (None, None) => r,
            (Some(v), Some(a)) => r.with_derivatives(
                v.into_iter().map(Pose::from).collect(),
                a.into_iter().map(Pose::from).collect(),
            )?,
            _ => {
                return Err(Error::input(format!(
                    "{}: velocities and accelerations are given together or not at all",
                    r.name
                )))
            }
        };
        match d.force {
            Some(f) => r.with_force(f),
            None => Ok(r),
        }
    }
}

/// Derivative at each sample: central differences inside, one-sided at the ends (`n ≥ 2`).
fn differentiate(values: &[Pose], times: &[f64]) -> Vec<Pose> {
    let n = values.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (values[b] - values[a]) / (times[b] - times[a])
        })
        .collect()
}

/// The fastest a recorded exercise may move (m/s, rad/s): a knee exercise stays well under 1 m/s
/// and 2 rad/s; a recording past 10 has its times wrong (µs for s, rows out of order), and its
/// friction would come out in kilonewtons.
pub const MAX_RECORDED_RATE: f64 = 10.0;

/// The samples the acceleration filter fits a quadratic to: 11, ±50 ms at the lab's 100 Hz. A
/// quadratic is reproduced exactly; rounding to 6 decimals (1 µm) leaves about 1e-4 m/s² of
/// noise, against 2e-3 m/s² for a plain second difference; motions faster than about 5 Hz are
/// attenuated.
///
/// The filter's error bound: at a sample with the whole window around it, the filtered
/// acceleration differs from the motion's by at most `(Σ|w_j|·j⁴/24)·Δt²·J4 ≈ 2.16·Δt²·J4`
/// (`J4` the largest |fourth derivative| over the window; 2.2e-4 s²·J4 at 100 Hz), plus the
/// rounding noise above; near the ends, where the window shifts inwards, more. A 10° minimum-jerk
/// sweep at 55 °/s has J4 = 360·Δ/T⁴ and loses about 11 % of its peak acceleration: analytic
/// sources (the built-in exercises, prescriptions) carry their exact derivatives instead.
pub const ACCELERATION_WINDOW: usize = 11;

/// Second derivative at each sample from a local quadratic least-squares fit over
/// [`ACCELERATION_WINDOW`] samples (all of them when fewer; zero with fewer than 3).
fn smoothed_second_derivative(values: &[Pose], times: &[f64]) -> Vec<Pose> {
    let n = values.len();
    if n < 3 {
        return vec![Pose::zeros(); n];
    }
    let w = ACCELERATION_WINDOW.min(n);
    let half = w / 2;
    // The fit's weights depend on the sample times relative to the window only: on a uniform
    // grid (every lab file) each of the w positions in the window has one set of weights.
    let dt = times[1] - times[0];
    let uniform = times
        .iter()
        .enumerate()
        .all(|(k, t)| (t - times[0] - k as f64 * dt).abs() <= 1e-9 * dt.max(1e-300));
    // Weights of the values in the window around a sample at position `at` of it, the window's
    // times given relative to its first.
    let weights = |ts: &dyn Fn(usize) -> f64, at: usize| -> Option<Vec<f64>> {
        // Normal equations of p(τ) = c0 + c1·τ + c2·τ², τ = (t − t_k)/s scaled for conditioning;
        // the second derivative 2·c2/s² is linear in the values.
        let scale = (ts(w - 1) - ts(0)).max(f64::MIN_POSITIVE);
        let basis: Vec<_> = (0..w)
            .map(|j| {
                let tau = (ts(j) - ts(at)) / scale;
                nalgebra::Vector3::new(1.0, tau, tau * tau)
            })
            .collect();
        let m = basis
            .iter()
            .fold(nalgebra::Matrix3::<f64>::zeros(), |m, b| {
                m + b * b.transpose()
            });
        let e2 = m.lu().solve(&nalgebra::Vector3::new(0.0, 0.0, 1.0))?;
        Some(
            basis
                .iter()
                .map(|b| 2.0 * e2.dot(b) / (scale * scale))
                .collect(),
        )
    };
    let on_grid: Vec<Option<Vec<f64>>> = if uniform {
        (0..w).map(|at| weights(&|j| j as f64 * dt, at)).collect()
    } else {
        Vec::new()
    };
    (0..n)
        .map(|k| {
            let lo = k.saturating_sub(half).min(n - w);
            let own;
            let wts = if uniform {
                on_grid[k - lo].as_deref()
            } else {
                own = weights(&|j| times[lo + j] - times[lo], k - lo);
                own.as_deref()
            };
            match wts {
                Some(wts) => wts
                    .iter()
                    .zip(&values[lo..lo + w])
                    .fold(Pose::zeros(), |acc, (c, v)| acc + *c * v),
                None => Pose::zeros(),
            }
        })
        .collect()
}

impl Recorded {
    /// Build from poses `(xm, zm, θ, ψ)` (m, m, rad, rad) sampled every `dt` seconds. Needs at
    /// least 2 finite poses and a finite `dt > 0`.
    pub fn from_poses(name: impl Into<String>, dt: f64, poses: Vec<Pose>) -> Result<Recorded> {
        let name = name.into();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(format!(
                "{name}: the sample step dt must be a positive finite number of seconds, got {dt}"
            )));
        }
        let times = (0..poses.len()).map(|k| k as f64 * dt).collect();
        Recorded::from_timed_poses(name, times, poses)
    }

    /// [`Recorded::from_poses`] with the velocities and accelerations at the samples given by
    /// the exercise's source (an analytic schedule), used as they are instead of the recording's
    /// differences and filter (see [`Recorded::with_derivatives`]).
    pub fn from_poses_with_derivatives(
        name: impl Into<String>,
        dt: f64,
        poses: Vec<Pose>,
        velocities: Vec<Pose>,
        accelerations: Vec<Pose>,
    ) -> Result<Recorded> {
        Recorded::from_poses(name, dt, poses)?.with_derivatives(velocities, accelerations)
    }

    /// The same samples with their exact velocities and accelerations (one row each per pose,
    /// finite): between samples they are interpolated linearly, as the poses are, so the state
    /// between two samples is off the source's by at most Δt²/8 of its next-higher derivative's
    /// bound (at 100 Hz and a 10° min-jerk sweep at 55 °/s, under 1 % of the peak acceleration).
    pub fn with_derivatives(
        mut self,
        velocities: Vec<Pose>,
        accelerations: Vec<Pose>,
    ) -> Result<Recorded> {
        for (what, rows) in [
            ("velocities", &velocities),
            ("accelerations", &accelerations),
        ] {
            if rows.len() != self.poses.len() {
                return Err(Error::input(format!(
                    "{}: {} rows of {what} for {} poses",
                    self.name,
                    rows.len(),
                    self.poses.len()
                )));
            }
            if let Some(k) = rows.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
                return Err(Error::input(format!(
                    "{}: {what} row {} (t = {} s) is not finite",
                    self.name,
                    k + 1,
                    self.times[k]
                )));
            }
        }
        if let Some((k, v)) = velocities
            .iter()
            .enumerate()
            .find(|(_, v)| v.amax() > MAX_RECORDED_RATE)
        {
            return Err(Error::input(format!(
                "{}: velocity row {} (t = {} s) is {} m/s or rad/s, more than the {MAX_RECORDED_RATE} \
                 an exercise may move at",
                self.name,
                k + 1,
                crate::text::number(self.times[k]),
                crate::text::number(v.amax())
            )));
        }
        self.velocities = velocities;
        self.accelerations = accelerations;
        self.exact = true;
        Ok(self)
    }

    /// Whether the velocities and accelerations were given by the source (true) or computed
    /// from the poses by differences and the acceleration filter (false).
    pub fn has_exact_derivatives(&self) -> bool {
        self.exact
    }

    /// Build from poses at the given strictly increasing times (s); the first time becomes 0.
    pub fn from_timed_poses(
        name: impl Into<String>,
        times: Vec<f64>,
        poses: Vec<Pose>,
    ) -> Result<Recorded> {
        let name = name.into();
        if poses.len() < 2 {
            return Err(Error::input(format!(
                "{name}: a recorded exercise needs at least 2 poses, got {}",
                poses.len()
            )));
        }
        if times.len() != poses.len() {
            return Err(Error::input(format!(
                "{name}: {} times for {} poses",
                times.len(),
                poses.len()
            )));
        }
        if let Some(k) = times.iter().position(|t| !t.is_finite()) {
            return Err(Error::input(format!(
                "{name}: time of sample {} is not finite",
                k + 1
            )));
        }
        if let Some(k) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::input(format!(
                "{name}: time does not increase at sample {} ({} s after {} s)",
                k + 2,
                times[k + 1],
                times[k]
            )));
        }
        let t0 = times[0];
        let times: Vec<f64> = times.iter().map(|t| t - t0).collect();
        if let Some(k) = poses.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(Error::input(format!(
                "{name}: pose {} (t = {} s) is not finite",
                k + 1,
                times[k]
            )));
        }
        let duration = *times.last().expect("at least 2");
        let velocities = differentiate(&poses, &times);
        if let Some((k, v)) = velocities
            .iter()
            .enumerate()
            .find(|(_, v)| v.amax() > MAX_RECORDED_RATE)
        {
            return Err(Error::input(format!(
                "{name}: pose {} (t = {} s) moves at {} m/s or rad/s, not a plausible exercise \
                 (at most {MAX_RECORDED_RATE}): are the times in seconds, and the rows in order?",
                k + 1,
                crate::text::number(times[k]),
                crate::text::number(v.amax())
            )));
        }
        let accelerations = smoothed_second_derivative(&poses, &times);
        let description = format!("recorded: {} poses over {} s", poses.len(), duration);
        Ok(Recorded {
            name,
            description,
            times,
            poses,
            velocities,
            accelerations,
            exact: false,
            force: None,
        })
    }

    /// Read a lab pose file (`ref_cart_*.txt`: rows `x z θ ψ` in m and rad, one per
    /// [`lab::LAB_TICK_S`]); the name is the file stem.
    ///
    /// A file whose rows have five numbers is a timed pose file: `t x z θ ψ` (s, m, m, rad, rad)
    /// with strictly increasing t.
    pub fn from_cart_file(file: &std::path::Path) -> Result<Recorded> {
        let text = crate::files::read_text(file)?;
        let name = file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("recorded")
            .to_string();
        Recorded::from_cart_text(&text, &file.display().to_string(), name)
    }

    /// [`Recorded::from_cart_file`] from the file's text; `source` names it in messages.
    pub fn from_cart_text(text: &str, source: &str, name: impl Into<String>) -> Result<Recorded> {
        let name = name.into();
        let built = if lab::column_count(text) == 5 {
            let rows = lab::parse_table::<5>(text, source)?;
            let times = rows.iter().map(|r| r[0]).collect();
            let poses = rows
                .iter()
                .map(|r| Pose::new(r[1], r[2], r[3], r[4]))
                .collect();
            Recorded::from_timed_poses(name, times, poses)
        } else {
            let rows = lab::parse_rows(text, source)?;
            let poses = rows.iter().map(|r| Pose::from_row_slice(r)).collect();
            Recorded::from_poses(name, lab::LAB_TICK_S, poses)
        };
        built
            .map_err(|e| Error::input(format!("{source}: {e}")))
            .map(|r| {
                let description = format!("{} from {source}", r.description);
                r.with_description(description)
            })
    }

    /// Read a lab joint file (`ref_qinde_*.txt`: rows `q13 q23 q33 q42` in m, one per
    /// [`lab::LAB_TICK_S`]) and turn it into poses by forward kinematics: the first row in the
    /// working assembly mode (a level start), every later row by continuation from the previous
    /// pose, as the robot's controller would follow it.
    pub fn from_qinde_file(
        file: &std::path::Path,
        model: &crate::model::Model,
    ) -> Result<Recorded> {
        use crate::forward::fk;
        let rows = lab::read_rows(file)?;
        let source = file.display().to_string();
        let lengths: Vec<nalgebra::Vector4<f64>> =
            rows.iter().map(|r| nalgebra::Vector4::from(*r)).collect();
        let run = fk::continuation(
            model,
            &lengths,
            fk::Start::WorkingMode,
            fk::Predictor::Linear,
            &fk::FkOptions::default(),
        );
        if let Some((row, e)) = run.lost {
            return Err(e.context(format!("{source}:{}", row + 1)));
        }
        let poses: Vec<Pose> = run.steps.iter().map(|s| s.solution.pose).collect();
        let name = file
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("recorded")
            .to_string();
        Recorded::from_poses(name, lab::LAB_TICK_S, poses)
            .map_err(|e| Error::input(format!("{source}: {e}")))
            .map(|r| {
                let description =
                    format!("{} from {} by forward kinematics", r.description, source);
                r.with_description(description)
            })
    }

    /// The same recording with the patient's force along it: one row per pose row (the rows
    /// then follow the recording's own times).
    pub fn with_force(mut self, force: ForceSeries) -> Result<Recorded> {
        force.validate()?;
        if force.len() != self.poses.len() {
            return Err(Error::input(format!(
                "{}: {} rows, but the exercise {} has {} pose rows: a force file needs one row per \
                 pose row",
                force.source,
                force.len(),
                self.name,
                self.poses.len()
            )));
        }
        self.force = Some(force);
        Ok(self)
    }

    /// The patient's force along the recording, when it carries one.
    pub fn force(&self) -> Option<&ForceSeries> {
        self.force.as_ref()
    }

    /// Replace the one-line description.
    pub fn with_description(mut self, description: impl Into<String>) -> Recorded {
        self.description = description.into();
        self
    }

    /// Exercise name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One-line description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Mean sample step (s).
    pub fn dt(&self) -> f64 {
        self.duration() / (self.times.len() - 1) as f64
    }

    /// Sample times (s), from 0.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Always false (at least 2 samples); present for API symmetry with [`Recorded::len`].
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The recorded poses, (m, m, rad, rad).
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// Duration (s): the last sample's time.
    pub fn duration(&self) -> f64 {
        *self.times.last().expect("at least 2 samples")
    }

    /// State at `t` (s): linear interpolation of the poses and of the sample velocities and
    /// accelerations. `t` outside `[0, T]` is an error.
    pub fn state(&self, t: f64) -> Result<MotionState> {
        self.state_at(t)
    }

    /// [`Recorded::state`] over any number type; the pair of samples is chosen by `t.value()`.
    pub fn state_at<T: Scalar>(&self, t: T) -> Result<MotionState<T>> {
        let tv = check_time(&self.name, t.value(), self.duration())?;
        let last = self.poses.len() - 2;
        let k = self
            .times
            .partition_point(|&s| s <= tv)
            .saturating_sub(1)
            .min(last);
        let f = (t + (tv - t.value()) - self.times[k]) / (self.times[k + 1] - self.times[k]);
        // One occurrence of f: an enclosure of times maps to a tight enclosure of poses.
        let lerp = |v: &[Pose]| Pose::<T>::from_fn(|i, _| f * (v[k + 1][i] - v[k][i]) + v[k][i]);
        Ok(MotionState {
            pose: lerp(&self.poses),
            velocity: lerp(&self.velocities),
            acceleration: lerp(&self.accelerations),
            wrench: self.force.as_ref().map(|w| {
                let (a, b) = (&w.rows[k], &w.rows[k + 1]);
                std::array::from_fn(|i| f * (b[i] - a[i]) + a[i])
            }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_pose_files() {
        let dir = std::env::temp_dir().join(format!("pkm-timed-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("timed.txt");
        std::fs::write(&f, "1.0 0.0 0.7 0 0\n1.5 0.01 0.7 0 0\n2.5 0.03 0.7 0 0\n").unwrap();
        let r = Recorded::from_cart_file(&f).unwrap();
        assert_eq!(r.times(), &[0.0, 0.5, 1.5]);
        assert!((r.state(1.0).unwrap().pose[0] - 0.02).abs() < 1e-15);
        assert!((r.state(0.5).unwrap().velocity[0] - 0.02).abs() < 1e-12);
        std::fs::write(&f, "1.0 0.0 0.7 0 0\n1.0 0.01 0.7 0 0\n").unwrap();
        let e = Recorded::from_cart_file(&f).unwrap_err().to_string();
        assert!(e.contains("does not increase at sample 2"), "{e}");
        std::fs::write(&f, "1.0 0.0 0.7 0 0\n2.0 0.01 0.7 0\n").unwrap();
        let e = Recorded::from_cart_file(&f).unwrap_err().to_string();
        assert!(e.contains("timed.txt:2: expected 5"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The acceleration filter reproduces a quadratic exactly and keeps 1 µm rounding (the lab's
    /// 6 decimals) below 1e-3 m/s², where a plain second difference at 100 Hz makes up to 1e-2.
    #[test]
    fn acceleration_filter_tames_rounding() {
        let (c, dt) = (0.3, 0.01);
        let exact = |t: f64| 0.1 * (2.0 * t).sin() + c * t * t;
        let poses: Vec<Pose> = (0..400)
            .map(|k| {
                let x = exact(k as f64 * dt);
                Pose::new((x * 1e6).round() / 1e6, 0.7, 0.0, 0.0)
            })
            .collect();
        let r = Recorded::from_poses("rounded", dt, poses.clone()).unwrap();
        let mut worst: f64 = 0.0;
        let mut worst_plain: f64 = 0.0;
        for k in 20..380 {
            let t = k as f64 * dt;
            let truth = -0.4 * (2.0 * t).sin() + 2.0 * c;
            let a = r.state(t).unwrap().acceleration[0];
            worst = worst.max((a - truth).abs());
            let plain = (poses[k + 1][0] - 2.0 * poses[k][0] + poses[k - 1][0]) / (dt * dt);
            worst_plain = worst_plain.max((plain - truth).abs());
        }
        assert!(worst < 1e-3, "filtered {worst}, plain {worst_plain}");
        assert!(worst_plain > 5e-3, "plain {worst_plain}");
    }

    #[test]
    fn quadratic_samples() {
        // x = c t², z = 0.7 + w t, θ = ψ = 0.
        let (c, w, dt) = (0.5, 0.01, 0.01);
        let poses: Vec<Pose> = (0..101)
            .map(|k| {
                let t = k as f64 * dt;
                Pose::new(c * t * t, 0.7 + w * t, 0.0, 0.0)
            })
            .collect();
        let r = Recorded::from_poses("quad", dt, poses).unwrap();
        assert_eq!(r.len(), 101);
        assert!((r.duration() - 1.0).abs() < 1e-15);
        // At a sample.
        let s = r.state(0.5).unwrap();
        assert!((s.pose[0] - 0.125).abs() < 1e-12);
        assert!((s.velocity[0] - 2.0 * c * 0.5).abs() < 1e-12);
        assert!((s.acceleration[0] - 2.0 * c).abs() < 1e-9);
        assert!((s.velocity[1] - w).abs() < 1e-12);
        assert!(s.acceleration[1].abs() < 1e-9);
        // Between samples: linear interpolation of the pose.
        let s = r.state(0.505).unwrap();
        let expected = 0.5 * (c * 0.25 + c * 0.51 * 0.51);
        assert!((s.pose[0] - expected).abs() < 1e-12);
        assert!((s.velocity[0] - 2.0 * c * 0.505).abs() < 1e-12);
        // Ends: one-sided differences.
        let s = r.state(0.0).unwrap();
        assert_eq!(s.pose[0], 0.0);
        assert!((s.velocity[0] - c * dt).abs() < 1e-12);
        let s = r.state(1.0).unwrap();
        assert!((s.pose[0] - c).abs() < 1e-12);
        assert!((s.velocity[0] - c * (1.0 - (0.99f64).powi(2)) / dt).abs() < 1e-9);
        assert!(r.state(1.01).is_err());
        assert!(r.state(-0.001).is_err());
    }

    #[test]
    fn bad_inputs() {
        let p = vec![Pose::zeros(), Pose::zeros()];
        let e = Recorded::from_poses("r", 0.0, p.clone())
            .unwrap_err()
            .to_string();
        assert!(e.contains("dt"), "{e}");
        assert!(Recorded::from_poses("r", f64::NAN, p.clone()).is_err());
        let e = Recorded::from_poses("r", 0.01, vec![Pose::zeros()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 2"), "{e}");
        let e = Recorded::from_poses(
            "r",
            0.01,
            vec![Pose::zeros(), Pose::new(0.0, f64::NAN, 0.0, 0.0)],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("pose 2"), "{e}");
        let two = Recorded::from_poses(
            "two",
            0.01,
            vec![Pose::zeros(), Pose::new(0.001, 0.0, 0.0, 0.0)],
        )
        .unwrap();
        let s = two.state(0.005).unwrap();
        assert!((s.velocity[0] - 0.1).abs() < 1e-12 && s.acceleration[0] == 0.0);
    }

    #[test]
    fn lab_file() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/upv-lab/ref_cart_TRR8_CF1_V1.txt");
        if !file.exists() {
            eprintln!("skipping: {} not found", file.display());
            return;
        }
        let r = Recorded::from_cart_file(&file).unwrap();
        assert_eq!(r.name(), "ref_cart_TRR8_CF1_V1");
        assert_eq!(r.len(), 8793);
        assert!((r.duration() - 87.92).abs() < 1e-9);
        assert_eq!(r.dt(), lab::LAB_TICK_S);
        let rows = lab::read_rows(&file).unwrap();
        let s = r.state(0.0).unwrap();
        assert_eq!(s.pose, Pose::from_row_slice(&rows[0]));
        let k = 4000;
        let s = r.state(k as f64 * 0.01 + 0.005).unwrap();
        let mid = (Pose::from_row_slice(&rows[k]) + Pose::from_row_slice(&rows[k + 1])) / 2.0;
        assert!((s.pose - mid).norm() < 1e-12);
        let end = r.state(r.duration()).unwrap();
        assert_eq!(end.pose, Pose::from_row_slice(&rows[8792]));
        assert!(r.description().contains("8793 poses"));
        let missing = Recorded::from_cart_file(std::path::Path::new("/no/such/ref_cart.txt"));
        assert!(missing
            .unwrap_err()
            .to_string()
            .contains("/no/such/ref_cart.txt"));
    }
}
