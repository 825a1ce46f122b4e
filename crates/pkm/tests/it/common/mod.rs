//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The lab's reference files, `../shared/data/upv-lab/` beside the repository (or
/// `$PKM_LAB_DATA`). `None` (with a printed notice) when absent outside CI; in CI a missing
/// directory fails the test.
pub fn lab_file(name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("PKM_LAB_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/upv-lab")
        });
    let path = dir.join(name);
    if path.exists() {
        return Some(path);
    }
    if std::env::var_os("CI").is_some() {
        panic!("lab file {} is missing in CI", path.display());
    }
    eprintln!("notice: skipping, lab file {} is absent", path.display());
    None
}

/// Run the `pkm` binary.
pub fn pkm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pkm"))
        .args(args)
        .output()
        .expect("the pkm binary runs")
}

/// Run `pkm` and parse its stdout as JSON, asserting the exit code.
pub fn pkm_json(args: &[&str], code: i32) -> serde_json::Value {
    let out = pkm(args);
    assert_eq!(
        out.status.code(),
        Some(code),
        "pkm {args:?}: stderr {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "pkm {args:?}: not JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// Run `pkm`, expecting failure with `code` and a one-line stderr containing `needle`.
pub fn pkm_fails(args: &[&str], code: i32, needle: &str) {
    let out = pkm(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "pkm {args:?}: stderr {err}");
    assert!(
        err.contains(needle),
        "pkm {args:?}: stderr lacks '{needle}': {err}"
    );
    assert!(!err.contains("panicked"), "pkm {args:?} panicked: {err}");
}

/// The `--geometry-values` argument for a JSON `geometry` array (the 11 numbers).
pub fn geometry_values(v: &serde_json::Value) -> String {
    v.as_array()
        .expect("a geometry array")
        .iter()
        .map(|x| format!("{}", x.as_f64().expect("a number")))
        .collect::<Vec<_>>()
        .join(",")
}
