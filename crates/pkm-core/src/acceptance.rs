//! The one acceptance gate: when a layout may be used for an exercise.
//!
//! A layout is **usable** when every test that was asked for passes: the nominal build (the
//! dense check, and for a design also its via points), every build within a tolerance (when one
//! is given), and the interval certificate (when one is asked for). Every verdict of the
//! library — a check, a design, a hole search's best layout, a certificate — and with it every
//! exit code and every `usable`/`feasible`/`certified` flag of the front ends comes from
//! [`Acceptance::usable`]; a negative answer carries its [`Reason`].

use crate::certify::Certificate;
use crate::check::{CheckReport, ToleranceReport};
use serde::{Deserialize, Serialize};

/// Which test a layout failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// The nominal build: its via points or its dense check.
    Nominal,
    /// A build within the tolerance.
    Build,
    /// The interval certificate (a violation proven, or a stretch left undecided).
    Certificate,
}

/// Why a layout is not usable: the test, the binding constraint, its limb and time, the build
/// (for a build failure), and the same in words.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Reason {
    /// The test that failed.
    pub kind: Stage,
    /// The binding constraint, as people read it.
    pub constraint: String,
    /// Its limb (1-4), when it is about one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limb: Option<usize>,
    /// When (s); for a certificate, the start of the failing interval.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t: Option<f64>,
    /// The failing build's deviation from the nominal layout, the 11 numbers (m, rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build: Option<[f64; 11]>,
    /// One line for a person.
    pub text: String,
}

/// The gate's answer in one word, as a status enum (what `usable` and the exit code say, and
/// which test stopped a layout that is not usable).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every test asked for passed.
    Usable,
    /// The nominal build fails (via points or dense grid); also the verdict when no test ran.
    #[default]
    Infeasible,
    /// The nominal build passes, a build within the tolerance does not.
    NotRobust,
    /// The sampled tests pass, the interval certificate does not hold.
    NotCertified,
}

/// The tests a layout went through; `None` where a test was not asked for.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
pub struct Acceptance {
    /// The nominal build passes (via points and dense check).
    pub nominal: Option<bool>,
    /// Every build within the tolerance passes.
    pub builds: Option<bool>,
    /// The interval certificate holds.
    pub certified: Option<bool>,
}

impl Acceptance {
    /// The tests of a dense check: its nominal verdict and its builds, when it checked them.
    pub fn of_check(report: &CheckReport) -> Acceptance {
        Acceptance {
            nominal: Some(report.feasible),
            builds: report.tolerance.as_ref().map(|t| t.robust),
            certified: None,
        }
    }

    /// The test of a certificate alone.
    pub fn of_certificate(certificate: &Certificate) -> Acceptance {
        Acceptance {
            certified: Some(certificate.certified),
            ..Acceptance::default()
        }
    }

    /// These tests, with the builds' verdict of `tolerance` when one was checked.
    pub fn with_builds(self, tolerance: Option<&ToleranceReport>) -> Acceptance {
        Acceptance {
            builds: tolerance.map(|t| t.robust).or(self.builds),
            ..self
        }
    }

    /// These tests, with a certificate's verdict when one was asked for.
    pub fn with_certificate(self, certificate: Option<&Certificate>) -> Acceptance {
        Acceptance {
            certified: certificate.map(|c| c.certified).or(self.certified),
            ..self
        }
    }

    /// The gate: at least one test ran and none failed.
    pub fn usable(&self) -> bool {
        let tests = [self.nominal, self.builds, self.certified];
        tests.iter().any(Option::is_some) && !tests.contains(&Some(false))
    }

    /// The first test that failed, in the order nominal, builds, certificate.
    pub fn failed_stage(&self) -> Option<Stage> {
        if self.nominal == Some(false) {
            Some(Stage::Nominal)
        } else if self.builds == Some(false) {
            Some(Stage::Build)
        } else if self.certified == Some(false) {
            Some(Stage::Certificate)
        } else {
            None
        }
    }

    /// The verdict in one word.
    pub fn verdict(&self) -> Verdict {
        match self.failed_stage() {
            None if self.usable() => Verdict::Usable,
            None | Some(Stage::Nominal) => Verdict::Infeasible,
            Some(Stage::Build) => Verdict::NotRobust,
            Some(Stage::Certificate) => Verdict::NotCertified,
        }
    }

    /// The exit code of a command answering with this verdict: 0 usable, 1 not.
    pub fn exit_code(&self) -> i32 {
        if self.usable() {
            0
        } else {
            1
        }
    }
}

/// The reason of a failed build test: the worst build's binding constraint.
pub fn build_reason(t: &ToleranceReport) -> Reason {
    Reason {
        kind: Stage::Build,
        constraint: t.worst.constraint.describe(),
        limb: t.worst.constraint.limb(),
        t: Some(t.worst.t),
        build: Some(t.worst.deviation),
        text: format!(
            "{} at t = {:.2} s in a build within ±{} mm / ±{}° (value {:.3e})",
            t.worst.constraint, t.worst.t, t.mm, t.deg, t.worst.value
        ),
    }
}

/// The reason of a refused certificate: its first failure.
pub fn certificate_reason(c: &Certificate) -> Reason {
    match c.failures.first() {
        Some(f) => Reason {
            kind: Stage::Certificate,
            constraint: f.constraint.describe(),
            limb: f.limb,
            t: Some(f.t[0]),
            build: None,
            text: format!("not certified: {}", f.describe()),
        },
        None => Reason {
            kind: Stage::Certificate,
            constraint: String::new(),
            limb: None,
            t: None,
            build: None,
            text: "not certified".into(),
        },
    }
}

/// The reason of a failed dense check: its first difficulty in time (a det Φx sign change, a
/// stroke, a joint angle, a floor or a force cap), with its limb and time.
pub fn check_reason(report: &CheckReport) -> Option<Reason> {
    if report.feasible {
        return None;
    }
    let nominal = |constraint: String, limb: Option<usize>, t: f64, text: String| Reason {
        kind: Stage::Nominal,
        constraint,
        limb,
        t: Some(t),
        build: None,
        text,
    };
    let mut found: Vec<Reason> = Vec::new();
    if let Some(c) = report.crossings.first() {
        found.push(nominal(
            "det Φx keeps its sign".into(),
            None,
            c.t,
            format!("det Φx changes sign at t = {:.2} s", c.t),
        ));
    }
    for v in &report.stroke_violations {
        found.push(nominal(
            format!("limb {} stroke", v.limb),
            Some(v.limb),
            v.first_t,
            format!(
                "limb {} leaves its stroke from t = {:.2} s (by up to {:.2} mm)",
                v.limb, v.first_t, v.worst_excess_mm
            ),
        ));
    }
    for v in &report.angle_violations {
        found.push(nominal(
            format!("limb {} joint angle", v.limb),
            Some(v.limb),
            v.first_t,
            format!(
                "limb {} joint angle beyond {}° from t = {:.2} s (up to {:.2}°)",
                v.limb, v.limit_deg, v.first_t, v.worst_angle_deg
            ),
        ));
    }
    for v in &report.limit_violations {
        found.push(nominal(
            v.constraint.describe(),
            v.constraint.limb(),
            v.first_t,
            format!("{} from t = {:.2} s", v.constraint, v.first_t),
        ));
    }
    let first = found
        .into_iter()
        .min_by(|a, b| a.t.unwrap_or(0.0).total_cmp(&b.t.unwrap_or(0.0)));
    Some(first.unwrap_or_else(|| {
        let c = report.violated.first();
        Reason {
            kind: Stage::Nominal,
            constraint: c.map(|c| c.describe()).unwrap_or_default(),
            limb: c.and_then(|c| c.limb()),
            t: None,
            build: None,
            text: format!(
                "infeasible: {}",
                report
                    .difficulties
                    .iter()
                    .map(|d| d.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }))
}

/// The reason a check with builds is not usable: the nominal check's, else the worst build's.
pub fn check_with_builds_reason(report: &CheckReport) -> Option<Reason> {
    match Acceptance::of_check(report).failed_stage()? {
        Stage::Nominal => check_reason(report),
        _ => report.tolerance.as_ref().map(build_reason),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_verdict_names_the_first_failed_test() {
        let pass = Some(true);
        let fail = Some(false);
        let gate = |nominal, builds, certified| Acceptance {
            nominal,
            builds,
            certified,
        };
        assert_eq!(Acceptance::default().verdict(), Verdict::Infeasible);
        assert_eq!(gate(pass, None, None).verdict(), Verdict::Usable);
        assert_eq!(gate(pass, pass, pass).verdict(), Verdict::Usable);
        assert_eq!(gate(fail, fail, fail).verdict(), Verdict::Infeasible);
        assert_eq!(gate(pass, fail, fail).verdict(), Verdict::NotRobust);
        assert_eq!(gate(pass, pass, fail).verdict(), Verdict::NotCertified);
        assert_eq!(gate(None, None, fail).verdict(), Verdict::NotCertified);
        for g in [gate(pass, fail, None), gate(pass, pass, pass)] {
            assert_eq!(g.verdict() == Verdict::Usable, g.usable());
        }
        assert_eq!(
            serde_json::to_value(Verdict::NotRobust).unwrap(),
            "not_robust"
        );
    }

    #[test]
    fn the_gate_passes_only_when_every_test_asked_for_passes() {
        let none = Acceptance::default();
        assert!(!none.usable(), "no test ran: nothing is accepted");
        for nominal in [None, Some(false), Some(true)] {
            for builds in [None, Some(false), Some(true)] {
                for certified in [None, Some(false), Some(true)] {
                    let a = Acceptance {
                        nominal,
                        builds,
                        certified,
                    };
                    let any = nominal.is_some() || builds.is_some() || certified.is_some();
                    let ok =
                        nominal != Some(false) && builds != Some(false) && certified != Some(false);
                    assert_eq!(a.usable(), any && ok, "{a:?}");
                    assert_eq!(a.exit_code(), if any && ok { 0 } else { 1 });
                    assert_eq!(a.failed_stage().is_some(), !ok, "{a:?}");
                }
            }
        }
        let a = Acceptance {
            nominal: Some(false),
            builds: Some(false),
            certified: Some(false),
        };
        assert_eq!(a.failed_stage(), Some(Stage::Nominal));
    }
}
