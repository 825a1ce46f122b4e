//! The study's built-in exercises (MODEL.md, "The study's test trajectories").
//!
//! Each one is TOML text parsed by [`Path::from_toml_str`], exactly like a user file. Lines move the
//! platform origin at 0.02 m/s with the orientation linear in time; Tr7/Tr8 are the paper's ellipse
//! lifted into the real robot's workspace; Tr8-paper is the paper's Tr8 verbatim; Tr1-experiment is
//! the paper's section 7.2 experiment (45 s).

use super::{Path, Trajectory};
use crate::error::{Error, Result};

/// Built-in names, in the study's order.
const NAMES: [&str; 10] = [
    "tr1",
    "tr2",
    "tr3",
    "tr4",
    "tr5",
    "tr6",
    "tr7",
    "tr8",
    "tr8-paper",
    "tr1-experiment",
];

/// `(name, one-line description, TOML body without name and description)`.
const BUILTINS: [(&str, &str, &str); 10] = [
    (
        "tr1",
        "horizontal line (-0.048, 0.72) -> (0.152, 0.72) m at 0.02 m/s, theta = psi = 0",
        r#"
[start]
x_m = -0.048
z_m = 0.72
[[segment]]
kind = "line"
to_x_m = 0.152
to_z_m = 0.72
speed_m_s = 0.02
"#,
    ),
    (
        "tr2",
        "horizontal line (-0.10, 0.72) -> (0.10, 0.72) m at 0.02 m/s, theta 0 -> 10 deg, psi 0 -> 10 deg",
        r#"
[start]
x_m = -0.10
z_m = 0.72
theta_deg = 0.0
psi_deg = 0.0
[[segment]]
kind = "line"
to_x_m = 0.10
to_z_m = 0.72
speed_m_s = 0.02
to_theta_deg = 10.0
to_psi_deg = 10.0
"#,
    ),
    (
        "tr3",
        "vertical line (0.05, 0.62) -> (0.05, 0.80) m at 0.02 m/s, theta = psi = 0",
        r#"
[start]
x_m = 0.05
z_m = 0.62
[[segment]]
kind = "line"
to_x_m = 0.05
to_z_m = 0.80
speed_m_s = 0.02
"#,
    ),
    (
        "tr4",
        "vertical line (0, 0.66) -> (0, 0.80) m at 0.02 m/s, theta 0 -> 10 deg, psi = 0",
        r#"
[start]
x_m = 0.0
z_m = 0.66
theta_deg = 0.0
psi_deg = 0.0
[[segment]]
kind = "line"
to_x_m = 0.0
to_z_m = 0.80
speed_m_s = 0.02
to_theta_deg = 10.0
"#,
    ),
    (
        "tr5",
        "inclined line (0.05, 0.70) -> (0.15, 0.80) m at 0.02 m/s, theta = 20 deg, psi = -10 deg",
        r#"
[start]
x_m = 0.05
z_m = 0.70
theta_deg = 20.0
psi_deg = -10.0
[[segment]]
kind = "line"
to_x_m = 0.15
to_z_m = 0.80
speed_m_s = 0.02
"#,
    ),
    (
        "tr6",
        "inclined line (-0.12, 0.66) -> (0.10, 0.80) m at 0.02 m/s, theta -10 -> 15 deg, psi 0 -> 15 deg",
        r#"
[start]
x_m = -0.12
z_m = 0.66
theta_deg = -10.0
psi_deg = 0.0
[[segment]]
kind = "line"
to_x_m = 0.10
to_z_m = 0.80
speed_m_s = 0.02
to_theta_deg = 15.0
to_psi_deg = 15.0
"#,
    ),
    (
        "tr7",
        "ellipse xm = -0.15 + 0.015 t, zm = 0.32 + 0.48 sqrt(1 - (xm/0.20)^2), t in [0, 20] s, theta = psi = 0",
        r#"
[start]
x_m = -0.15
z_m = 0.6374901573277509
[[segment]]
kind = "ellipse"
z0_m = 0.32
a_m = 0.48
b_m = 0.20
x_center_m = 0.0
to_x_m = 0.15
duration_s = 20.0
"#,
    ),
    (
        "tr8",
        "ellipse as tr7 (20 s), theta = psi = 0.25 - 0.025 t rad",
        r#"
[start]
x_m = -0.15
z_m = 0.6374901573277509
theta_rad = 0.25
psi_rad = 0.25
[[segment]]
kind = "ellipse"
z0_m = 0.32
a_m = 0.48
b_m = 0.20
x_center_m = 0.0
to_x_m = 0.15
duration_s = 20.0
theta_rate_rad_s = -0.025
psi_rate_rad_s = -0.025
"#,
    ),
    (
        "tr8-paper",
        "the paper's Tr8 verbatim: zm = 0.25 + 0.40 sqrt(1 - (xm/0.20)^2), xm = -0.15 + 0.015 t, theta = 30 deg - 0.05 t rad, psi = -0.05 t rad, 20 s",
        r#"
[start]
x_m = -0.15
z_m = 0.514575131106459
theta_deg = 30.0
psi_rad = 0.0
[[segment]]
kind = "ellipse"
z0_m = 0.25
a_m = 0.40
b_m = 0.20
x_center_m = 0.0
to_x_m = 0.15
duration_s = 20.0
theta_rate_rad_s = -0.05
psi_rate_rad_s = -0.05
"#,
    ),
    (
        "tr1-experiment",
        "the paper's 7.2 experiment (45 s): lift z 0.631 -> 0.72 m, orientation phase, x -0.048 -> 0.152 m at 0.02 m/s, hold, then back",
        r#"
[start]
x_m = -0.048
z_m = 0.631
theta_deg = 0.0
psi_deg = 0.0

# Lift, 5 s.
[[segment]]
kind = "line"
to_z_m = 0.72
duration_s = 5.0

# Orientation phase, 5 s (the orientation is taken as 0 -> 0).
[[segment]]
kind = "hold"
duration_s = 5.0
to_theta_deg = 0.0
to_psi_deg = 0.0

# x to 0.152 m at 0.02 m/s (10 s).
[[segment]]
kind = "line"
to_x_m = 0.152
duration_s = 10.0

# Hold, 5 s.
[[segment]]
kind = "hold"
duration_s = 5.0

# The same moves in reverse.
[[segment]]
kind = "line"
to_x_m = -0.048
duration_s = 10.0

[[segment]]
kind = "hold"
duration_s = 5.0
to_theta_deg = 0.0
to_psi_deg = 0.0

[[segment]]
kind = "line"
to_z_m = 0.631
duration_s = 5.0
"#,
    ),
];

/// Names of the built-in exercises, lower case, in the study's order.
pub fn builtin_names() -> &'static [&'static str] {
    &NAMES
}

fn lookup(name: &str) -> Result<&'static (&'static str, &'static str, &'static str)> {
    let key = name.trim().to_ascii_lowercase();
    BUILTINS.iter().find(|b| b.0 == key).ok_or_else(|| {
        Error::input(format!(
            "unknown built-in trajectory '{name}'; known: {}",
            NAMES.join(", ")
        ))
    })
}

/// One-line description of a built-in exercise (name case-insensitive).
pub fn builtin_description(name: &str) -> Result<&'static str> {
    Ok(lookup(name)?.1)
}

/// The TOML text of a built-in exercise (name case-insensitive), as a user file would hold it.
pub fn builtin_toml(name: &str) -> Result<String> {
    let (n, d, body) = lookup(name)?;
    Ok(format!("name = \"{n}\"\ndescription = \"{d}\"\n{body}"))
}

/// A built-in exercise by name (case-insensitive); an unknown name gives an error listing the
/// known ones.
pub fn builtin(name: &str) -> Result<Trajectory> {
    let text = builtin_toml(name)?;
    let (n, _, _) = lookup(name)?;
    Ok(Trajectory::Analytic(Path::from_toml_str(
        &text,
        &format!("built-in trajectory {n}"),
    )?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::path::tests::check_derivatives;
    use crate::trajectory::Pose;

    fn path(name: &str) -> Path {
        match builtin(name).unwrap() {
            Trajectory::Analytic(p) => p,
            Trajectory::Recorded(_) => panic!("built-ins are analytic"),
        }
    }

    fn close(a: Pose, b: [f64; 4], tol: f64) -> bool {
        (0..4).all(|i| (a[i] - b[i]).abs() <= tol)
    }

    #[test]
    fn names_match_table_and_all_parse() {
        assert_eq!(NAMES.len(), BUILTINS.len());
        for (name, (n, d, _)) in NAMES.iter().zip(BUILTINS.iter()) {
            assert_eq!(name, n);
            let t = builtin(name).unwrap();
            assert_eq!(t.name(), *name);
            assert_eq!(t.description(), *d);
            assert!(!d.is_empty() && !d.contains('\n'));
        }
        assert_eq!(builtin("TR8-Paper").unwrap().name(), "tr8-paper");
        let e = builtin("tr9").unwrap_err().to_string();
        assert!(
            e.contains("tr9") && e.contains("tr1, tr2") && e.contains("tr1-experiment"),
            "{e}"
        );
        assert!(builtin_description("nope").is_err());
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for name in builtin_names() {
            check_derivatives(&path(name), 300);
        }
    }

    #[test]
    fn lines() {
        let tr1 = path("tr1");
        assert!((tr1.duration() - 10.0).abs() < 1e-12);
        assert!(close(tr1.start_pose(), [-0.048, 0.72, 0.0, 0.0], 1e-15));
        assert!(close(tr1.end_pose(), [0.152, 0.72, 0.0, 0.0], 1e-15));
        let s = tr1.state(5.0).unwrap();
        assert!(close(s.velocity, [0.02, 0.0, 0.0, 0.0], 1e-12));
        assert!(close(s.acceleration, [0.0; 4], 0.0));

        let tr2 = path("tr2");
        assert!((tr2.duration() - 10.0).abs() < 1e-12);
        let r10 = 10f64.to_radians();
        assert!(close(tr2.end_pose(), [0.10, 0.72, r10, r10], 1e-12));
        let s = tr2.state(5.0).unwrap();
        assert!(close(s.pose, [0.0, 0.72, r10 / 2.0, r10 / 2.0], 1e-12));

        let tr3 = path("tr3");
        assert!((tr3.duration() - 9.0).abs() < 1e-12);
        assert!(close(tr3.end_pose(), [0.05, 0.80, 0.0, 0.0], 1e-15));

        let tr4 = path("tr4");
        assert!((tr4.duration() - 7.0).abs() < 1e-12);
        assert!(close(tr4.end_pose(), [0.0, 0.80, r10, 0.0], 1e-12));

        let tr5 = path("tr5");
        let (t20, tm10) = (20f64.to_radians(), (-10f64).to_radians());
        assert!((tr5.duration() - (0.1f64.powi(2) + 0.1f64.powi(2)).sqrt() / 0.02).abs() < 1e-12);
        assert!(close(tr5.start_pose(), [0.05, 0.70, t20, tm10], 1e-15));
        assert!(close(tr5.end_pose(), [0.15, 0.80, t20, tm10], 1e-15));
        let v = tr5.state(1.0).unwrap().velocity;
        assert!((v.xy().norm() - 0.02).abs() < 1e-12 && v[2] == 0.0 && v[3] == 0.0);

        let tr6 = path("tr6");
        let len6 = (0.22f64.powi(2) + 0.14f64.powi(2)).sqrt();
        assert!((tr6.duration() - len6 / 0.02).abs() < 1e-12);
        let r15 = 15f64.to_radians();
        assert!(close(tr6.start_pose(), [-0.12, 0.66, tm10, 0.0], 1e-15));
        assert!(close(tr6.end_pose(), [0.10, 0.80, r15, r15], 1e-12));
    }

    #[test]
    fn ellipses() {
        let tr7 = path("tr7");
        assert_eq!(tr7.duration(), 20.0);
        let z_end = 0.32 + 0.48 * (1.0f64 - 0.75 * 0.75).sqrt();
        for t in [0.0, 20.0] {
            let p = tr7.state(t).unwrap().pose;
            assert!((p[1] - z_end).abs() < 1e-12);
            assert!(
                (p[1] - 0.64).abs() < 3e-3,
                "zm ≈ 0.64 at the ends: {}",
                p[1]
            );
        }
        let mid = tr7.state(10.0).unwrap();
        assert!(close(mid.pose, [0.0, 0.80, 0.0, 0.0], 1e-12));
        assert!(close(mid.velocity, [0.015, 0.0, 0.0, 0.0], 1e-12));
        // z'' at the top = −a v²/b².
        assert!((mid.acceleration[1] + 0.48 * 0.015f64.powi(2) / 0.04).abs() < 1e-12);
        // xm = −0.15 + 0.015 t everywhere.
        for k in 0..=20 {
            let t = k as f64;
            let p = tr7.state(t).unwrap().pose;
            assert!((p[0] - (-0.15 + 0.015 * t)).abs() < 1e-12);
            let zf = 0.32 + 0.48 * (1.0 - (p[0] / 0.2).powi(2)).sqrt();
            assert!((p[1] - zf).abs() < 1e-12);
        }

        let tr8 = path("tr8");
        let s0 = tr8.state(0.0).unwrap();
        assert_eq!(s0.pose[2], 0.25);
        assert_eq!(s0.pose[3], 0.25);
        let s10 = tr8.state(10.0).unwrap();
        assert!(s10.pose[2].abs() < 1e-15 && s10.pose[3].abs() < 1e-15);
        assert!(close(s10.velocity, [0.015, 0.0, -0.025, -0.025], 1e-12));
        let s20 = tr8.state(20.0).unwrap();
        assert!((s20.pose[2] + 0.25).abs() < 1e-15);
        assert!((s20.pose[2].to_degrees() + 14.3).abs() < 0.05);

        let paper = path("tr8-paper");
        assert_eq!(paper.duration(), 20.0);
        let p0 = paper.start_pose();
        assert!(close(
            p0,
            [
                -0.15,
                0.25 + 0.40 * 0.4375f64.sqrt(),
                30f64.to_radians(),
                0.0
            ],
            1e-12
        ));
        let p = paper.state(10.0).unwrap().pose;
        assert!(close(p, [0.0, 0.65, 30f64.to_radians() - 0.5, -0.5], 1e-12));
        let e = paper.end_pose();
        assert!((e[3] + 1.0).abs() < 1e-12 && (e[3].to_degrees() + 57.3).abs() < 0.01);
    }

    #[test]
    fn tr1_experiment() {
        let p = path("tr1-experiment");
        assert_eq!(p.duration(), 45.0);
        assert_eq!(p.segment_count(), 7);
        assert_eq!(p.junction_times(), vec![5.0, 10.0, 20.0, 25.0, 35.0, 40.0]);
        assert!(close(
            p.state(0.0).unwrap().pose,
            [-0.048, 0.631, 0.0, 0.0],
            1e-15
        ));
        assert!(close(
            p.state(45.0).unwrap().pose,
            [-0.048, 0.631, 0.0, 0.0],
            1e-15
        ));
        // Lift: 0.089 m in 5 s.
        let s = p.state(2.5).unwrap();
        assert!(close(s.pose, [-0.048, 0.6755, 0.0, 0.0], 1e-12));
        assert!(close(s.velocity, [0.0, 0.089 / 5.0, 0.0, 0.0], 1e-12));
        // Orientation phase: still.
        let s = p.state(7.0).unwrap();
        assert!(close(s.pose, [-0.048, 0.72, 0.0, 0.0], 1e-15));
        assert!(close(s.velocity, [0.0; 4], 0.0));
        // x move: xm = −0.048 + 0.02 (t − 10), crossing xm = 0 at t = 12.4 s.
        for t in [10.0, 11.0, 12.4, 15.0, 19.9] {
            let x = p.state(t).unwrap().pose[0];
            assert!(
                (x - (-0.048 + 0.02 * (t - 10.0))).abs() < 1e-12,
                "t = {t}: {x}"
            );
        }
        assert!(p.state(12.4).unwrap().pose[0].abs() < 1e-12);
        assert!((p.state(15.0).unwrap().velocity[0] - 0.02).abs() < 1e-12);
        assert!(close(
            p.state(22.0).unwrap().pose,
            [0.152, 0.72, 0.0, 0.0],
            1e-12
        ));
        // Back: xm = 0 again at t = 32.6 s.
        assert!(p.state(32.6).unwrap().pose[0].abs() < 1e-12);
        assert!((p.state(30.0).unwrap().velocity[0] + 0.02).abs() < 1e-12);
        assert!(close(
            p.state(40.0).unwrap().pose,
            [-0.048, 0.72, 0.0, 0.0],
            1e-12
        ));
    }

    #[test]
    fn builtin_toml_is_a_user_file() {
        for name in builtin_names() {
            let text = builtin_toml(name).unwrap();
            let user = Path::from_toml_str(&text, "copy.toml").unwrap();
            assert_eq!(&Trajectory::Analytic(user.clone()), &builtin(name).unwrap());
            let again = Path::from_toml_str(&user.to_toml_string().unwrap(), "again.toml").unwrap();
            assert_eq!(again, user);
        }
    }
}
