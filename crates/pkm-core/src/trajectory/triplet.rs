//! The lab's exercise triplets: one folder with a pose file, a length file and a force file of
//! equal row counts at 100 Hz, read as one exercise.
//!
//! File names, as the lab's controller writes them: poses `TrayCart*` or `ref_cart_*` (xm zm θ
//! ψ), lengths `TrayPatas*` or `ref_qinde_*` (q13 q23 q33 q42), forces `TrayFuerza*`,
//! `EstaticoFuerzas*`, `ref_Fent_*` or `med_Fent_*` (Fx Fz My Mz, see [`super::force`]).

use super::{lab, ForceSeries, Recorded, Trajectory};
use crate::error::{Error, Result};
use crate::model::Model;
use std::path::Path;

/// The largest difference (m) allowed between a triplet's length file and the inverse
/// kinematics of its poses on the chosen layout: the lab writes lengths to 6 or 8 decimals
/// (ramp's poses are rounded to 6, which moves its lengths by up to 2e-5 m); a length file made
/// for another layout differs by millimetres or more.
pub const TRIPLET_LENGTH_TOLERANCE_M: f64 = 1e-4;

/// What reading a triplet found.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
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
    /// The layout the command checks the exercise on, when one was given: it may differ from
    /// `made_for` (a lab exercise tried on another layout uses the poses and the force; the
    /// lengths belong to the layout they were made on).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checked_on: Option<String>,
    /// The largest |F| (N) and |M| (N·m) of the force file.
    pub peak_force_n: f64,
    /// See [`TripletReport::peak_force_n`].
    pub peak_moment_n_m: f64,
}

impl TripletReport {
    /// One line for a person.
    pub fn summary(&self) -> String {
        let lengths = match (self.max_length_mismatch_m, self.mismatch_at, &self.made_for) {
            (Some(m), Some([row, limb]), Some(layout)) => {
                let mut l = format!(
                    "lengths agree with the inverse kinematics on {layout} within {m:.2e} m (row \
                     {row}, limb {limb})"
                );
                if let Some(on) = self.checked_on.as_ref().filter(|on| *on != layout) {
                    l.push_str(&format!(
                        ", the layout the exercise was made on; on {on}, the layout checked \
                         here, its poses and the patient's force are used and its lengths are not"
                    ));
                }
                l
            }
            _ => "lengths counted, not checked against a layout".into(),
        };
        format!(
            "lab triplet {}: {} rows; {lengths}; patient's force up to {:.1} N and {:.2} N·m",
            self.folder, self.rows, self.peak_force_n, self.peak_moment_n_m
        )
    }
}

/// The prefixes of a triplet's pose, length and force files, and what each holds.
const KINDS: [(&str, &[&str]); 3] = [
    ("pose", &["TrayCart", "ref_cart_"]),
    ("length", &["TrayPatas", "ref_qinde_"]),
    (
        "force",
        &["TrayFuerza", "EstaticoFuerzas", "ref_Fent_", "med_Fent_"],
    ),
];

/// The one file of `names` whose name starts with one of `prefixes`.
fn find(folder: &str, names: &[&str], what: &str, prefixes: &[&str]) -> Result<usize> {
    let mut found: Vec<usize> = (0..names.len())
        .filter(|&k| prefixes.iter().any(|pre| names[k].starts_with(pre)))
        .collect();
    found.sort_by_key(|&k| names[k]);
    match found.len() {
        1 => Ok(found[0]),
        0 => Err(Error::input(format!(
            "{folder}: no {what} file ({}*)",
            prefixes.join("*, ")
        ))),
        _ => Err(Error::input(format!(
            "{folder}: {} {what} files ({}): keep one per folder",
            found.len(),
            found
                .iter()
                .map(|&k| names[k])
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
    cart: &str,
) -> Result<(f64, [usize; 2])> {
    let mut worst = (0.0, [1, 1]);
    for (k, (pose, q)) in rec.poses().iter().zip(lengths).enumerate() {
        let kin = model
            .checked_kinematics(pose)
            .map_err(|e| e.context(format!("{cart}:{}", k + 1)))?;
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
    let entries = crate::files::read_dir(folder)?;
    let mut files = Vec::new();
    for p in entries.filter_map(|e| e.ok().map(|e| e.path())) {
        let Some(name) = p.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let wanted = KINDS
            .iter()
            .any(|(_, pre)| pre.iter().any(|x| name.starts_with(x)));
        if wanted && p.is_file() {
            files.push((name.to_string(), crate::files::read_text(&p)?));
        }
    }
    read_triplet_texts(&folder.display().to_string(), &files, robot, model)
}

/// [`read_triplet`] on files already read: `(file name, text)` pairs of the folder `folder`
/// (as a page hands them over); the three are picked by name as in a folder, and messages cite
/// `folder/name`.
pub fn read_triplet_texts(
    folder: &str,
    files: &[(String, String)],
    robot: Option<&crate::robot::Robot>,
    model: Option<&Model>,
) -> Result<(Trajectory, TripletReport)> {
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    let mut picked = [0usize; 3];
    for (k, (what, prefixes)) in KINDS.iter().enumerate() {
        picked[k] = find(folder, &names, what, prefixes)?;
    }
    let shown = |k: usize| {
        Path::new(folder)
            .join(names[picked[k]])
            .display()
            .to_string()
    };
    let (cart, patas, force) = (shown(0), shown(1), shown(2));
    let text = |k: usize| files[picked[k]].1.as_str();
    let name = Path::new(folder)
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty())
        .unwrap_or("lab-exercise")
        .to_string();
    let rec = Recorded::from_cart_text(text(0), &cart, name)?;
    let lengths = lab::parse_rows(text(1), &patas)?;
    let forces = ForceSeries::from_text(text(2), &force)?;
    let counts = [rec.len(), lengths.len(), forces.len()];
    // How to run the poses and the force without the lengths, when their rows pair up.
    let anyway = if counts[0] == counts[2] {
        format!(
            "; to run its poses with the patient's force without the lengths, give {cart} as \
             the exercise with {force} as its force file"
        )
    } else {
        String::new()
    };
    if counts[0] != counts[1] || counts[0] != counts[2] {
        return Err(Error::input(format!(
            "{}: unequal row counts: {} poses ({}), {} lengths ({}), {} forces ({}){anyway}",
            folder,
            counts[0],
            names[picked[0]],
            counts[1],
            names[picked[1]],
            counts[2],
            names[picked[2]]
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
                     configuration of {} either: the triplet was made for another robot or \
                     layout{anyway}",
                    patas,
                    names[picked[0]],
                    d * 1e3,
                    TRIPLET_LENGTH_TOLERANCE_M * 1e3,
                    r.name
                )),
                None => Error::input(format!(
                    "{}: the lengths are the inverse kinematics of {} on no hole configuration \
                     of {} (within {} mm): the triplet was made for another robot or \
                     layout{anyway}",
                    patas,
                    names[picked[0]],
                    r.name,
                    TRIPLET_LENGTH_TOLERANCE_M * 1e3
                )),
            });
        }
    }
    let (peak_force_n, peak_moment_n_m) = forces.peaks();
    let report = TripletReport {
        folder: folder.to_string(),
        files: picked.map(|k| names[k].to_string()),
        rows: counts[0],
        max_length_mismatch_m: found.as_ref().map(|w| w.0),
        mismatch_at: found.as_ref().map(|w| w.1),
        made_for: found.map(|w| w.2),
        checked_on: model.map(|m| m.label().to_string()),
        peak_force_n,
        peak_moment_n_m,
    };
    let description = format!(
        "lab exercise {} ({} rows over {:.2} s{}) with the patient's force from {}",
        folder,
        counts[0],
        rec.duration(),
        report
            .made_for
            .as_ref()
            .map_or(String::new(), |l| format!(", made on {l}")),
        names[picked[2]]
    );
    let traj = Trajectory::Recorded(rec.with_description(description).with_force(forces)?);
    Ok((traj, report))
}
