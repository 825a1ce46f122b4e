//! Controller export: the lab's reference files for an exercise on a layout.
//!
//! `ref_cart_<name>.txt` holds the poses `x z θ ψ` (m, rad) and `ref_qinde_<name>.txt` the
//! actuator lengths `q13 q23 q33 q42` (m), one row per control tick, 6 decimals, space-separated:
//! the format of the lab's reference server. The joint rows are the inverse kinematics of the
//! pose rows exactly as written (after rounding), so the two files agree to the last digit.

use pkm_core::error::{Error, Result};
use pkm_core::kinematics::{check_pose, Pose};
use pkm_core::robot::Geometry;
use pkm_core::trajectory::{lab, Recorded, Trajectory};

/// The rows of both files.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerRows {
    /// Poses as written (rounded to 6 decimals).
    pub cart: Vec<[f64; 4]>,
    /// Actuator lengths of those poses (m), before rounding.
    pub qinde: Vec<[f64; 4]>,
    /// Row period (s).
    pub period_s: f64,
}

fn round6(v: f64) -> f64 {
    // Parse the formatted text back so the rows equal what the file holds.
    format!("{v:.6}").parse().unwrap_or(v)
}

/// Sample `traj` at `rate_hz` (t = k/rate, the last row at T when the grid lands on it) and
/// compute both files' rows.
pub fn controller_rows(
    geometry: &Geometry,
    traj: &Trajectory,
    rate_hz: f64,
) -> Result<ControllerRows> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 10_000.0) {
        return Err(Error::input(format!(
            "--rate must be in (0, 10000] Hz, got {rate_hz}"
        )));
    }
    let period = 1.0 / rate_hz;
    let n = (traj.duration() / period + 1e-9).floor() as usize + 1;
    let mut cart = Vec::with_capacity(n);
    let mut qinde = Vec::with_capacity(n);
    for k in 0..n {
        let t = (k as f64 * period).min(traj.duration());
        let p = traj.state(t)?.pose;
        let row = [round6(p[0]), round6(p[1]), round6(p[2]), round6(p[3])];
        let q = check_pose(geometry, &Pose::from(row))
            .map_err(|e| Error::input(format!("t = {t} s: {e}")))?
            .lengths;
        cart.push(row);
        qinde.push(q.into());
    }
    Ok(ControllerRows {
        cart,
        qinde,
        period_s: period,
    })
}

impl ControllerRows {
    /// The exported poses as a recorded exercise (what the controller will replay).
    pub fn as_recorded(&self, name: &str) -> Result<Recorded> {
        let poses = self.cart.iter().map(|r| Pose::from(*r)).collect();
        Recorded::from_poses(name, self.period_s, poses)
    }

    /// Write `ref_cart_<name>.txt` and `ref_qinde_<name>.txt` into `dir`; returns both paths.
    pub fn write(&self, dir: &std::path::Path, name: &str) -> Result<[std::path::PathBuf; 2]> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Io(format!("{}: cannot create: {e}", dir.display())))?;
        let cart = dir.join(format!("ref_cart_{name}.txt"));
        let qinde = dir.join(format!("ref_qinde_{name}.txt"));
        for (path, rows) in [(&cart, &self.cart), (&qinde, &self.qinde)] {
            let mut text = Vec::new();
            lab::write_rows(&mut text, rows).expect("writing to memory cannot fail");
            std::fs::write(path, text)
                .map_err(|e| Error::Io(format!("{}: cannot write: {e}", path.display())))?;
        }
        Ok([cart, qinde])
    }
}

/// A file-name-safe version of an exercise name.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
