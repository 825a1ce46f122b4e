//! The lab controller's recorder folders: one tab-separated file per signal, a header line
//! (`time_sec time_nanosec <signal>_0 …`), then one row per message, stamped with the ROS clock
//! when it was recorded. Each file has its own rows and clock; the analysis aligns them by time
//! stamp, never by row number.

use crate::error::{quoted, Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A signal the recorder writes, its file stem and its number of value columns.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SignalKind {
    /// The encoders' actuator lengths q13 q23 q33 q42 (m).
    JointPosition,
    /// Their rates (m/s).
    JointVelocity,
    /// The controller's forward kinematics of the latest `joint_position`: x z θ ψ (m, rad).
    XCoord,
    /// The motion capture's platform pose x z θ ψ (m, rad).
    XMocap,
    /// The reference in joint space (m), despite its name.
    RefPose,
    /// The reference after the controller's singularity evader (m).
    RefPoseMod,
    /// The evader's integer count vector (non-zero while it acts).
    VcDes,
    /// The actuator command (V, clamped at the controller's limit).
    ControlAction,
    /// The six angles between pairs of output twist screws (deg), from the measured pose.
    AngOts,
    /// det Φx as the controller computes it.
    JacDet,
    /// The controller's gravity term (often empty).
    QGrav,
}

impl SignalKind {
    /// Every signal, in the order reports list them.
    pub const ALL: [SignalKind; 11] = [
        SignalKind::JointPosition,
        SignalKind::JointVelocity,
        SignalKind::XCoord,
        SignalKind::XMocap,
        SignalKind::RefPose,
        SignalKind::RefPoseMod,
        SignalKind::VcDes,
        SignalKind::ControlAction,
        SignalKind::AngOts,
        SignalKind::JacDet,
        SignalKind::QGrav,
    ];

    /// The file stem and header prefix (`joint_position`).
    pub fn name(self) -> &'static str {
        match self {
            SignalKind::JointPosition => "joint_position",
            SignalKind::JointVelocity => "joint_velocity",
            SignalKind::XCoord => "x_coord",
            SignalKind::XMocap => "x_mocap",
            SignalKind::RefPose => "ref_pose",
            SignalKind::RefPoseMod => "ref_pose_mod",
            SignalKind::VcDes => "vc_des",
            SignalKind::ControlAction => "control_action",
            SignalKind::AngOts => "ang_ots",
            SignalKind::JacDet => "jac_det",
            SignalKind::QGrav => "q_grav",
        }
    }

    /// Number of value columns after the two time columns.
    pub fn width(self) -> usize {
        match self {
            SignalKind::AngOts => 6,
            SignalKind::JacDet => 1,
            _ => 4,
        }
    }

    /// The header the recorder writes: `time_sec time_nanosec` and the value columns.
    pub fn header(self) -> Vec<String> {
        let mut h = vec!["time_sec".to_string(), "time_nanosec".to_string()];
        match self {
            SignalKind::JacDet => h.push("jac_det".into()),
            k => h.extend((0..k.width()).map(|i| format!("{}_{i}", k.name()))),
        }
        h
    }
}

/// One recorded signal: its rows' time stamps and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Which signal.
    pub kind: SignalKind,
    /// The file it was read from.
    pub file: PathBuf,
    /// Absolute stamps (whole seconds, nanoseconds) of the ROS clock, one per row.
    pub stamps: Vec<(i64, i64)>,
    /// Row-major values, `kind.width()` per row.
    pub values: Vec<f64>,
}

impl Signal {
    /// Rows.
    pub fn len(&self) -> usize {
        self.stamps.len()
    }

    /// True with no rows.
    pub fn is_empty(&self) -> bool {
        self.stamps.is_empty()
    }

    /// Row `i`'s values.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.kind.width();
        &self.values[i * w..(i + 1) * w]
    }

    /// Row `i` of a four-column signal.
    pub fn row4(&self, i: usize) -> [f64; 4] {
        let r = self.row(i);
        [r[0], r[1], r[2], r[3]]
    }
}

/// Parse one recorder file. `source` names it in errors (file:line: column N …).
pub fn parse_signal(kind: SignalKind, text: &str, source: &Path) -> Result<Signal> {
    let name = source.display().to_string();
    let mut lines = text.lines().enumerate();
    let header: Vec<&str> = loop {
        match lines.next() {
            None => {
                return Err(Error::input(format!(
                    "{name}: the file is empty; a recorder file starts with the header `{}`",
                    kind.header().join(" ")
                )))
            }
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((_, l)) => {
                break l
                    .trim_start_matches('\u{feff}')
                    .split_whitespace()
                    .collect()
            }
        }
    };
    let expected = kind.header();
    if header != expected {
        let mut shown = header.join(" ");
        if shown.chars().count() > 120 {
            shown = format!(
                "{}… ({} fields)",
                shown.chars().take(120).collect::<String>(),
                header.len()
            );
        }
        return Err(Error::input(format!(
            "{name}:1: the header reads `{}`, expected `{}` ({} columns: the ROS clock's seconds \
             and nanoseconds, then {} value(s))",
            shown,
            expected.join(" "),
            expected.len(),
            kind.width()
        )));
    }
    let width = kind.width();
    let mut stamps = Vec::new();
    let mut values = Vec::new();
    for (index, line) in lines {
        let line_no = index + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() {
            continue;
        }
        // At most 8 fields are kept (the widest signal has 6 values); more only count.
        let mut kept = [""; 9];
        let mut count = 0;
        for f in trimmed.split_ascii_whitespace() {
            if count < kept.len() {
                kept[count] = f;
            }
            count += 1;
        }
        let fields = &kept[..count.min(kept.len())];
        if count != width + 2 {
            return Err(Error::input(format!(
                "{name}:{line_no}: expected {} tab-separated fields (time_sec, time_nanosec and {} \
                 value(s)), found {}{}",
                width + 2,
                width,
                count,
                if count < width + 2 {
                    " (a truncated row?)"
                } else {
                    ""
                }
            )));
        }
        let int = |col: usize| -> Result<i64> {
            fields[col].parse::<i64>().map_err(|_| {
                Error::input(format!(
                    "{name}:{line_no}: column {} ({}): {} is not a whole number",
                    col + 1,
                    expected[col],
                    quoted(fields[col])
                ))
            })
        };
        let sec = int(0)?;
        let nsec = int(1)?;
        if sec < 0 || !(0..1_000_000_000).contains(&nsec) {
            return Err(Error::input(format!(
                "{name}:{line_no}: the stamp {sec} s {nsec} ns is not a clock time (seconds ≥ 0, \
                 nanoseconds in 0..1e9)"
            )));
        }
        if let Some(&(ps, pn)) = stamps.last() {
            if (sec, nsec) < (ps, pn) {
                return Err(Error::input(format!(
                    "{name}:{line_no}: the stamp {sec}.{nsec:09} s is earlier than the row before \
                     it ({ps}.{pn:09} s); the recorder's rows are in time order"
                )));
            }
        }
        for (col, field) in fields.iter().enumerate().skip(2) {
            let v: f64 = field.parse().map_err(|_| {
                Error::input(format!(
                    "{name}:{line_no}: column {} ({}): {} is not a number",
                    col + 1,
                    expected[col],
                    quoted(field)
                ))
            })?;
            if !v.is_finite() {
                return Err(Error::input(format!(
                    "{name}:{line_no}: column {} ({}): {} is not a finite number",
                    col + 1,
                    expected[col],
                    quoted(field)
                )));
            }
            values.push(v);
        }
        stamps.push((sec, nsec));
    }
    Ok(Signal {
        kind,
        file: source.to_path_buf(),
        stamps,
        values,
    })
}

/// A recorder folder: every signal found in it (a missing or empty file leaves its signal out).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The folder.
    pub dir: PathBuf,
    /// The signals with at least one row.
    pub signals: Vec<Signal>,
    /// The signals whose file is absent or holds a header only.
    pub missing: Vec<SignalKind>,
    /// The earliest stamp of any row (s, ns): the session's time zero.
    pub start: (i64, i64),
}

impl Recording {
    /// Read every known signal's `<name>.txt` in `dir` (through [`crate::files`], so a server's
    /// root confines it).
    pub fn read(dir: &Path) -> Result<Recording> {
        // Refused as the path the request named (its front end shows the field).
        let refuse = |why: &str| -> Error {
            crate::error::RequestError::new(
                crate::error::REFUSED_PATH_FIELD,
                dir.display(),
                why.to_string(),
            )
            .into()
        };
        if !crate::files::exists(dir) {
            return Err(refuse("no such folder"));
        }
        if !crate::files::is_dir(dir) {
            return Err(refuse("is a file, not a recorder folder"));
        }
        let resolved = crate::files::resolve(dir, true)?;
        // The files are read and parsed in parallel: a one-hour session is 11 files of
        // 360,000 rows.
        use rayon::prelude::*;
        let read: Vec<Result<Option<Signal>>> = SignalKind::ALL
            .par_iter()
            .map(|&kind| {
                let file = resolved.join(format!("{}.txt", kind.name()));
                if !crate::files::exists(&file) {
                    return Ok(None);
                }
                // There but not a file to read (a folder, a link to nowhere): an error, not a
                // signal left out.
                if !crate::files::is_file(&file) || std::fs::metadata(&file).is_err() {
                    return Err(Error::input(format!(
                        "{}: is not a readable file",
                        dir.join(format!("{}.txt", kind.name())).display()
                    )));
                }
                let text = crate::files::read_text(&file)?;
                let shown = dir.join(format!("{}.txt", kind.name()));
                parse_signal(kind, &text, &shown).map(Some)
            })
            .collect();
        let mut signals = Vec::new();
        let mut missing = Vec::new();
        for (kind, r) in SignalKind::ALL.iter().zip(read) {
            match r? {
                Some(s) if !s.is_empty() => signals.push(s),
                _ => missing.push(*kind),
            }
        }
        let Some(start) = signals.iter().map(|s| s.stamps[0]).min() else {
            return Err(Error::input(format!(
                "{}: no recorder file with rows (looked for {})",
                dir.display(),
                SignalKind::ALL
                    .iter()
                    .map(|k| format!("{}.txt", k.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        };
        Ok(Recording {
            dir: dir.to_path_buf(),
            signals,
            missing,
            start,
        })
    }

    /// A recording from files' texts (name → text), as a page sends a chosen folder; `name`
    /// names the session in messages. Files of other names are left out (their names are
    /// returned).
    pub fn from_texts(name: &str, files: &[(String, String)]) -> Result<(Recording, Vec<String>)> {
        let mut signals = Vec::new();
        let mut missing = Vec::new();
        for kind in SignalKind::ALL {
            let file = format!("{}.txt", kind.name());
            let found: Vec<&(String, String)> = files.iter().filter(|(n, _)| *n == file).collect();
            if found.len() > 1 {
                return Err(Error::input(format!(
                    "{name}: {file} is given {} times",
                    found.len()
                )));
            }
            match found.first() {
                None => missing.push(kind),
                Some((_, text)) => {
                    let s = parse_signal(kind, text, &Path::new(name).join(&file))?;
                    if s.is_empty() {
                        missing.push(kind);
                    } else {
                        signals.push(s);
                    }
                }
            }
        }
        let known: Vec<String> = SignalKind::ALL
            .iter()
            .map(|k| format!("{}.txt", k.name()))
            .collect();
        let others = files
            .iter()
            .filter(|(n, _)| !known.contains(n))
            .map(|(n, _)| n.clone())
            .collect();
        let Some(start) = signals.iter().map(|s| s.stamps[0]).min() else {
            return Err(Error::input(format!(
                "{name}: no recorder file with rows among the files given (looked for {})",
                known.join(", ")
            )));
        };
        Ok((
            Recording {
                dir: PathBuf::from(name),
                signals,
                missing,
                start,
            },
            others,
        ))
    }

    /// A signal, when recorded.
    pub fn get(&self, kind: SignalKind) -> Option<&Signal> {
        self.signals.iter().find(|s| s.kind == kind)
    }

    /// Seconds from the session's start to a stamp (exact in integers, then one rounding).
    pub fn seconds(&self, stamp: (i64, i64)) -> f64 {
        (stamp.0 - self.start.0) as f64 + (stamp.1 - self.start.1) as f64 * 1e-9
    }

    /// A signal's row times in seconds from the session's start.
    pub fn times(&self, s: &Signal) -> Vec<f64> {
        s.stamps.iter().map(|&st| self.seconds(st)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(kind: SignalKind, text: &str) -> Result<Signal> {
        parse_signal(kind, text, Path::new("dir/f.txt"))
    }

    #[test]
    fn rows_parse_with_their_stamps() {
        let s = parse(
            SignalKind::JacDet,
            "time_sec\ttime_nanosec\tjac_det\n1615897355\t408670576\t0.021488\n\
             1615897355\t418639843\t-0.02\n",
        )
        .unwrap();
        assert_eq!(
            s.stamps,
            vec![(1615897355, 408670576), (1615897355, 418639843)]
        );
        assert_eq!(s.values, vec![0.021488, -0.02]);
    }

    #[test]
    fn bad_rows_name_file_line_and_column() {
        let h = "time_sec\ttime_nanosec\tjac_det\n";
        let cases = [
            (
                format!("{h}1\t2\tnan\n"),
                "dir/f.txt:2: column 3 (jac_det): 'nan' is not a finite",
            ),
            (
                format!("{h}1\t2\t0.1\n1\t3\n"),
                "dir/f.txt:3: expected 3 tab-separated fields",
            ),
            (
                format!("{h}1\tx\t0.1\n"),
                "dir/f.txt:2: column 2 (time_nanosec): 'x' is not a whole",
            ),
            (
                format!("{h}2\t0\t0.1\n1\t0\t0.1\n"),
                "dir/f.txt:3: the stamp 1.000000000 s is earlier",
            ),
            (
                format!("{h}1\t2000000000\t0.1\n"),
                "dir/f.txt:2: the stamp 1 s 2000000000 ns",
            ),
            (
                "time_sec\tjac_det\n".to_string(),
                "dir/f.txt:1: the header reads `time_sec jac_det`",
            ),
            (String::new(), "dir/f.txt: the file is empty"),
        ];
        for (text, want) in cases {
            let e = parse(SignalKind::JacDet, &text).unwrap_err().to_string();
            assert!(e.contains(want), "{e}\nwanted: {want}");
        }
    }
}
