//! Bad, huge and hostile input: every row exits 2 with a one-line message naming what is wrong,
//! and nothing panics. Closed and full standard outputs end quietly.

use crate::common::pkm;
use std::process::{Command, Stdio};

fn temp(name: &str, text: &[u8]) -> String {
    let dir = std::env::temp_dir().join(format!("pkm-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn every_bad_input_is_refused_with_exit_2_and_no_panic() {
    let big_row = temp("big.txt", b"0 1e308 0 0\n0 0.7 0 0\n");
    let nul = temp("nul.txt", b"0 0.7\x00 0 0\n");
    let fast = temp(
        "fast.toml",
        b"[start]\nx_m = 0.0\nz_m = 0.7\n[[segment]]\nkind = \"line\"\nto_x_m = 0.1\nspeed_m_s = 1e308\n",
    );
    let robot = {
        let out = pkm(&["robot", "show"]);
        let good = String::from_utf8_lossy(&out.stdout).to_string();
        let i = good.find("gravity_m_s2 = [").unwrap();
        let j = i + good[i..].find(']').unwrap();
        temp(
            "robot4.toml",
            format!(
                "{}gravity_m_s2 = [1.0, 0.0, 0.0, -9.81{}",
                &good[..i],
                &good[j..]
            )
            .as_bytes(),
        )
    };
    let study3 = temp(
        "study3.toml",
        b"exercises = [\"tr1\"]\n[bounds]\nR = [0.2, 0.4, 0.5]\n",
    );
    let rows: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--robot", &robot, "robot", "show"],
            "gravity_m_s2: 4 items, expected 3",
        ),
        (
            vec!["study", "--file", &study3],
            "bounds.R: 3 items, expected 2",
        ),
        (
            vec!["check", "tr1", "--samples", "18446744073709551615"],
            "--samples",
        ),
        (
            vec![
                "plot",
                "det",
                "tr1",
                "--samples",
                "18446744073709551615",
                "--out",
                "/tmp/x.svg",
            ],
            "--samples",
        ),
        (
            vec!["track", "tr1", "--samples", "1000000000000"],
            "--samples",
        ),
        (vec!["check", "tr1", "--samples", "100000000"], "--samples"),
        (
            vec!["check", "tr1", "--dt", "1e-9"],
            "--dt: must be a time step",
        ),
        (
            vec!["optimize", "tr1", "--starts", "18446744073709551615"],
            "--starts",
        ),
        (vec!["optimize", "tr1", "--via", "100000"], "--via"),
        (vec!["optimize", "tr1", "--hops", "1000000"], "--hops"),
        (vec!["check", "tr1", "--max-force-n", "1e308"], "got 1e308"),
        (vec!["study", "--starts", "1000000"], "--starts"),
        (vec!["ik", "--cart", &big_row], "not plausible"),
        (vec!["pose", "--pose", "0,1e308,0,0"], "not plausible"),
        (
            vec!["pose", "--pose", "0,0.7,0,0", "--set", "R=1e308"],
            "not plausible",
        ),
        (
            vec!["pose", "--pose", "0,0.7,0,0", "--load", "1e308,0,0"],
            "--load",
        ),
        (vec!["check", "tr1", "--load", "1e308,0,0"], "--load"),
        (vec!["optimize", "tr1", "--load", "1e308,0,0"], "--load"),
        // Layout flags exist only on the commands that read a layout; before a command's
        // name they are refused by the commands that do not.
        (
            vec!["study", "--geometry", "cf42"],
            "unexpected argument '--geometry'",
        ),
        (
            vec!["--geometry", "cf42", "study"],
            "--geometry is not used",
        ),
        (
            vec!["traj", "list", "--set", "R=0.3"],
            "unexpected argument '--set'",
        ),
        (vec!["--set", "R=0.3", "traj", "list"], "--set is not used"),
        (
            vec!["check", "tr1", "--set", "foo=1"],
            "unknown geometry variable 'foo'",
        ),
        (
            vec![
                "geometry",
                "list",
                "--geometry-values",
                "0.4,0.4,0.4,0.15,1.5,0.7,0.3,0.3,0.3,0.87,1.5",
            ],
            "unexpected argument '--geometry-values'",
        ),
        (
            vec!["robot", "show", "--geometry", "cf1"],
            "unexpected argument '--geometry'",
        ),
        (
            vec!["--geometry", "cf1", "robot", "show"],
            "--geometry is not used",
        ),
        (
            vec!["--geometry", "cf1", "check", "tr1", "--geometry", "cf2"],
            "--geometry is given twice",
        ),
        (vec!["check", "tr1", "--set", "betaFD=90"], "±2π"),
        (
            vec![
                "optimize",
                "tr1",
                "--vars",
                "4",
                "--fixed-mobile",
                "0.23,90,100",
            ],
            "±2π",
        ),
        (vec!["pose", "--pose", "0,0.7,90,0"], "±2π"),
        (vec!["certify", "tr1", "--boxes", "0"], "--boxes"),
        (
            vec!["certify", "tr1", "--boxes", "1000000000000"],
            "--boxes",
        ),
        (vec!["certify", "tr1", "--tolerance", "1,90"], "--tolerance"),
        (vec!["certify", "--cart", &nul], "nul.txt"),
        (
            vec!["fk", "--all", "--lengths", "0.7,0.7,0.7,1e308"],
            "--lengths",
        ),
        (
            vec![
                "fk",
                "--all",
                "--lengths",
                "0.7,0.7,0.7,0.7",
                "--guess",
                "0,0.7,0,0",
            ],
            "--guess",
        ),
        (vec!["holes", "tr1", "--suggest", "--certify"], "--certify"),
        (vec!["check", &fast], "shorter than"),
        (
            vec![
                "fk",
                "--lengths",
                "0.707107,0.745754,0.755178,0.715891",
                "--guess",
                "0,-0.7,0,0",
            ],
            "below the base",
        ),
        (
            vec!["plot", "map", "tr1", "--grid", "0", "--out", "/tmp/x.svg"],
            "--grid",
        ),
        // A radius near zero would be singular everywhere, its forces undefined at every sample.
        (
            vec!["check", "tr1", "--set", "Rm=1e-300"],
            "geometry r1: platform radius must be at least 1 mm, got 1e-300 m",
        ),
        // A global option given before the command and again after it: refused, not the later
        // kept unseen.
        (
            vec!["--set", "R=0.3", "check", "tr1", "--set", "R1=0.2"],
            "--set is given twice",
        ),
        (
            vec!["--geometry", "cf0", "check", "tr1", "--geometry=cf2"],
            "--geometry is given twice",
        ),
        // An option the kind does not draw from is refused, not ignored.
        (
            vec!["plot", "det", "tr1", "--tolerance", "1,0.5", "--out", "/tmp/x.svg"],
            "--tolerance is not used by `pkm plot`: a figure draws the nominal build",
        ),
        (
            vec![
                "plot",
                "det",
                "tr1",
                "--wrench-box",
                "5,5,5,0,0,0",
                "--out",
                "/tmp/x.svg",
            ],
            "--wrench-box is used by `pkm plot forces` and `pkm plot power` only, not by `pkm plot det`",
        ),
        (
            vec!["plot", "lengths", "tr1", "--payload", "--out", "/tmp/x.svg"],
            "--payload is used by `pkm plot forces`",
        ),
        // Every command that is a question prints its request: track too.
        (
            vec!["track", "tr9", "--print-request"],
            "TRAJ: 'tr9' is neither a built-in trajectory",
        ),
        (
            vec!["plot", "det", "tr1", "--out", "/tmp/x.svg", "--print-request"],
            "not a question the server answers (pose, fk, check",
        ),
        // A number that JSON cannot hold is refused, never printed as null.
        (
            vec!["check", "tr1", "--from", "nan", "--print-request"],
            "--from/--to: must be a time of at least 0 s",
        ),
        (
            vec![
                "optimize",
                "tr1",
                "--bounds",
                "nan:1,0:1,0:1,0:1,0:1,0:1,0:1",
                "--print-request",
            ],
            "--bounds: variable 1: a bound is two finite numbers",
        ),
        (
            vec!["check", "tr9", "--print-request"],
            "TRAJ: 'tr9' is neither a built-in trajectory",
        ),
        (
            vec!["check", "tr1", "--dt", "100", "--print-request"],
            "--dt: must be at most the 10 s checked",
        ),
        (
            vec!["optimize", "tr1", "--starts", "2", "--dt", "100"],
            "--dt: must be at most tr1's 10 s",
        ),
        // A sample count is held to the hole search's bounds on its step, as --dt is.
        (
            vec!["holes", "tr1", "--no-continuous", "--samples", "2"],
            "--samples: a hole search's step must be between 0.0001 and 1 s (10 s on tr1)",
        ),
        (
            vec!["plot", "det", "tr1", "--min-ots-deg", "5", "--out", "/tmp/x.svg"],
            "--min-ots-deg is not used by `pkm plot`",
        ),
        (
            vec!["plot", "ots", "tr1", "--profile", "lab", "--out", "/tmp/x.svg"],
            "--profile is used by `pkm plot forces` and `pkm plot angles` only",
        ),
        (
            vec!["plot", "layout", "--at", "1", "--out", "/tmp/x.svg"],
            "--at gives instants of an exercise",
        ),
        (
            vec!["plot", "layout", "tr1", "--dt", "0.1", "--out", "/tmp/x.svg"],
            "--dt is not used by `pkm plot layout`",
        ),
        (
            vec!["--geometry", "cf1", "schema"],
            "--geometry is not used by `pkm schema`: it reads no layout",
        ),
        // A request printed is one a run would take: its layout changes are checked, and named
        // as they were given (R, not the R1 it sets).
        (
            vec!["check", "tr1", "--set", "R=-0.3", "--print-request"],
            "--set: R=-0.3: geometry R1: base radius must be at least 1 mm",
        ),
        (
            vec!["check", "tr1", "--set", "R=0.3,betaFD=90"],
            "--set: betaFD=90: geometry beta2: 90 rad is outside ±2π",
        ),
        (
            vec![
                "plot",
                "det",
                "tr1",
                "--index",
                "ots",
                "--out",
                "/tmp/x.svg",
            ],
            "--index is used by `pkm plot map` only, not by `pkm plot det`",
        ),
        (
            vec!["plot", "forces", "tr1", "--at", "1", "--out", "/tmp/x.svg"],
            "--at is used by `pkm plot layout` only",
        ),
        (
            vec!["plot", "holes", "tr1", "--out", "/tmp/x.svg"],
            "an exercise, --compare and --joint-limits are not used",
        ),
        (
            vec!["plot", "holes", "--set", "R=0.3", "--out", "/tmp/x.svg"],
            "--set is not used by `pkm plot holes`",
        ),
        (
            vec![
                "plot",
                "map",
                "tr1",
                "--grid",
                "100000",
                "--out",
                "/tmp/x.svg",
            ],
            "--grid",
        ),
        (vec!["check", "tr1", "--dt", "-0.01"], "--dt"),
        (
            vec!["export", "tr1", "--rate", "-100", "--out", "/tmp/pkm-x"],
            "--rate",
        ),
        (
            vec!["check", "tr1", "--joint-limits", "-10,20,30,40"],
            "joint limits",
        ),
        (vec!["check", "--cart", &nul], "\\u{0}"),
        (
            vec!["fk", "--lengths", "0.7,0.7,0.7,0.7", "--out", "/tmp/f.txt"],
            "--qinde",
        ),
    ];
    for (args, needle) in &rows {
        let out = pkm(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "pkm {args:?}: {err}");
        assert!(!err.contains("panicked"), "pkm {args:?}: {err}");
        assert!(
            err.contains(needle),
            "pkm {args:?}: stderr lacks '{needle}': {err}"
        );
    }
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_first_number() {
    let bom = temp(
        "bom.txt",
        "\u{feff}0.0 0.72 0 0\n0.001 0.72 0 0\n0.002 0.72 0 0\n".as_bytes(),
    );
    let out = pkm(&["check", "--cart", &bom, "--geometry", "cf1"]);
    assert!(
        matches!(out.status.code(), Some(0) | Some(1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_closed_or_full_standard_output_ends_quietly() {
    for args in [
        vec!["traj", "show", "tr1"],
        vec!["check", "tr1", "--json"],
        vec!["pose", "--pose", "0,0.7,0,0", "--json"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_pkm"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            matches!(out.status.code(), Some(0) | Some(1)),
            "{args:?}: {err}"
        );
    }
    if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
        let out = Command::new(env!("CARGO_BIN_EXE_pkm"))
            .args(["pose", "--pose", "0,0.7,0,0", "--json"])
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("stdout: cannot write") && !err.contains("panicked"),
            "{err}"
        );
    }
}

#[test]
fn the_readmes_trajectory_example_is_a_valid_file() {
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../GUIDE.md"),
    )
    .unwrap();
    let at = readme
        .find("name = \"my-exercise\"")
        .expect("the example is in GUIDE.md");
    let start = readme[..at].rfind("```toml").unwrap() + "```toml".len();
    let end = start + readme[start..].find("```").unwrap();
    let text: String = readme[start..end]
        .lines()
        .map(|l| l.trim_start())
        .collect::<Vec<_>>()
        .join("\n");
    let file = temp("readme-example.toml", text.as_bytes());
    let out = pkm(&["traj", "show", &file]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
