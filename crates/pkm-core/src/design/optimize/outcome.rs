//! What an optimization answers: the layout, its verdicts and the evidence behind them.

use crate::acceptance::{build_reason, certificate_reason, Acceptance, Reason, Stage, Verdict};
use crate::certify::Certificate;
use crate::check::{CheckReport, MarginsAchieved, ToleranceReport};
use crate::design::problem::Objective;
use crate::design::solver::{SolveStatus, SolverKind};
use crate::design::space::DesignSpace;
use crate::feasibility::Constraint;
use crate::robot::{Geometry, NamedDesign};
use serde::{Deserialize, Serialize};

/// A violated constraint of the best attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(into = "ViolationJson", from = "ViolationJson")]
pub struct Violation {
    /// Time of the constraint point (s).
    pub t: f64,
    /// What is violated.
    pub constraint: Constraint,
    /// The constraint's value (negative: violated), in its normalized units.
    pub value: f64,
}

/// JSON shape of a violation: `constraint` is the description people read, `constraint_kind`
/// the typed kind programs read.
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
struct ViolationJson {
    t: f64,
    constraint: String,
    constraint_kind: Constraint,
    value: f64,
}

impl From<Violation> for ViolationJson {
    fn from(v: Violation) -> Self {
        ViolationJson {
            t: v.t,
            constraint: v.constraint.describe(),
            constraint_kind: v.constraint,
            value: v.value,
        }
    }
}

impl From<ViolationJson> for Violation {
    fn from(v: ViolationJson) -> Self {
        Violation {
            t: v.t,
            constraint: v.constraint_kind,
            value: v.value,
        }
    }
}

/// How sure an answer is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Confidence {
    /// Local solves run to convergence that ended feasible.
    pub local_answers: usize,
    /// Distinct ones among them (apart by more than 1 % of a variable's range).
    pub distinct_optima: usize,
    /// How many of them reached the best objective (within 0.1 %).
    pub reached_best: usize,
    /// Variables of the answer at a bound, e.g. `R at its upper bound 0.5`.
    pub active_bounds: Vec<String>,
}

/// A distinct layout near the best.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Alternative {
    /// The layout (its 11 numbers).
    pub geometry: Geometry,
    /// Its design vector.
    pub x: Vec<f64>,
    /// Its objective (N²).
    #[serde(rename = "objective_N2")]
    pub objective_n2: f64,
    /// How far above the best objective (%).
    pub above_best_percent: f64,
    /// Its largest difference from the best layout: lengths (mm) and angles (deg).
    pub differs_by: [f64; 2],
    /// The margins it keeps on the dense grid.
    pub margins: MarginsAchieved,
}

/// Answers over several seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SeedSpread {
    /// The seeds run.
    pub seeds: Vec<u32>,
    /// The objective each reached (N²; infinite where none was usable).
    #[serde(rename = "objectives_N2")]
    pub objectives_n2: Vec<f64>,
    /// (largest − smallest) / smallest over the usable ones (%).
    pub spread_percent: f64,
}

/// The outcome of [`crate::design::optimize()`]. Its JSON adds what the gate derives from it:
/// `usable`, `verdict`, `reason` ([`OptimizeOutcome::failure`]) and `margins` (the check's);
/// they are read back as computed, never stored.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
#[serde(remote = "Self")]
#[schemars(transform = with_the_gate_s_fields)]
pub struct OptimizeOutcome {
    /// The exercise's name.
    pub exercise: String,
    /// Feasible at the via points (the paper's criterion).
    pub feasible: bool,
    /// Feasible on the dense grid too (`pkm check`'s verdict).
    pub dense_feasible: bool,
    /// Objective Σ F² over the via points (N²), at the nominal wrench, whatever was minimized.
    #[serde(rename = "objective_N2")]
    pub objective_n2: f64,
    /// What was minimized.
    #[serde(default)]
    pub objective: Objective,
    /// Its value at the answer, in its unit ([`Objective::unit`]): Σ F² (N²); the smooth
    /// maximum of the (worst-case) forces (N); or that of force − capacity (N: the negative of
    /// the smallest headroom).
    #[serde(default)]
    pub objective_value: f64,
    /// The free design vector (m, rad), in the order of `variables`.
    pub x: Vec<f64>,
    /// Names of the free variables.
    pub variables: Vec<String>,
    /// The design space searched.
    pub space: DesignSpace,
    /// The layout (serialized as its 11 numbers, m and rad).
    pub geometry: Geometry,
    /// The layout as the paper's 7 variables, when it is in that family.
    pub design: Option<NamedDesign>,
    /// Starts tried.
    pub starts: usize,
    /// Index of the start that gave the answer (0 = the start layout).
    pub start_index: usize,
    /// Problem evaluations, all starts and rounds.
    pub evaluations: usize,
    /// Wall-clock time (s).
    pub seconds: f64,
    /// How the local solve of the answer ended.
    pub status: SolveStatus,
    /// Dense verification rounds run.
    pub dense_rounds: usize,
    /// Dense samples added to the constraint set (s).
    pub added_times: Vec<f64>,
    /// Violated constraints of the returned design (empty when feasible at the via points and
    /// the added points).
    pub violations: Vec<Violation>,
    /// The dense check of the returned design.
    pub check: CheckReport,
    /// Its builds within the tolerance, when one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceReport>,
    /// The interval certificate of the answer, when one was asked for
    /// ([`crate::design::VerificationSettings::certify`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// How sure the answer is: the local answers behind it.
    pub confidence: Confidence,
    /// Distinct layouts within a few percent of the best, each dense-feasible.
    pub alternatives: Vec<Alternative>,
    /// The spread over seeds, when several were run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<SeedSpread>,
    /// The solver used.
    pub solver: SolverKind,
    /// The paper's set-up (one start, via-point constraints only): its nominal test is the via
    /// points alone.
    #[serde(default)]
    pub paper: bool,
}

impl OptimizeOutcome {
    /// The tests the answer went through: via points and dense grid (the via points alone in
    /// the paper's set-up), the builds within the tolerance, the certificate.
    pub fn acceptance(&self) -> Acceptance {
        Acceptance {
            nominal: Some(self.feasible && (self.paper || self.dense_feasible)),
            builds: self.tolerance.as_ref().map(|t| t.robust),
            certified: self.certificate.as_ref().map(|c| c.certified),
        }
    }

    /// Feasible at the via points and on the dense grid, robust to the tolerance and certified
    /// when those were asked for: a layout that can be used ([`Acceptance::usable`]).
    pub fn usable(&self) -> bool {
        self.acceptance().usable()
    }

    /// The gate's verdict in one word: `usable`, `infeasible`, `not_robust` or `not_certified`.
    pub fn verdict(&self) -> Verdict {
        self.acceptance().verdict()
    }

    /// The margins the design keeps on the dense grid (its check's).
    pub fn margins(&self) -> &MarginsAchieved {
        &self.check.margins
    }

    /// Why the answer is not usable, structured: the first failing test's binding constraint.
    pub fn failure(&self) -> Option<Reason> {
        match self.acceptance().failed_stage()? {
            Stage::Nominal => {
                if let Some(v) = self.violations.first() {
                    return Some(Reason {
                        kind: Stage::Nominal,
                        constraint: v.constraint.describe(),
                        limb: v.constraint.limb(),
                        t: Some(v.t),
                        build: None,
                        text: format!("{} at t = {:.2} s", v.constraint, v.t),
                    });
                }
                let c = self.check.violated.first();
                Some(Reason {
                    kind: Stage::Nominal,
                    constraint: c.map(|c| c.describe()).unwrap_or_default(),
                    limb: c.and_then(|c| c.limb()),
                    t: None,
                    build: None,
                    text: match c {
                        Some(c) => format!("{c} on the dense grid"),
                        None => "infeasible on the dense grid".into(),
                    },
                })
            }
            Stage::Build => self.tolerance.as_ref().map(build_reason),
            Stage::Certificate => self.certificate.as_ref().map(certificate_reason),
        }
    }

    /// What stands in the way, for a person: the binding constraint (kind, limb, time) of the
    /// best attempt, or of its worst build; `None` when usable.
    pub fn binding(&self) -> Option<String> {
        self.failure().map(|r| r.text)
    }
}

/// The JSON of an outcome: its fields and the gate's, derived when written.
#[derive(Serialize)]
struct Judged<'a> {
    #[serde(flatten, with = "OptimizeOutcome")]
    outcome: &'a OptimizeOutcome,
    margins: &'a MarginsAchieved,
    usable: bool,
    verdict: Verdict,
    #[serde(skip_serializing_if = "Option::is_none")]
    reason: Option<Reason>,
}

impl Serialize for OptimizeOutcome {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Judged {
            outcome: self,
            margins: self.margins(),
            usable: self.usable(),
            verdict: self.verdict(),
            reason: self.failure(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for OptimizeOutcome {
    /// The gate's fields in the JSON are ignored: they are derived again.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        OptimizeOutcome::deserialize(d)
    }
}

/// The schema of [`Judged`]: the outcome's fields and the gate's (inlined: a transform has no
/// generator to refer to definitions with).
fn with_the_gate_s_fields(schema: &mut schemars::Schema) {
    fn inline<T: schemars::JsonSchema>(description: &str) -> serde_json::Value {
        let mut v = schemars::generate::SchemaSettings::draft2020_12()
            .with(|s| s.inline_subschemas = true)
            .into_generator()
            .into_root_schema_for::<T>()
            .to_value();
        if let Some(o) = v.as_object_mut() {
            o.remove("$schema");
            o.insert("description".into(), description.into());
        }
        v
    }
    let fields = [
        (
            "margins",
            inline::<MarginsAchieved>("The margins the design keeps (as in `check`)."),
            true,
        ),
        (
            "usable",
            serde_json::json!({"type": "boolean", "description":
                "The acceptance gate's verdict: what the exit code says."}),
            true,
        ),
        (
            "verdict",
            inline::<Verdict>(
                "The gate's verdict in one word: `usable`, `infeasible`, `not_robust` or \
                 `not_certified`.",
            ),
            true,
        ),
        (
            "reason",
            inline::<Reason>("Why the answer is not usable (absent when it is)."),
            false,
        ),
    ];
    if let Some(props) = schema
        .get_mut("properties")
        .and_then(serde_json::Value::as_object_mut)
    {
        for (name, s, _) in &fields {
            props.insert((*name).into(), s.clone());
        }
    }
    if let Some(req) = schema
        .get_mut("required")
        .and_then(serde_json::Value::as_array_mut)
    {
        for (name, _, required) in &fields {
            if *required {
                req.push((*name).into());
            }
        }
    }
}
