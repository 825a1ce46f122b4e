//! Where det Φx changes sign, located and proven: a bracket `[a, b]` at whose ends interval
//! arithmetic proves opposite signs of det Φx (so, det being continuous in t, a zero lies
//! inside), narrowed by bisection to the certificate's failure resolution.

use crate::error::Result;
use crate::interval::Interval;
use crate::linalg::det4;
use crate::model::Model;
use crate::robot::Geometry;
use crate::scalar::{Scalar, Sign};
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};

/// A crossing of det Φx = 0 (a Type-II singularity) of the nominal layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DetCrossing {
    /// An interval (s) that holds the zero: proven when `proven`.
    pub t: [f64; 2],
    /// The sign of det Φx before it (−1 or 1).
    pub sign_before: i8,
    /// And after it.
    pub sign_after: i8,
    /// True when interval arithmetic proves the signs at both ends (a zero inside, by
    /// continuity); false when the enclosures near the zero could not tell, and the interval is
    /// the sampled bracket.
    pub proven: bool,
}

/// The enclosure of the nominal layout's det Φx at instant `t`.
fn det_at(model: &Model, traj: &Trajectory, t: f64) -> Result<Interval> {
    let g = model.geometry().to_array().map(Interval::point);
    let m = Model::derived(model.shared_robot().clone(), Geometry::from_array(g));
    let state = traj.state_at(Interval::point(t))?;
    Ok(det4(&m.kinematics(&state.pose).jacobian))
}

fn sign_of(d: &Interval) -> Option<i8> {
    match d.sign() {
        Sign::Positive => Some(1),
        Sign::Negative => Some(-1),
        _ => None,
    }
}

/// An upper bound of the singularity constraint (20) at instant `t` of the nominal layout, by
/// interval arithmetic (negative: proven violated there).
pub(crate) fn singularity_bound(
    model: &Model,
    traj: &Trajectory,
    limits: &crate::feasibility::Limits,
    t: f64,
    det_ref: f64,
) -> Result<f64> {
    let det = det_at(model, traj, t)?;
    let p = crate::feasibility::PointValues {
        det,
        lengths: nalgebra::Vector4::zeros(),
        cos_joint_angles: [Interval::point(1.0); 4],
        ots_angle: None,
        forces: None,
        worst_forces: None,
    };
    Ok(crate::feasibility::Constraint::Singularity
        .value(limits, &p, Interval::point(det_ref))
        .hi())
}

/// The sign changes of det Φx between consecutive `times` (from the sampled dets `dets`), each
/// narrowed to `resolution` (s) with proven signs at its ends where the enclosures allow.
pub fn locate(
    model: &Model,
    traj: &Trajectory,
    times: &[f64],
    dets: &[f64],
    resolution: f64,
) -> Result<Vec<DetCrossing>> {
    let mut out = Vec::new();
    // The last sample with a non-zero det: a sign change may pass through samples where det Φx
    // is exactly 0 (a pose on the singularity, t = 10 s of CF0 on Tr7), which bracket it then.
    let mut previous: Option<usize> = None;
    for k in 0..times.len().min(dets.len()) {
        if dets[k] == 0.0 || dets[k].is_nan() {
            continue;
        }
        let Some(p) = previous.replace(k) else {
            continue;
        };
        let (da, db) = (dets[p], dets[k]);
        if da.signum() == db.signum() {
            continue;
        }
        // A sample on the zero itself (xm = 0 exactly, say) has no provable sign: step outward
        // over a few samples until both ends have one.
        let (mut i, mut j) = (p, k);
        let mut sa = sign_of(&det_at(model, traj, times[i])?);
        while sa.is_none() && i > 0 && p - i < 4 {
            i -= 1;
            sa = sign_of(&det_at(model, traj, times[i])?);
        }
        let mut sb = sign_of(&det_at(model, traj, times[j])?);
        while sb.is_none() && j + 1 < times.len() && j - k < 4 {
            j += 1;
            sb = sign_of(&det_at(model, traj, times[j])?);
        }
        let (mut a, mut b) = (times[i], times[j]);
        let proven = matches!((sa, sb), (Some(x), Some(y)) if x != y);
        if !proven {
            (a, b) = (times[p], times[k]);
        }
        if proven {
            let sa = sa.unwrap_or(1);
            while b - a > resolution {
                let c = 0.5 * (a + b);
                match sign_of(&det_at(model, traj, c)?) {
                    Some(s) if s == sa => a = c,
                    Some(_) => b = c,
                    None => {
                        // The midpoint sits (numerically) on the zero: prove the signs just
                        // either side of it, and keep the bracket between them.
                        let h = 0.5 * resolution;
                        if sign_of(&det_at(model, traj, c - h)?) == Some(sa) {
                            a = a.max(c - h);
                        }
                        if sign_of(&det_at(model, traj, c + h)?) == Some(-sa) {
                            b = b.min(c + h);
                        }
                        break;
                    }
                }
            }
        }
        out.push(DetCrossing {
            t: [a, b],
            sign_before: da.signum() as i8,
            sign_after: db.signum() as i8,
            proven,
        });
    }
    Ok(out)
}
