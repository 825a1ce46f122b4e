//! The questions answered with files or a page, beside the core's
//! ([`pkm_core::request::CORE_QUESTIONS`]): `export` (the lab controller's files, their
//! contents in the answer: nothing is written) and `report` (the HTML page of `pkm report`).
//! [`ALL_QUESTIONS`] lists every question the front ends offer.

use crate::export::{add_controller_config, export_contents, file_stem, ExportOutcome};
use pkm_core::error::Result;
use pkm_core::request::{
    listed, AnyQuestion, ExportRequest, Question, ReportRequest, RunContext, CORE_QUESTIONS,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// `export` as a question: [`ExportRequest`], answered with the files' contents.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(transparent)]
pub struct ExportQuestion(pub ExportRequest);

/// What `export` answers: `pkm export --json`'s outcome (file names without a folder) and the
/// files' texts by name, for a download.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ExportContents {
    /// The outcome.
    #[serde(flatten)]
    pub outcome: ExportOutcome,
    /// Each file's text by its name (none when the layout cannot run the exercise).
    pub files: BTreeMap<String, String>,
}

impl Question for ExportQuestion {
    const NAME: &'static str = "export";
    const SUMMARY: &'static str =
        "The lab controller's files for an exercise on a layout, checked \
                                   as the controller replays them";
    type Answer = ExportContents;

    fn validate(&self) -> Result<()> {
        self.0.validate()
    }

    fn compute(&self, _cx: &RunContext) -> Result<ExportContents> {
        let p = self.0.prepare()?;
        let name = file_stem(
            &p.name
                .clone()
                .unwrap_or_else(|| format!("{}_{}", p.trajectory.name(), p.model.label())),
        );
        let (mut outcome, mut files) = export_contents(
            &p.model,
            &p.trajectory,
            p.rate_hz,
            &p.options,
            p.tolerance.as_ref(),
            Path::new(""),
            &name,
        )?;
        if p.controller_config && outcome.reason.is_none() {
            add_controller_config(&mut outcome, &mut files, &p.model, Path::new(""), &name)?;
        }
        let files = files
            .into_iter()
            .map(|(path, bytes)| {
                (
                    path.display().to_string(),
                    String::from_utf8_lossy(&bytes).into_owned(),
                )
            })
            .collect();
        Ok(ExportContents { outcome, files })
    }
}

/// `report` as a question: [`ReportRequest`], answered with the page.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(transparent)]
pub struct ReportQuestion(pub ReportRequest);

/// What `report` answers: the HTML page `pkm report` writes, its figures inline.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ReportPage {
    /// The page.
    pub html: String,
}

impl Question for ReportQuestion {
    const NAME: &'static str = "report";
    const SUMMARY: &'static str = "The HTML report of exercises on a layout (and a compared one)";
    type Answer = ReportPage;

    fn validate(&self) -> Result<()> {
        self.0.validate()
    }

    fn compute(&self, cx: &RunContext) -> Result<ReportPage> {
        let (model, exercises, options) = self.0.prepare()?;
        let n = exercises.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let report = crate::sections::exercises_report(
            &self.0.layouts(&model)?,
            &exercises,
            &options,
            &|| {
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                cx.progress(k, n)
            },
        )?;
        Ok(ReportPage {
            html: crate::html::render(&report),
        })
    }
}

/// Every question the front ends offer, in the order `/api/info` lists them.
pub static ALL_QUESTIONS: [&dyn AnyQuestion; 16] = [
    CORE_QUESTIONS[0],
    CORE_QUESTIONS[1],
    CORE_QUESTIONS[2],
    CORE_QUESTIONS[3],
    CORE_QUESTIONS[4],
    CORE_QUESTIONS[5],
    CORE_QUESTIONS[6],
    &listed::<ExportQuestion>(),
    CORE_QUESTIONS[7],
    CORE_QUESTIONS[8],
    CORE_QUESTIONS[9],
    CORE_QUESTIONS[10],
    CORE_QUESTIONS[11],
    CORE_QUESTIONS[12],
    CORE_QUESTIONS[13],
    &listed::<ReportQuestion>(),
];

/// The JSON Schema document of every question (`GET /api/schema`, `pkm schema`): an object
/// keyed by question name, each `{summary, long, request, answer}` with the request's and the
/// answer's JSON Schema (draft 2020-12), derived from the very types that parse and answer.
pub fn schema_document() -> serde_json::Value {
    static DOCUMENT: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    DOCUMENT
        .get_or_init(|| {
            serde_json::Value::Object(
                ALL_QUESTIONS
                    .iter()
                    .map(|q| {
                        (
                            q.name().to_string(),
                            serde_json::json!({
                                "summary": q.summary(),
                                "long": q.long(),
                                "request": q.request_schema(),
                                "answer": q.answer_schema(),
                            }),
                        )
                    })
                    .collect(),
            )
        })
        .clone()
}

/// The question named `name`.
pub fn question(name: &str) -> Option<&'static dyn AnyQuestion> {
    ALL_QUESTIONS.iter().copied().find(|q| q.name() == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_question_once_and_the_core_list_whole() {
        let mut names: Vec<_> = ALL_QUESTIONS.iter().map(|q| q.name()).collect();
        for q in CORE_QUESTIONS {
            assert!(names.contains(&q.name()), "{} is not listed", q.name());
        }
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL_QUESTIONS.len());
        assert!(question("export").is_some() && question("nope").is_none());
    }

    /// Every property name of every schema, requests and answers.
    fn keys(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(o) => {
                if let Some(p) = o.get("properties").and_then(|p| p.as_object()) {
                    out.extend(p.keys().cloned());
                }
                o.values().for_each(|x| keys(x, out));
            }
            serde_json::Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
            _ => {}
        }
    }

    #[test]
    fn every_key_of_a_quantity_ends_in_its_unit_as_si_writes_it() {
        let mut all = Vec::new();
        keys(&schema_document(), &mut all);
        assert!(all.len() > 1000, "{} keys", all.len());
        // The symbol's case kept: newtons are N, never n; N·m is N_m.
        let miswritten: Vec<&String> = all
            .iter()
            .filter(|k| {
                ["_n", "_nm", "_n2", "_n_m", "_n_s_per_m", "_Nm"]
                    .iter()
                    .any(|s| k.ends_with(s))
                    || k.contains("_n_") && !k.starts_with("max_n")
                    || k.contains("_Nm")
            })
            .collect();
        assert!(miswritten.is_empty(), "{miswritten:?}");
        // The request keys of one unit carry it, as the answers do.
        let doc = schema_document();
        let defs = |q: &str, def: &str| doc[q]["request"]["$defs"][def]["properties"].clone();
        for (def, key) in [
            ("LoadSpec", "force_N"),
            ("LoadSpec", "torque_N_m"),
            ("LoadSpec", "point_m"),
            ("SamplingSpec", "dt_s"),
            ("SamplingSpec", "from_s"),
            ("SamplingSpec", "to_s"),
            ("LimitsSpec", "max_force_N"),
        ] {
            assert!(defs("check", def)[key].is_object(), "{def}.{key}");
        }
        assert!(doc["fk"]["request"]["properties"]["lengths_m"].is_object());
        for gone in ["force", "torque", "point"] {
            assert!(defs("check", "LoadSpec")[gone].is_null(), "{gone}");
        }
    }

    #[test]
    fn every_questions_fields_are_its_schemas_root_properties() {
        let doc = schema_document();
        for q in ALL_QUESTIONS {
            let request = &doc[q.name()]["request"];
            let props = request["properties"].as_object();
            assert!(
                props.is_some_and(|p| !p.is_empty()),
                "{}: no properties at the root",
                q.name()
            );
            assert!(request.get("$ref").is_none(), "{}", q.name());
            assert!(doc[q.name()]["answer"].is_object(), "{}", q.name());
        }
        // The wrappers show the request they wrap: export's rate, report's exercises.
        assert!(doc["export"]["request"]["properties"]["rate_hz"].is_object());
        assert!(doc["report"]["request"]["properties"]["exercises"].is_object());
        // Defaults and descriptions come from the types: check's tolerance is under limits.
        let limits = &doc["check"]["request"]["$defs"]["LimitsSpec"]["properties"];
        assert!(limits["tolerance"]["description"]
            .as_str()
            .is_some_and(|d| d.contains("mm")));
        assert_eq!(
            doc["optimize"]["request"]["properties"]["starts"]["default"],
            160
        );
    }
}
