//! The leg along any exercise: knee and hip angles and how well the patient file fits it.

use super::patient::Patient;
use crate::error::Result;
use crate::trajectory::{sampling, Range, Trajectory};
use serde::{Deserialize, Serialize};

/// A pose is reachable by the leg when |K − H| − Lf is within this (m): strap play and soft
/// tissue; a generated exercise keeps it to rounding.
pub const REACH_TOLERANCE_M: f64 = 0.005;

/// The leg's angles along an exercise (`pkm exercise inspect`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Inspection {
    /// The exercise.
    pub exercise: String,
    /// The patient's name, when the file gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub patient: Option<String>,
    /// Samples read (every row of a recording; a 10 ms grid of an analytic path).
    pub samples: usize,
    /// Knee flexion over the samples (°).
    pub knee_deg: Range,
    /// Hip flexion over the samples (°).
    pub hip_deg: Range,
    /// Tibial rotation over the samples (°, internal positive).
    pub tibial_rotation_deg: Range,
    /// The largest | |K − H| − Lf | (m).
    pub max_abs_thigh_residual_m: f64,
    /// Root mean square of |K − H| − Lf (m).
    pub rms_thigh_residual_m: f64,
    /// [`REACH_TOLERANCE_M`].
    pub reach_tolerance_m: f64,
    /// Samples whose residual exceeds the tolerance: poses the leg cannot take.
    pub unreachable_samples: usize,
    /// The first such sample's time (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_unreachable_t: Option<f64>,
    /// True when every sample is within the tolerance.
    pub reachable: bool,
    /// The series, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<InspectionSeries>,
}

/// The leg's angles at each sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct InspectionSeries {
    /// Times (s).
    pub t: Vec<f64>,
    /// Knee flexion (°).
    pub knee_deg: Vec<f64>,
    /// Hip flexion (°).
    pub hip_deg: Vec<f64>,
    /// Tibial rotation (°, internal positive).
    pub tibial_rotation_deg: Vec<f64>,
    /// |K − H| − Lf (m).
    pub thigh_residual_m: Vec<f64>,
}

/// The leg of `patient` along `traj`, sampled at its rows (a recording) or every 10 ms.
pub fn inspect(traj: &Trajectory, patient: &Patient, with_series: bool) -> Result<Inspection> {
    let times: Vec<f64> = match traj {
        Trajectory::Recorded(r) => r.times().to_vec(),
        Trajectory::Analytic(_) => sampling::dense(traj, sampling::DENSE_STEP_S)?.times,
    };
    let mut s = InspectionSeries {
        t: Vec::with_capacity(times.len()),
        knee_deg: Vec::with_capacity(times.len()),
        hip_deg: Vec::with_capacity(times.len()),
        tibial_rotation_deg: Vec::with_capacity(times.len()),
        thigh_residual_m: Vec::with_capacity(times.len()),
    };
    for &t in &times {
        let leg = patient.measure(&traj.state(t)?.pose);
        s.t.push(t);
        s.knee_deg.push(leg.knee_flexion.to_degrees());
        s.hip_deg.push(leg.hip_flexion.to_degrees());
        s.tibial_rotation_deg.push(leg.tibial_rotation.to_degrees());
        s.thigh_residual_m.push(leg.thigh_residual_m);
    }
    let n = s.t.len();
    let beyond: Vec<usize> = (0..n)
        .filter(|&k| s.thigh_residual_m[k].abs() > REACH_TOLERANCE_M)
        .collect();
    let rms = (s.thigh_residual_m.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt();
    Ok(Inspection {
        exercise: traj.name().to_string(),
        patient: patient.name.clone(),
        samples: n,
        knee_deg: Range::of(s.knee_deg.iter().copied()),
        hip_deg: Range::of(s.hip_deg.iter().copied()),
        tibial_rotation_deg: Range::of(s.tibial_rotation_deg.iter().copied()),
        max_abs_thigh_residual_m: s.thigh_residual_m.iter().fold(0.0, |m, r| m.max(r.abs())),
        rms_thigh_residual_m: rms,
        reach_tolerance_m: REACH_TOLERANCE_M,
        unreachable_samples: beyond.len(),
        first_unreachable_t: beyond.first().map(|&k| s.t[k]),
        reachable: beyond.is_empty(),
        series: with_series.then_some(s),
    })
}

#[cfg(test)]
mod tests {
    use super::super::{generate, Kind, Prescription};
    use super::*;

    #[test]
    fn inspecting_a_generated_exercise_returns_its_angles() {
        let mut p = Prescription::new(Kind::Targets);
        p.angles_deg = Some(vec![70.0, 80.0]);
        p.speed_deg_s = Some(10.0);
        let patient = Patient::example();
        let ex = generate(&p, &patient).unwrap();
        let i = inspect(&ex.trajectory().unwrap(), &patient, true).unwrap();
        assert!(i.reachable && i.max_abs_thigh_residual_m < 1e-9, "{i:?}");
        assert!((i.knee_deg.min - 70.0).abs() < 1e-9 && (i.knee_deg.max - 90.0).abs() < 1e-9);
        assert!((i.hip_deg.min - 90.0).abs() < 1e-9 && (i.hip_deg.max - 90.0).abs() < 1e-9);
        let series = i.series.unwrap();
        assert_eq!(series.knee_deg.len(), ex.samples.knee_deg.len());
        for (a, b) in series.knee_deg.iter().zip(&ex.samples.knee_deg) {
            assert!((a - b).abs() < 1e-9);
        }
    }

    #[test]
    fn a_pose_the_leg_cannot_take_is_reported_not_nan() {
        let patient = Patient::example();
        let tr1 = crate::trajectory::builtin("tr1").unwrap();
        let i = inspect(&tr1, &patient, false).unwrap();
        assert!(i.max_abs_thigh_residual_m.is_finite() && i.knee_deg.max.is_finite());
        assert!(!i.reachable && i.unreachable_samples > 0, "{i:?}");
        assert_eq!(i.first_unreachable_t, Some(0.0));
    }
}
