//! The patient's force along an exercise: a wrench per control tick.
//!
//! **Frame, point and sign**: every wrench is the force and moment the **patient applies on the
//! platform**, in **fixed-frame axes** (X forward in the sagittal plane, Z up), with the moment
//! taken about the **platform origin** (the lab's force sensor sits there, its axes parallel to the
//! platform's). It enters the statics as an external load on the platform, exactly as the
//! constant load of `--force` does (that one is given in platform axes).
//!
//! Two file formats, space-separated, no header, one row per pose row (100 Hz for the lab):
//! - the lab's `TrayFuerza*`, `EstaticoFuerzas*`, `ref_Fent_*`, `med_Fent_*`: 4 columns
//!   `Fx Fz My Mz` (N, N, N·m, N·m) — the 2T2R platform takes no Fy and no Mx;
//! - pkm's 6 columns `Fx Fy Fz Mx My Mz` (N, N·m), the same frame and point. Fy and Mx do no work
//!   on the platform's four motions (the structure carries them), so they change no actuator force.

use super::lab;
use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// |F| and |M| components beyond these are refused as implausible for a patient (N, N·m).
pub const MAX_PATIENT_FORCE_N: f64 = 5_000.0;
/// See [`MAX_PATIENT_FORCE_N`].
pub const MAX_PATIENT_MOMENT_N_M: f64 = 1_000.0;

/// What a report says of a force file: where it comes from and its peaks.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ForceFileInfo {
    /// The file.
    pub source: String,
    /// Its rows.
    pub rows: usize,
    /// The largest |F| (N).
    #[serde(rename = "peak_force_N")]
    pub peak_force_n: f64,
    /// The largest |M| (N·m).
    #[serde(rename = "peak_moment_N_m")]
    pub peak_moment_n_m: f64,
    /// Frame, point and sign of the wrenches.
    pub frame: String,
}

/// The frame, point and sign of every force file's wrench.
pub const FORCE_FILE_FRAME: &str =
    "by the patient on the platform, fixed-frame axes, moments about the platform origin";

impl ForceFileInfo {
    /// One phrase for a person.
    pub fn describe(&self) -> String {
        format!(
            "the patient's force from {} ({} rows, up to {:.1} N and {:.2} N·m; {})",
            self.source, self.rows, self.peak_force_n, self.peak_moment_n_m, self.frame
        )
    }
}

/// A wrench per sample: `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m), fixed-frame axes, about the platform
/// origin, applied by the patient on the platform; row k at time `k·dt` unless the exercise's own
/// sample times are used (a recording).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ForceSeries {
    /// Where the rows come from (a file name), for messages and reports.
    pub source: String,
    /// Time between rows (s).
    pub dt_s: f64,
    /// The wrenches `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m).
    pub rows: Vec<[f64; 6]>,
}

impl ForceSeries {
    /// Parse a force file's text (4 lab columns or 6 pkm columns, see the module docs); `source`
    /// names it in messages (with the line and column).
    pub fn from_text(text: &str, source: &str) -> Result<ForceSeries> {
        let rows = match lab::column_count(text) {
            4 => lab::parse_table::<4>(text, source)?
                .into_iter()
                .map(|[fx, fz, my, mz]| [fx, 0.0, fz, 0.0, my, mz])
                .collect(),
            6 => lab::parse_table::<6>(text, source)?,
            0 => return Err(Error::input(format!("{source}: the file holds no rows"))),
            n => {
                return Err(Error::input(format!(
                    "{source}:1: a force file has 4 columns (the lab's Fx Fz My Mz) or 6 (Fx Fy \
                     Fz Mx My Mz), found {n}"
                )))
            }
        };
        let series = ForceSeries {
            source: source.to_string(),
            dt_s: lab::LAB_TICK_S,
            rows,
        };
        series.validate()?;
        Ok(series)
    }

    /// Read a force file (see [`ForceSeries::from_text`]).
    pub fn from_file(file: &std::path::Path) -> Result<ForceSeries> {
        let text = crate::files::read_text(file)?;
        ForceSeries::from_text(&text, &file.display().to_string())
    }

    /// A constant wrench over `rows` samples (for tests and comparisons).
    pub fn constant(source: &str, wrench: [f64; 6], rows: usize, dt_s: f64) -> ForceSeries {
        ForceSeries {
            source: source.into(),
            dt_s,
            rows: vec![wrench; rows],
        }
    }

    /// Check the rows: at least one, finite and plausible, and a positive step; the message
    /// names the source, line and column.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(Error::input(format!(
                "{}: the step between rows must be a positive number of seconds, got {}",
                self.source, self.dt_s
            )));
        }
        if self.rows.is_empty() {
            return Err(Error::input(format!("{}: no rows", self.source)));
        }
        for (k, r) in self.rows.iter().enumerate() {
            for (c, v) in r.iter().enumerate() {
                let (hi, unit) = if c < 3 {
                    (MAX_PATIENT_FORCE_N, "N")
                } else {
                    (MAX_PATIENT_MOMENT_N_M, "N·m")
                };
                if !(v.is_finite() && v.abs() <= hi) {
                    return Err(Error::input(format!(
                        "{}: row {}: {} = {} {unit} is not plausible (finite, at most {hi} {unit})",
                        self.source,
                        k + 1,
                        ["Fx", "Fy", "Fz", "Mx", "My", "Mz"][c],
                        crate::text::number(*v)
                    )));
                }
            }
        }
        Ok(())
    }

    /// What a report says of it.
    pub fn info(&self) -> ForceFileInfo {
        let (f, m) = self.peaks();
        ForceFileInfo {
            source: self.source.clone(),
            rows: self.rows.len(),
            peak_force_n: f,
            peak_moment_n_m: m,
            frame: FORCE_FILE_FRAME.into(),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Always false for a validated series.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The time the rows span at their step (s).
    pub fn duration(&self) -> f64 {
        (self.rows.len() - 1) as f64 * self.dt_s
    }

    /// The largest |F| (N) and |M| (N·m) over the rows.
    pub fn peaks(&self) -> (f64, f64) {
        self.rows.iter().fold((0.0f64, 0.0f64), |(f, m), r| {
            (
                f.max((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt()),
                m.max((r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt()),
            )
        })
    }

    /// The wrench at `t` (s) at the series' own step, interpolated linearly between rows; the row
    /// pair is chosen by `t.value()` (an enclosure of times must lie between two rows). Times
    /// past the last row hold it.
    pub fn at<T: Scalar>(&self, t: T) -> [T; 6] {
        let n = self.rows.len();
        if n == 1 {
            return self.rows[0].map(T::from_f64);
        }
        let u = t.value() / self.dt_s;
        let k = (u.floor().max(0.0) as usize).min(n - 2);
        let f = t / self.dt_s - k as f64;
        let (a, b) = (&self.rows[k], &self.rows[k + 1]);
        if u >= (n - 1) as f64 {
            return b.map(T::from_f64);
        }
        std::array::from_fn(|i| f * (b[i] - a[i]) + a[i])
    }

    /// Row times `k·dt` inside `(0, t_end)` (s): where the interpolation changes piece.
    pub fn interior_times(&self, t_end: f64) -> Vec<f64> {
        (1..self.rows.len())
            .map(|k| k as f64 * self.dt_s)
            .take_while(|t| *t < t_end - 1e-9)
            .collect()
    }

    /// The rows in the lab's 4-column form `Fx Fz My Mz` (what the lab's controller reads).
    pub fn lab_rows(&self) -> Vec<[f64; 4]> {
        self.rows.iter().map(|r| [r[0], r[2], r[4], r[5]]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_formats_and_interpolation() {
        let s = ForceSeries::from_text("10 -20 1 2\n30 -40 3 4\n", "f.txt").unwrap();
        assert_eq!(s.rows[0], [10.0, 0.0, -20.0, 0.0, 1.0, 2.0]);
        let w = s.at(0.005);
        assert!((w[0] - 20.0).abs() < 1e-12 && (w[2] + 30.0).abs() < 1e-12);
        assert!((w[5] - 3.0).abs() < 1e-12);
        assert_eq!(s.at(0.02)[0], 30.0);
        assert_eq!(s.lab_rows()[1], [30.0, -40.0, 3.0, 4.0]);
        let six = ForceSeries::from_text("1 2 3 4 5 6\n", "g.txt").unwrap();
        assert_eq!(six.rows[0], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(six.at(0.3)[4], 5.0);
    }

    #[test]
    fn bad_files_name_line_and_column() {
        let e = ForceSeries::from_text("1 2 3\n", "f.txt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("f.txt:1") && e.contains("found 3"), "{e}");
        let e = ForceSeries::from_text("1 2 3 4\n1 2 NaN 4\n", "f.txt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("f.txt:2: column 3"), "{e}");
        let e = ForceSeries::from_text("1 2 3 4\n1 2 3\n", "f.txt")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.txt:2:"), "{e}");
        let e = ForceSeries::from_text("1e9 0 0 0\n", "f.txt")
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 1: Fx"), "{e}");
    }
}
