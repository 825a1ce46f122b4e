//! FK tracking: feed the IK lengths of a trajectory to forward kinematics with continuation, as
//! the robot's controller would, and find where the tracked pose leaves the reference (an
//! assembly-mode change: the paper's Figure 8).

use crate::error::{Error, Result};
use crate::kinematics::{check_pose, fk, Pose};
use crate::robot::Geometry;
use crate::trajectory::Samples;
use serde::Serialize;

/// Tracking settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOptions {
    /// The tracked pose has left the reference when any coordinate differs by more than this
    /// (m or rad).
    pub tolerance: f64,
    /// Predict each Newton start by linear extrapolation of the two previous poses; otherwise
    /// start from the previous pose, as the paper's Newton-Raphson does.
    pub extrapolate: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            tolerance: 1e-4,
            extrapolate: false,
        }
    }
}

/// Where and how the tracked pose left the reference.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Departure {
    /// First sample time off the reference (s).
    pub t: f64,
    /// The reference pose there.
    pub reference_pose: [f64; 4],
    /// The tracked (forward-kinematics) pose there.
    pub tracked_pose: [f64; 4],
}

/// The tracking result.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrackReport {
    /// True when the tracked pose stays on the reference throughout.
    pub follows_reference: bool,
    /// The first departure from the reference.
    pub departure: Option<Departure>,
    /// Times (s) where det Φx of the tracked pose changes sign between samples: the tracked
    /// platform crossed a Type-II singularity.
    pub det_sign_changes: Vec<f64>,
    /// Time (s) where Newton could no longer converge from the previous pose, if it happened.
    pub lost_at: Option<f64>,
    /// Largest deviation from the reference over the tracked samples (m or rad).
    pub max_deviation: f64,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Reference poses.
    pub reference: Vec<[f64; 4]>,
    /// Tracked poses (up to `lost_at`).
    pub tracked: Vec<[f64; 4]>,
}

/// Track `samples` with forward kinematics, starting from the reference's first pose.
pub fn track(geometry: &Geometry, samples: &Samples, opts: &TrackOptions) -> Result<TrackReport> {
    if samples.is_empty() {
        return Err(Error::input("nothing to track: no samples"));
    }
    let fk_opts = fk::FkOptions::default();
    let mut tracked: Vec<Pose> = Vec::with_capacity(samples.len());
    let mut dets: Vec<f64> = Vec::with_capacity(samples.len());
    let mut lost_at = None;
    for (k, (t, s)) in samples.times.iter().zip(&samples.states).enumerate() {
        let q = check_pose(geometry, &s.pose)
            .map_err(|e| Error::input(format!("t = {t} s: {e}")))?
            .lengths;
        let guess = match tracked.len() {
            0 => s.pose,
            1 => tracked[0],
            n if opts.extrapolate => 2.0 * tracked[n - 1] - tracked[n - 2],
            n => tracked[n - 1],
        };
        let solved = fk::solve(geometry, &q, &guess, &fk_opts).or_else(|e| match tracked.last() {
            Some(prev) if k > 0 && opts.extrapolate => fk::solve(geometry, &q, prev, &fk_opts),
            _ => Err(e),
        });
        match solved {
            Ok(sol) => {
                tracked.push(sol.pose);
                dets.push(sol.det);
            }
            Err(_) => {
                lost_at = Some(*t);
                break;
            }
        }
    }
    let mut departure = None;
    let mut max_deviation: f64 = 0.0;
    for (k, x) in tracked.iter().enumerate() {
        let r = samples.states[k].pose;
        let dev = (x - r).amax();
        max_deviation = max_deviation.max(dev);
        if departure.is_none() && dev > opts.tolerance {
            departure = Some(Departure {
                t: samples.times[k],
                reference_pose: r.into(),
                tracked_pose: (*x).into(),
            });
        }
    }
    let det_sign_changes = dets
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0].signum() != w[1].signum())
        .map(|(k, _)| samples.times[k + 1])
        .collect();
    Ok(TrackReport {
        follows_reference: departure.is_none() && lost_at.is_none(),
        departure,
        det_sign_changes,
        lost_at,
        max_deviation,
        times: samples.times.clone(),
        reference: samples.states.iter().map(|s| s.pose.into()).collect(),
        tracked: tracked.iter().map(|x| (*x).into()).collect(),
    })
}
