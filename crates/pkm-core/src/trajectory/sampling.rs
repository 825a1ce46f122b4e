//! Sampling a trajectory: the paper's via points and dense grids.

use super::{MotionState, Pose, Trajectory};
use crate::error::{Error, Result};

/// Default step of a dense grid (s): the lab controller's 100 Hz.
pub const DENSE_STEP_S: f64 = 0.01;

/// Largest number of samples a grid may hold (guards against a tiny step on a long exercise):
/// a million samples is 2.8 hours at the controller's 100 Hz and about 0.5 GB of evaluations.
pub const MAX_SAMPLES: usize = 1_000_000;

static SAMPLE_LIMIT: std::sync::atomic::AtomicUsize =
    std::sync::atomic::AtomicUsize::new(MAX_SAMPLES);

/// The most samples one grid (or one export) may hold in this process: [`MAX_SAMPLES`], unless
/// lowered with [`limit_samples`].
pub fn sample_limit() -> usize {
    SAMPLE_LIMIT.load(std::sync::atomic::Ordering::Relaxed)
}

/// Lower the samples one grid may hold (a server bounding each request's memory: 300,000
/// samples of a check keep it under about 0.4 GB); never above [`MAX_SAMPLES`].
pub fn limit_samples(n: usize) {
    SAMPLE_LIMIT.store(
        n.clamp(2, MAX_SAMPLES),
        std::sync::atomic::Ordering::Relaxed,
    );
}

/// Two grid times closer than this (s) count as the same.
const SAME_TIME_S: f64 = 1e-9;

/// States of a trajectory at increasing times.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Samples {
    /// Sample times (s), increasing.
    pub times: Vec<f64>,
    /// The state at each time.
    pub states: Vec<MotionState>,
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The poses, (m, m, rad, rad).
    pub fn poses(&self) -> Vec<Pose> {
        self.states.iter().map(|s| s.pose).collect()
    }

    /// The samples with `t0 ≤ t ≤ t1` (s), kept as they are.
    pub fn window(&self, t0: f64, t1: f64) -> Samples {
        let (times, states) = self
            .times
            .iter()
            .zip(&self.states)
            .filter(|(t, _)| **t >= t0 && **t <= t1)
            .map(|(t, s)| (*t, *s))
            .unzip();
        Samples { times, states }
    }
}

/// The dense grid a whole exercise is checked on: a step, or a number of instants evenly in
/// time (both ends included).
#[derive(
    Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum DenseGrid {
    /// Every `dt` seconds from 0, ending exactly at the exercise's end.
    Step(f64),
    /// This many instants evenly in time, both ends included (at least 2).
    Count(usize),
}

impl Default for DenseGrid {
    fn default() -> Self {
        DenseGrid::Step(DENSE_STEP_S)
    }
}

impl DenseGrid {
    /// The samples of the whole exercise on this grid. A step longer than the exercise is
    /// refused: it would check the two ends only.
    pub fn sample(&self, traj: &Trajectory) -> Result<Samples> {
        let t_end = traj.duration();
        match *self {
            DenseGrid::Step(dt) => {
                if dt > t_end {
                    return Err(Error::input(format!(
                        "{}: a step of {dt} s is longer than the exercise's {t_end} s (it would \
                         check the two ends only)",
                        traj.name()
                    )));
                }
                dense(traj, dt)
            }
            DenseGrid::Count(n) => {
                if n < 2 {
                    return Err(Error::input(format!(
                        "{}: a grid needs at least 2 samples, got {n}",
                        traj.name()
                    )));
                }
                evenly(traj, 0.0, t_end, n)
            }
        }
    }
}

/// `n ≥ 2` instants evenly in time over `[t0, t1]` (s), both ends included.
pub fn evenly(traj: &Trajectory, t0: f64, t1: f64, n: usize) -> Result<Samples> {
    let times: Vec<f64> = (0..n)
        .map(|k| t0 + (t1 - t0) * k as f64 / (n.max(2) - 1) as f64)
        .collect();
    sample_at(traj, &times)
}

/// States at the given times (s), each within `[0, T]`; at most [`sample_limit`].
pub fn sample_at(traj: &Trajectory, times: &[f64]) -> Result<Samples> {
    let limit = sample_limit();
    if times.len() > limit {
        return Err(Error::input(format!(
            "{}: {} samples is more than the limit of {limit}",
            traj.name(),
            times.len()
        )));
    }
    let states = times
        .iter()
        .map(|&t| traj.state(t))
        .collect::<Result<Vec<_>>>()?;
    Ok(Samples {
        times: times.to_vec(),
        states,
    })
}

/// The paper's `p` via points `t_k = k·T/(p−1)`, `k = 0..p−1` (both ends included, the last one
/// exactly `T`); `p < 2` is an error.
pub fn via_points(traj: &Trajectory, p: usize) -> Result<Samples> {
    if p < 2 {
        return Err(Error::input(format!(
            "{}: the number of via points must be at least 2, got {p}",
            traj.name()
        )));
    }
    if p > MAX_SAMPLES {
        return Err(Error::input(format!(
            "{}: {p} via points is more than the limit of {MAX_SAMPLES}",
            traj.name()
        )));
    }
    let t_end = traj.duration();
    let last = (p - 1) as f64;
    let times: Vec<f64> = (0..p)
        .map(|k| {
            if k == p - 1 {
                t_end
            } else {
                k as f64 * t_end / last
            }
        })
        .collect();
    sample_at(traj, &times)
}

/// A dense grid over the whole exercise: `t = 0, dt, 2·dt, …`, always ending exactly at `T`
/// (no duplicate when the grid lands on `T` within 1e-9 s). `dt` (s) must be positive and
/// finite; see [`DENSE_STEP_S`].
pub fn dense(traj: &Trajectory, dt: f64) -> Result<Samples> {
    dense_window(traj, dt, 0.0, traj.duration())
}

/// A dense grid over the window `[t0, t1] ⊆ [0, T]` (s): `t = t0, t0 + dt, …`, always ending
/// exactly at `t1` (no duplicate when the grid lands on `t1` within 1e-9 s).
pub fn dense_window(traj: &Trajectory, dt: f64, t0: f64, t1: f64) -> Result<Samples> {
    let name = traj.name();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::input(format!(
            "{name}: the sampling step must be a positive finite number of seconds, got {dt}"
        )));
    }
    let t_end = traj.duration();
    if !(t0.is_finite() && t1.is_finite() && 0.0 <= t0 && t0 <= t1 && t1 <= t_end) {
        return Err(Error::input(format!(
            "{name}: the time window [{t0}, {t1}] s must satisfy 0 ≤ t0 ≤ t1 ≤ {t_end} s"
        )));
    }
    let steps = ((t1 - t0) / dt).ceil();
    let limit = sample_limit();
    if steps.is_nan() || steps >= (limit - 1) as f64 {
        return Err(Error::input(format!(
            "{name}: a step of {dt} s over [{t0}, {t1}] s gives more than {limit} samples"
        )));
    }
    let mut times = Vec::with_capacity(steps as usize + 2);
    let mut k = 0usize;
    loop {
        let t = t0 + k as f64 * dt;
        if t >= t1 - SAME_TIME_S {
            break;
        }
        times.push(t);
        k += 1;
    }
    times.push(t1);
    sample_at(traj, &times)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::builtin;

    #[test]
    fn a_dense_grid_by_count_is_the_step_grid_with_as_many_instants() {
        let t = builtin("tr1").unwrap();
        let by_step = DenseGrid::Step(0.01).sample(&t).unwrap();
        let by_count = DenseGrid::Count(1001).sample(&t).unwrap();
        assert_eq!(by_step.len(), 1001);
        assert_eq!(by_count.len(), 1001);
        for (a, b) in by_step.times.iter().zip(&by_count.times) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        assert_eq!(DenseGrid::default(), DenseGrid::Step(DENSE_STEP_S));
        // A step past the exercise would check its two ends only; one instant is no grid.
        let long = DenseGrid::Step(10.5).sample(&t).unwrap_err().to_string();
        assert!(long.contains("longer than the exercise's 10 s"), "{long}");
        let one = DenseGrid::Count(1).sample(&t).unwrap_err().to_string();
        assert!(one.contains("at least 2 samples"), "{one}");
    }

    #[test]
    fn via_points_of_a_20_s_exercise() {
        let t = builtin("tr7").unwrap();
        let s = via_points(&t, 11).unwrap();
        assert_eq!(s.len(), 11);
        for (k, time) in s.times.iter().enumerate() {
            assert!((time - 2.0 * k as f64).abs() < 1e-12, "{time}");
        }
        assert_eq!(*s.times.last().unwrap(), 20.0);
        assert_eq!(s.states[5], t.state(10.0).unwrap());
        assert!((s.states[5].pose[1] - 0.8).abs() < 1e-12);
        assert!(via_points(&t, 1)
            .unwrap_err()
            .to_string()
            .contains("at least 2"));
        assert!(via_points(&t, 0).is_err());
        assert_eq!(via_points(&t, 2).unwrap().times, vec![0.0, 20.0]);
        // Tr5's duration is not a round number: the last via point is still exactly T.
        let tr5 = builtin("tr5").unwrap();
        let s = via_points(&tr5, 11).unwrap();
        assert_eq!(*s.times.last().unwrap(), tr5.duration());
    }

    #[test]
    fn dense_grids() {
        let t = builtin("tr7").unwrap();
        let s = dense(&t, DENSE_STEP_S).unwrap();
        assert_eq!(s.len(), 2001);
        assert_eq!(s.times[0], 0.0);
        assert_eq!(*s.times.last().unwrap(), 20.0);
        assert!((s.times[1000] - 10.0).abs() < 1e-12);
        assert!(s.times.windows(2).all(|w| w[1] > w[0]));
        // Off-grid end: 0, 0.03, …, 19.98, then 20.
        let s = dense(&t, 0.03).unwrap();
        assert_eq!(s.len(), 668);
        assert!((s.times[666] - 19.98).abs() < 1e-12);
        assert_eq!(s.times[667], 20.0);
        // A step longer than the exercise: both ends.
        assert_eq!(dense(&t, 100.0).unwrap().times, vec![0.0, 20.0]);
        // Tr5 (T = 7.0710678… s).
        let tr5 = builtin("tr5").unwrap();
        let s = dense(&tr5, DENSE_STEP_S).unwrap();
        assert_eq!(s.len(), 709);
        assert_eq!(*s.times.last().unwrap(), tr5.duration());
    }

    #[test]
    fn windows() {
        let t = builtin("tr1-experiment").unwrap();
        let s = dense_window(&t, 0.01, 10.0, 20.0).unwrap();
        assert_eq!(s.len(), 1001);
        assert_eq!(s.times[0], 10.0);
        assert_eq!(*s.times.last().unwrap(), 20.0);
        let single = dense_window(&t, 0.01, 12.4, 12.4).unwrap();
        assert_eq!(single.times, vec![12.4]);
        let all = dense(&t, 0.01).unwrap();
        let w = all.window(11.995, 13.005);
        assert_eq!(w.len(), 101);
        assert!(w.times.iter().all(|x| (11.995..=13.005).contains(x)));
        for (a, b, what) in [
            (-1.0, 5.0, "t0"),
            (5.0, 46.0, "t1"),
            (6.0, 5.0, "order"),
            (f64::NAN, 5.0, "nan"),
        ] {
            let e = dense_window(&t, 0.01, a, b).unwrap_err().to_string();
            assert!(e.contains("window"), "{what}: {e}");
        }
    }

    #[test]
    fn bad_steps() {
        let t = builtin("tr1").unwrap();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            let e = dense(&t, dt).unwrap_err().to_string();
            assert!(e.contains("step"), "{e}");
        }
        let e = dense(&t, 1e-12).unwrap_err().to_string();
        assert!(e.contains("samples"), "{e}");
    }
}
