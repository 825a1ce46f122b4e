//! Where exercises come from: a built-in name, a trajectory file (analytic, or a knee
//! prescription generated for its patient), a lab pose file or a lab folder. Above both
//! [`crate::trajectory`] and [`crate::exercise`], so that neither reads the other's files.

use crate::error::{Error, Result};
use crate::trajectory::{builtin, builtin_names, triplet, Path, Recorded, Trajectory};

impl Trajectory {
    /// Load a file: `*.toml` as an analytic [`Path`] or, when it has a top-level `kind`, as a
    /// knee prescription generated for its patient ([`crate::exercise`]); anything else as a lab
    /// pose file (`x z θ ψ` rows at 100 Hz, see [`Recorded::from_cart_file`]).
    pub fn from_file(file: &std::path::Path) -> Result<Trajectory> {
        let is_toml = file
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        if is_toml {
            let text = crate::files::read_text(file)?;
            if crate::exercise::Prescription::is_prescription_toml(&text) {
                return crate::exercise::generate::from_file(file)?.trajectory();
            }
            Ok(Trajectory::Analytic(Path::from_toml_file(file)?))
        } else {
            Ok(Trajectory::Recorded(Recorded::from_cart_file(file)?))
        }
    }

    /// [`Trajectory::resolve`] with the robot's own exercises (see
    /// [`crate::exercise::robot_exercises`]) and a lab folder's length file checked against the
    /// robot's hole configurations (see [`triplet::read_triplet`]).
    pub fn resolve_for(name_or_file: &str, robot: &crate::robot::Robot) -> Result<Trajectory> {
        if let Some(made) = crate::exercise::robot_exercise(robot, name_or_file)? {
            return Ok(made);
        }
        let file = std::path::Path::new(name_or_file);
        if crate::files::is_dir(file)
            && !builtin_names().contains(&name_or_file.trim().to_ascii_lowercase().as_str())
        {
            return Ok(triplet::read_triplet(file, Some(robot), None)?.0);
        }
        Trajectory::resolve(name_or_file)
    }

    /// A built-in name (case-insensitive, see [`builtin_names`]), a file path (see
    /// [`Trajectory::from_file`]) or a lab triplet folder (poses with the patient's force, see
    /// [`triplet::read_triplet`]; its lengths are counted, not checked against a layout).
    pub fn resolve(name_or_file: &str) -> Result<Trajectory> {
        let key = name_or_file.trim().to_ascii_lowercase();
        if builtin_names().contains(&key.as_str()) {
            return builtin(&key);
        }
        let file = std::path::Path::new(name_or_file);
        if crate::files::is_file(file) {
            return Trajectory::from_file(file);
        }
        if crate::files::is_dir(file) {
            return Ok(triplet::read_triplet(file, None, None)?.0);
        }
        let made_for = if key.starts_with("5p-") {
            " (exercises named 5p-… are made for the robot upv-5p)"
        } else {
            ""
        };
        Err(Error::input(format!(
            "'{name_or_file}' is neither a built-in trajectory ({}) nor an existing file or lab \
             folder{made_for}",
            builtin_names().join(", ")
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolve_builtin_and_unknown() {
        let t = Trajectory::resolve("TR7").unwrap();
        assert_eq!(t.name(), "tr7");
        assert!((t.duration() - 20.0).abs() < 1e-12);
        let e = Trajectory::resolve("/nonexistent/tr99").unwrap_err();
        assert!(e.to_string().contains("tr1-experiment"), "{e}");
    }

    #[test]
    fn from_file_reads_toml_and_lab_files() {
        let dir = std::env::temp_dir().join(format!("trajdev-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let toml_file = dir.join("my_line.toml");
        std::fs::write(
            &toml_file,
            "[start]\nx_m = 0.0\nz_m = 0.7\n[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = 0.02\n",
        )
        .unwrap();
        let t = Trajectory::from_file(&toml_file).unwrap();
        assert_eq!(t.name(), "my_line");
        assert!((t.duration() - 5.0).abs() < 1e-12);
        let lab_file = dir.join("ref_cart_x.txt");
        std::fs::write(&lab_file, "0 0.7 0 0\n0.001 0.7 0 0\n0.002 0.7 0 0\n").unwrap();
        let r = Trajectory::from_file(&lab_file).unwrap();
        assert_eq!(r.name(), "ref_cart_x");
        assert!((r.duration() - 0.02).abs() < 1e-15);
        let v = r.state(0.01).unwrap().velocity;
        assert!((v[0] - 0.1).abs() < 1e-9);
        let e = Trajectory::from_file(&dir.join("missing.toml")).unwrap_err();
        assert!(
            matches!(e, Error::Io { .. }) && e.to_string().contains("missing.toml"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
