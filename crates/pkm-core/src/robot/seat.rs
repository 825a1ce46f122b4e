//! The seat: where the patient's hip may be placed and how the thigh may be held — the one
//! thing a clinician can change in minutes, so the one a prescription may leave to pkm
//! (`seat = auto`).
//!
//! A seat range bounds the hip centre's height `hz` (and, when the seat slides, its fore-aft
//! position `hx`) in the robot's fixed frame, and the angle at which the thigh is held (hip
//! flexion, 90° = thigh horizontal) for the exercises that hold it. Without a range the seat is
//! taken to move [`DEFAULT_SEAT_TRAVEL_M`] up and down from the patient file's hip and the thigh
//! support [`DEFAULT_THIGH_TRAVEL_DEG`] either way from the prescription's hip angle: pkm's
//! assumption of a clinic chair's travel, not a measurement of the lab's; a patient or robot file
//! states its seat's own range as `[seat]`.

use crate::error::{RequestError, Result};
use serde::{Deserialize, Serialize};

/// The seat's height travel either way from the patient's hip when no range is given (m).
pub const DEFAULT_SEAT_TRAVEL_M: f64 = 0.15;
/// The thigh support's travel either way from the prescription's hip angle when no range is
/// given (degrees).
pub const DEFAULT_THIGH_TRAVEL_DEG: f64 = 20.0;
/// The grid on which the seat is searched: hip height and fore-aft position (m).
pub const SEAT_STEP_M: f64 = 0.02;
/// The grid on which the thigh's angle is searched (degrees).
pub const THIGH_STEP_DEG: f64 = 5.0;
/// The most seat positions one search tries (each is a check, or a search of the holes); a
/// larger range is refused before any is made.
pub const MAX_SEAT_POSITIONS: usize = 2000;
/// The thigh angles a seat may hold (hip flexion, degrees): a range below is typed in radians.
pub const THIGH_RANGE_DEG: (f64, f64) = (20.0, 160.0);

/// The most points [`grid`] gives on `range` with `step` (the ends, and the grid between).
fn grid_len(range: [f64; 2], step: f64) -> f64 {
    ((range[1] - range[0]) / step).floor() + 2.0
}

/// Where the seat can put the hip (fixed frame, m) and the thigh (hip flexion, degrees).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SeatRange {
    /// The hip centre's height hz, lowest and highest (m, fixed frame).
    pub hip_z_m: [f64; 2],
    /// The hip centre's fore-aft position hx, when the seat slides (m, fixed frame); else the
    /// patient's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hip_x_m: Option<[f64; 2]>,
    /// The angle the thigh may be held at (hip flexion, degrees; 90 = horizontal), for the
    /// exercises that hold the thigh; default the prescription's ± 20°. A heel slide's hip
    /// follows the foot and is never searched.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hip_deg: Option<[f64; 2]>,
}

/// One seat position tried: the hip centre and, where searched, the thigh's angle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SeatPosition {
    /// The hip centre (hx, hz) in the fixed frame (m).
    pub hip_m: [f64; 2],
    /// The thigh's held angle (hip flexion, degrees), when the seat sets it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hip_deg: Option<f64>,
}

fn interval(field: String, v: [f64; 2], lo: f64, hi: f64, unit: &str) -> Result<()> {
    if !(v[0].is_finite() && v[1].is_finite() && v[0] <= v[1] && v[0] >= lo && v[1] <= hi) {
        return Err(RequestError::new(
            field,
            format!(
                "[{}, {}]",
                crate::text::number(v[0]),
                crate::text::number(v[1])
            ),
            format!("must be [lowest, highest] within [{lo}, {hi}] {unit}"),
        )
        .into());
    }
    Ok(())
}

/// The points of `[lo, hi]` on a grid of `step` that contains `centre` (the patient's own
/// position is always tried), the ends included.
fn grid(range: [f64; 2], centre: f64, step: f64) -> Vec<f64> {
    let mut v = vec![range[0]];
    let first = centre - ((centre - range[0]) / step).floor() * step;
    let mut k = 0.0;
    loop {
        let x = first + k * step;
        if x > range[1] + 1e-12 {
            break;
        }
        if x > range[0] + 1e-9 && x < range[1] - 1e-9 {
            v.push(x);
        }
        k += 1.0;
    }
    if range[1] > range[0] {
        v.push(range[1]);
    }
    v.iter().map(|x| (x * 1e9).round() / 1e9).collect()
}

impl SeatRange {
    /// The default range around a patient's hip and a prescription's hip angle.
    pub fn around(hip_m: [f64; 2], hip_deg: Option<f64>) -> SeatRange {
        // Rounded to 1e-9, so the range written shows its numbers, not their last bits.
        let round = |x: f64| (x * 1e9).round() / 1e9;
        SeatRange {
            hip_z_m: [
                round(hip_m[1] - DEFAULT_SEAT_TRAVEL_M),
                round(hip_m[1] + DEFAULT_SEAT_TRAVEL_M),
            ],
            hip_x_m: None,
            hip_deg: hip_deg.map(|h| {
                [
                    round(h - DEFAULT_THIGH_TRAVEL_DEG),
                    round(h + DEFAULT_THIGH_TRAVEL_DEG),
                ]
            }),
        }
    }

    /// Check every bound; a fault names its field under `at` (`seat` in a patient or robot
    /// file, `seat.range` in a request).
    pub fn validate(&self, at: &str) -> Result<()> {
        interval(format!("{at}.hip_z_m"), self.hip_z_m, -3.0, 3.0, "m")?;
        if let Some(x) = self.hip_x_m {
            interval(format!("{at}.hip_x_m"), x, -3.0, 3.0, "m")?;
        }
        if let Some(h) = self.hip_deg {
            let (lo, hi) = THIGH_RANGE_DEG;
            interval(
                format!("{at}.hip_deg"),
                h,
                lo,
                hi,
                "degrees (90 = thigh horizontal; \
                      a range below 20 was typed in radians?)",
            )?;
        }
        // Counted from the bounds, before a position is made.
        let x = self.hip_x_m.map_or(1.0, |r| grid_len(r, SEAT_STEP_M));
        let h = grid_len(
            self.hip_deg
                .unwrap_or([0.0, 2.0 * DEFAULT_THIGH_TRAVEL_DEG]),
            THIGH_STEP_DEG,
        );
        let n = grid_len(self.hip_z_m, SEAT_STEP_M) * x * h;
        if n > MAX_SEAT_POSITIONS as f64 {
            return Err(RequestError::new(
                at,
                "",
                format!(
                    "would try up to {} seat positions (hip heights every {} m, fore-aft every {} \
                     m, thigh angles every {}°), more than the {MAX_SEAT_POSITIONS} allowed: \
                     narrow the range",
                    n as u64, SEAT_STEP_M, SEAT_STEP_M, THIGH_STEP_DEG
                ),
            )
            .into());
        }
        Ok(())
    }

    /// Check every bound of a file's `[seat]` table (the fault names `seat.…`, as the file's key).
    pub fn validate_in_file(&self) -> Result<()> {
        self.validate("seat").map_err(|e| match e {
            crate::error::Error::Request(r) => crate::error::Error::Input(r.message_as(&r.field)),
            e => e,
        })
    }

    /// The seat positions to try, on the grids of [`SEAT_STEP_M`] and [`THIGH_STEP_DEG`]
    /// through the patient's own hip and `hip_deg` (the thigh's angle is searched only when
    /// `hip_deg` is given, i.e. the exercise holds the thigh and its prescription leaves the
    /// angle to the seat). The patient's own position comes first when it is in the range.
    pub fn positions(&self, patient_hip: [f64; 2], hip_deg: Option<f64>) -> Vec<SeatPosition> {
        let zs = grid(self.hip_z_m, patient_hip[1], SEAT_STEP_M);
        let xs = match self.hip_x_m {
            Some(r) => grid(r, patient_hip[0], SEAT_STEP_M),
            None => vec![patient_hip[0]],
        };
        let hips: Vec<Option<f64>> = match (hip_deg, self.hip_deg) {
            (Some(h), Some(r)) => grid(r, h, THIGH_STEP_DEG).into_iter().map(Some).collect(),
            (Some(h), None) => {
                let r = [h - DEFAULT_THIGH_TRAVEL_DEG, h + DEFAULT_THIGH_TRAVEL_DEG];
                grid(r, h, THIGH_STEP_DEG).into_iter().map(Some).collect()
            }
            (None, _) => vec![None],
        };
        let own = |p: &SeatPosition| {
            (p.hip_m[0] - patient_hip[0]).abs() < 1e-9
                && (p.hip_m[1] - patient_hip[1]).abs() < 1e-9
                && p.hip_deg
                    .zip(hip_deg)
                    .is_none_or(|(a, b)| (a - b).abs() < 1e-9)
        };
        let mut out: Vec<SeatPosition> = xs
            .iter()
            .flat_map(|&x| {
                zs.iter().flat_map({
                    let hips = &hips;
                    move |&z| {
                        hips.iter().map(move |&h| SeatPosition {
                            hip_m: [x, z],
                            hip_deg: h,
                        })
                    }
                })
            })
            .collect();
        // The patient's own seat first: a search that may stop at the first seat that runs
        // moves the patient only when it must.
        if let Some(i) = out.iter().position(own) {
            let p = out.remove(i);
            out.insert(0, p);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_holds_the_ends_and_the_patients_own_seat() {
        let g = grid([1.30, 1.60], 1.466, 0.02);
        assert_eq!(g.first(), Some(&1.30));
        assert_eq!(g.last(), Some(&1.60));
        assert!(g.iter().any(|z| (z - 1.466).abs() < 1e-9));
        assert!(g
            .windows(2)
            .all(|w| w[1] > w[0] && w[1] - w[0] <= 0.02 + 1e-9));
        // 1.306, 1.326, …, 1.586 and the two ends.
        assert_eq!(g.len(), 17);
        assert_eq!(grid([1.0, 1.0], 1.0, 0.02), vec![1.0]);
    }

    #[test]
    fn positions_start_at_the_patient_and_cover_the_range() {
        let r = SeatRange::around([0.43, 1.466], Some(90.0));
        assert_eq!(r.hip_z_m, [1.316, 1.616]);
        assert_eq!(r.hip_deg, Some([70.0, 110.0]));
        let p = r.positions([0.43, 1.466], Some(90.0));
        assert_eq!(p[0].hip_m, [0.43, 1.466]);
        assert_eq!(p[0].hip_deg, Some(90.0));
        // 17 heights (the ends 1.316 and 1.616, and 1.326 … 1.606 by 0.02 through 1.466) × 9
        // thigh angles (70 … 110 by 5).
        assert_eq!(p.len(), 17 * 9);
        assert!(p.iter().all(|s| s.hip_m[0] == 0.43));
        // A heel slide's hip follows: heights only.
        assert_eq!(r.positions([0.43, 1.466], None).len(), 17);
    }

    #[test]
    fn bad_ranges_name_the_field() {
        let mut r = SeatRange::around([0.43, 1.466], None);
        r.hip_z_m = [1.6, 1.3];
        let field = |r: &SeatRange| match r.validate("seat.range").unwrap_err() {
            crate::error::Error::Request(e) => e.field,
            e => panic!("{e}"),
        };
        assert_eq!(field(&r), "seat.range.hip_z_m");
        r.hip_z_m = [1.3, 1.6];
        r.hip_deg = Some([f64::NAN, 90.0]);
        assert_eq!(field(&r), "seat.range.hip_deg");
        // Radians typed for degrees, and a range too large to search, are refused unmade.
        r.hip_deg = Some([1.4, 1.6]);
        assert_eq!(field(&r), "seat.range.hip_deg");
        r.hip_deg = None;
        r.hip_z_m = [-3.0, 3.0];
        r.hip_x_m = Some([-3.0, 3.0]);
        assert_eq!(field(&r), "seat.range");
        r.hip_x_m = None;
        r.hip_z_m = [1.0, 1.6];
        assert!(
            r.validate("seat.range").is_ok(),
            "32 heights × 10 angles is searched"
        );
    }
}
