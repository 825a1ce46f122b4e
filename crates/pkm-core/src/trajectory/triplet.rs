//! The lab's exercise triplets: one folder with a pose file, a length file and a force file of
//! equal row counts at 100 Hz, read as one exercise.
//!
//! File names, as the lab's controller writes them: poses `TrayCart*` or `ref_cart_*` (xm zm θ
//! ψ), lengths `TrayPatas*` or `ref_qinde_*` (q13 q23 q33 q42), forces `TrayFuerza*`,
//! `EstaticoFuerzas*`, `ref_Fent_*` or `med_Fent_*` (Fx Fz My Mz, see [`super::force`]).

use super::{lab, ForceSeries, Recorded, Trajectory};
use crate::error::{Error, Result};
use crate::model::Model;
use std::path::{Path, PathBuf};

/// The largest difference (m) allowed between a triplet's length file and the inverse
/// kinematics of its poses on the chosen layout: the lab writes lengths to 6 or 8 decimals
/// (ramp's poses are rounded to 6, which moves its lengths by up to 2e-5 m); a length file made
/// for another layout differs by millimetres or more.
pub const TRIPLET_LENGTH_TOLERANCE_M: f64 = 1e-4;

/// What reading a triplet found.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TripletReport {
    /// The folder.
    pub folder: String,
    /// The pose, length and force files.
    pub files: [String; 3],
    /// Rows in each (equal).
    pub rows: usize,
    /// The largest |q_file − q_IK| over rows and limbs (m) on the layout the length file was
    /// made for, when checked.
    #[serde(rename = "max_length_mismatch_m")]
    pub max_length_mismatch_m: Option<f64>,
    /// Its row (1-based) and limb (1-4).
    pub mismatch_at: Option<[usize; 2]>,
    /// The layout whose inverse kinematics the length file matches: the chosen one, or else
    /// the robot's configuration it was made for.
    pub made_for: Option<String>,
    /// The largest |F| (N) and |M| (N·m) of the force file.
    pub peak_force_n: f64,
    /// See [`TripletReport::peak_force_n`].
    pub peak_moment_n_m: f64,
}

impl TripletReport {
    /// One line for a person.
    pub fn summary(&self) -> String {
        let lengths = match (self.max_length_mismatch_m, self.mismatch_at, &self.made_for) {
            (Some(m), Some([row, limb]), Some(layout)) => format!(
                "lengths agree with the inverse kinematics on {layout} within {m:.2e} m (row \
                 {row}, limb {limb})"
            ),
            _ => "lengths counted, not checked against a layout".into(),
        };
        format!(
            "lab triplet {}: {} rows; {lengths}; patient's force up to {:.1} N and {:.2} N·m",
            self.folder, self.rows, self.peak_force_n, self.peak_moment_n_m
        )
    }
}

fn find(folder: &Path, what: &str, prefixes: &[&str]) -> Result<PathBuf> {
    let entries = std::fs::read_dir(folder).map_err(|e| Error::io(folder.display(), "read", e))?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| prefixes.iter().any(|pre| n.starts_with(pre)))
        })
        .collect();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(Error::input(format!(
            "{}: no {what} file ({}*)",
            folder.display(),
            prefixes.join("*, ")
        ))),
        _ => Err(Error::input(format!(
            "{}: {} {what} files ({}): keep one per folder",
            folder.display(),
            found.len(),
            found
                .iter()
                .filter_map(|p| p.file_name().and_then(|n| n.to_str()))
                .collect::<Vec<_>>()
                .join(", ")
        ))),
    }
}

/// The largest |q_file − q_IK| over rows and limbs on `model` (m), with its row (1-based) and
/// limb; an unreachable pose is an error naming the pose file's row.
fn mismatch(
    model: &Model,
    rec: &Recorded,
    lengths: &[[f64; 4]],
    cart: &Path,
) -> Result<(f64, [usize; 2])> {
    let mut worst = (0.0, [1, 1]);
    for (k, (pose, q)) in rec.poses().iter().zip(lengths).enumerate() {
        let kin = model
            .checked_kinematics(pose)
            .map_err(|e| e.context(format!("{}:{}", cart.display(), k + 1)))?;
        for (i, qi) in q.iter().enumerate() {
            let d = (kin.lengths[i] - qi).abs();
            if d > worst.0 {
                worst = (d, [k + 1, i + 1]);
            }
        }
    }
    Ok(worst)
}

/// Read a triplet folder as one exercise (poses with the patient's force).
///
/// With `model` (the layout a command runs on), the length file must be the inverse kinematics
/// of the poses on it, or on another of the robot's hole configurations (the layout the lab made
/// the exercise on: the poses and the force are what a command uses) — within
/// [`TRIPLET_LENGTH_TOLERANCE_M`]; a length file that matches none is refused, naming its worst
/// row and limb on `model`. With only `robot`, the length file must match one of its
/// configurations. With neither, the rows are counted.
pub fn read_triplet(
    folder: &Path,
    robot: Option<&crate::robot::Robot>,
    model: Option<&Model>,
) -> Result<(Trajectory, TripletReport)> {
    let cart = find(folder, "pose", &["TrayCart", "ref_cart_"])?;
    let patas = find(folder, "length", &["TrayPatas", "ref_qinde_"])?;
    let force = find(
        folder,
        "force",
        &["TrayFuerza", "EstaticoFuerzas", "ref_Fent_", "med_Fent_"],
    )?;
    let name = folder
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty())
        .unwrap_or("lab-exercise")
        .to_string();
    let cart_text = crate::error::read_text(&cart)?;
    let rec = Recorded::from_cart_text(&cart_text, &cart.display().to_string(), name)?;
    let lengths = lab::read_rows(&patas)?;
    let forces = ForceSeries::from_file(&force)?;
    let counts = [rec.len(), lengths.len(), forces.len()];
    if counts[0] != counts[1] || counts[0] != counts[2] {
        return Err(Error::input(format!(
            "{}: unequal row counts: {} poses ({}), {} lengths ({}), {} forces ({})",
            folder.display(),
            counts[0],
            file_name(&cart),
            counts[1],
            file_name(&patas),
            counts[2],
            file_name(&force)
        )));
    }
    let robot = robot.or(model.map(|m| m.robot()));
    let mut found: Option<(f64, [usize; 2], String)> = None;
    let mut on_chosen: Option<(f64, [usize; 2], String)> = None;
    if let Some(m) = model {
        let (d, at) = mismatch(m, &rec, &lengths, &cart)?;
        if d <= TRIPLET_LENGTH_TOLERANCE_M {
            found = Some((d, at, m.label().to_string()));
        }
        on_chosen = Some((d, at, m.label().to_string()));
    }
    if let (None, Some(r)) = (&found, robot) {
        for name in r.layouts.names() {
            let Ok(m) = Model::new(r.clone(), r.layout(name)?) else {
                continue;
            };
            // A configuration some pose cannot reach is not the one the file was made on.
            let Ok((d, at)) = mismatch(&m, &rec, &lengths, &cart) else {
                continue;
            };
            if d <= TRIPLET_LENGTH_TOLERANCE_M && found.as_ref().is_none_or(|f| d < f.0) {
                found = Some((d, at, name.to_string()));
            }
        }
        if found.is_none() {
            return Err(match on_chosen {
                Some((d, [row, limb], label)) => Error::input(format!(
                    "{}:{row}: limb {limb}'s length differs from the inverse kinematics of {} \
                     on layout {label} by {:.3} mm (more than {} mm), and matches no hole \
                     configuration of {} either: the triplet was made for another robot",
                    patas.display(),
                    file_name(&cart),
                    d * 1e3,
                    TRIPLET_LENGTH_TOLERANCE_M * 1e3,
                    r.name
                )),
                None => Error::input(format!(
                    "{}: the lengths are the inverse kinematics of {} on no hole configuration \
                     of {} (within {} mm): the triplet was made for another robot",
                    patas.display(),
                    file_name(&cart),
                    r.name,
                    TRIPLET_LENGTH_TOLERANCE_M * 1e3
                )),
            });
        }
    }
    let (peak_force_n, peak_moment_n_m) = forces.peaks();
    let report = TripletReport {
        folder: folder.display().to_string(),
        files: [&cart, &patas, &force].map(|p| file_name(p)),
        rows: counts[0],
        max_length_mismatch_m: found.as_ref().map(|w| w.0),
        mismatch_at: found.as_ref().map(|w| w.1),
        made_for: found.map(|w| w.2),
        peak_force_n,
        peak_moment_n_m,
    };
    let description = format!(
        "lab exercise {} ({} rows over {:.2} s{}) with the patient's force from {}",
        folder.display(),
        counts[0],
        rec.duration(),
        report
            .made_for
            .as_ref()
            .map_or(String::new(), |l| format!(", made on {l}")),
        file_name(&force)
    );
    let traj = Trajectory::Recorded(rec.with_description(description).with_force(forces)?);
    Ok((traj, report))
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .and_then(|n| n.to_str())
        .map_or_else(|| p.display().to_string(), str::to_string)
}
