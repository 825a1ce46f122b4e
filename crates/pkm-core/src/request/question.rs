//! The one interface every request answers through: [`Question`], run with a [`RunContext`]
//! that carries its progress (`{stage, done, total}`), its notes and its own cancel token.
//!
//! Front ends derive from it rather than restating it: the server's routes, its list of
//! questions, its long/quick split, `/api/info` and `/api/schema` come from
//! [`Question::NAME`], [`Question::LONG`], [`Question::SUMMARY`] and the request's JSON Schema;
//! the command line's bars and Python's progress callbacks read the same [`Progress`].
//!
//! ```
//! use pkm_core::request::{CheckRequest, Progress, Question, RunContext};
//!
//! # fn main() -> pkm_core::Result<()> {
//! let request: CheckRequest =
//!     pkm_core::request::from_json(br#"{"model": {"geometry": "cf1"}, "exercise": {"name": "tr1"}}"#)?;
//! let last = std::sync::Mutex::new(None);
//! let on_progress = |p: Progress| *last.lock().unwrap() = Some((p.done, p.total));
//! let answer = request.run(&RunContext::new().on_progress(&on_progress))?;
//! assert!(answer.usable);
//! let (done, total) = last.lock().unwrap().unwrap();
//! assert_eq!(done, total);
//! # Ok(())
//! # }
//! ```

use crate::error::{Error, RequestError, Result};
use crate::interrupt::{run_cancellable, CancelToken};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::marker::PhantomData;

/// How far a question has come: `done` of `total` steps of its current `stage` (a question of
/// one stage has none). `total` is known before the stage begins and never exceeded; 0 when a
/// question cannot know it (none of the built-in ones).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
pub struct Progress {
    /// The stage (the study's: `paper`, `resolve`, `holes`, …), if the question has several.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stage: Option<&'static str>,
    /// Steps done.
    pub done: usize,
    /// Steps in all.
    pub total: usize,
}

type ProgressFn<'a> = &'a (dyn Fn(Progress) + Sync);
type NoteFn<'a> = &'a (dyn Fn(&str) + Sync);

/// What a question is run with: where its progress and notes go, and the job's cancel token.
/// The default is quiet and cannot be cancelled (a command-line run: Ctrl-C ends the process).
#[derive(Clone, Default)]
pub struct RunContext<'a> {
    progress: Option<ProgressFn<'a>>,
    note: Option<NoteFn<'a>>,
    job: Option<(CancelToken, usize)>,
}

impl<'a> RunContext<'a> {
    /// Quiet, not cancellable.
    pub fn new() -> RunContext<'a> {
        RunContext::default()
    }

    /// Send progress to `f`.
    pub fn on_progress(mut self, f: ProgressFn<'a>) -> RunContext<'a> {
        self.progress = Some(f);
        self
    }

    /// Send notes (lines to show before the answer, e.g. what certify's box budget allows) to
    /// `f`.
    pub fn on_note(mut self, f: NoteFn<'a>) -> RunContext<'a> {
        self.note = Some(f);
        self
    }

    /// Run as a job stopped by `token`: on a thread pool of its own (`threads` threads, 0 for
    /// one per core) whose threads watch that token alone, so cancelling it stops this job and
    /// nothing else.
    pub fn cancelled_by(mut self, token: CancelToken, threads: usize) -> RunContext<'a> {
        self.job = Some((token, threads));
        self
    }

    /// The job's token, if it has one.
    pub fn token(&self) -> Option<&CancelToken> {
        self.job.as_ref().map(|(t, _)| t)
    }

    /// Report `done` of `total` (a question of one stage).
    pub fn progress(&self, done: usize, total: usize) {
        if let Some(f) = self.progress {
            f(Progress {
                stage: None,
                done,
                total,
            })
        }
    }

    /// Report `done` of `total` in `stage`.
    pub fn stage(&self, stage: &'static str, done: usize, total: usize) {
        if let Some(f) = self.progress {
            f(Progress {
                stage: Some(stage),
                done,
                total,
            })
        }
    }

    /// Pass on a note.
    pub fn note(&self, text: &str) {
        if let Some(f) = self.note {
            f(text)
        }
    }
}

/// A question the library answers: a request type that holds every input, default and cap.
///
/// Implement [`Question::validate`] and [`Question::compute`]; callers use [`Question::run`],
/// which always validates first and honours the context's cancel token.
pub trait Question: Serialize + DeserializeOwned + schemars::JsonSchema + Sync {
    /// Its name: the command (`pkm check`), the route (`POST /api/check`), the Python function.
    const NAME: &'static str;
    /// One line saying what it answers (`/api/info`, `/api/schema`).
    const SUMMARY: &'static str;
    /// Long questions (minutes: optimize, the study, hole searches, certificates) run one at a
    /// time on a server; quick ones side by side.
    const LONG: bool = false;
    /// Questions that search their own layouts (holes, plan, the study): their `model` names the
    /// robot and its joint limits, never a layout.
    const OWN_LAYOUTS: bool = false;
    /// The answer, serialized as `pkm <command> --json` prints it.
    type Answer: Serialize + schemars::JsonSchema + Send;

    /// Refuse a bad field, naming it, before any work.
    fn validate(&self) -> Result<()>;

    /// The work it will do, known before it starts, in the steps its progress counts (for a
    /// question of several stages, the first stage's; each stage states its own total as it
    /// begins). `None` for a question that reports no progress.
    fn total(&self) -> Result<Option<usize>> {
        Ok(None)
    }

    /// Answer, the request validated (use [`Question::run`]).
    fn compute(&self, cx: &RunContext) -> Result<Self::Answer>;

    /// Validate, then answer; as a job of its own when the context has a cancel token.
    fn run(&self, cx: &RunContext) -> Result<Self::Answer> {
        self.validate()?;
        match &cx.job {
            Some((token, threads)) => run_cancellable(token, *threads, || self.compute(cx))?,
            None => self.compute(cx),
        }
    }
}

/// Parse a request from JSON, naming a wrong field by its path (`limits.tolerance`).
pub fn from_json<T: DeserializeOwned>(body: &[u8]) -> Result<T> {
    let mut de = serde_json::Deserializer::from_slice(body);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let field = match inner.classify() {
            serde_json::error::Category::Data if path != "." => path,
            serde_json::error::Category::Data => "request".to_string(),
            _ => "body".to_string(),
        };
        Error::Request(RequestError::new(&field, "", inner.to_string()))
    })
}

fn json_of<T: Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::Output(format!("cannot write JSON: {e}")))
}

/// A [`Question`] with its types erased, for a list of them: what a server or a schema needs.
pub trait AnyQuestion: Sync {
    /// [`Question::NAME`].
    fn name(&self) -> &'static str;
    /// [`Question::SUMMARY`].
    fn summary(&self) -> &'static str;
    /// [`Question::LONG`].
    fn long(&self) -> bool;
    /// [`Question::OWN_LAYOUTS`].
    fn own_layouts(&self) -> bool;
    /// The request's JSON Schema.
    fn request_schema(&self) -> serde_json::Value;
    /// The answer's JSON Schema.
    fn answer_schema(&self) -> serde_json::Value;
    /// Parse the request (naming a wrong field by its path), run it, and answer its JSON.
    fn answer_json(&self, request: &[u8], cx: &RunContext) -> Result<serde_json::Value>;
    /// Parse the request and give it back whole, defaults filled in (what `--print-request`
    /// prints), without validating or running it.
    fn request_json(&self, request: &[u8]) -> Result<serde_json::Value>;
}

/// The erased form of `Q` (see [`listed`]).
pub struct Listed<Q>(PhantomData<fn() -> Q>);

/// `Q` as an entry of a list of questions.
pub const fn listed<Q: Question>() -> Listed<Q> {
    Listed(PhantomData)
}

impl<Q: Question> AnyQuestion for Listed<Q> {
    fn name(&self) -> &'static str {
        Q::NAME
    }
    fn summary(&self) -> &'static str {
        Q::SUMMARY
    }
    fn long(&self) -> bool {
        Q::LONG
    }
    fn own_layouts(&self) -> bool {
        Q::OWN_LAYOUTS
    }
    fn request_schema(&self) -> serde_json::Value {
        inline_root(serde_json::to_value(schemars::schema_for!(Q)).unwrap_or_default())
    }
    fn answer_schema(&self) -> serde_json::Value {
        inline_root(serde_json::to_value(schemars::schema_for!(Q::Answer)).unwrap_or_default())
    }
    fn answer_json(&self, request: &[u8], cx: &RunContext) -> Result<serde_json::Value> {
        json_of(&from_json::<Q>(request)?.run(cx)?)
    }
    fn request_json(&self, request: &[u8]) -> Result<serde_json::Value> {
        json_of(&from_json::<Q>(request)?)
    }
}

/// A schema whose root is only a reference (a transparent wrapper's) with the referenced
/// definition in its place, so that every question's fields are the root's `properties`.
fn inline_root(mut schema: serde_json::Value) -> serde_json::Value {
    let target = schema
        .get("$ref")
        .and_then(|r| r.as_str())
        .and_then(|r| r.strip_prefix("#/$defs/"))
        .map(str::to_string);
    if let Some(name) = target {
        let def = schema.get("$defs").and_then(|d| d.get(&name)).cloned();
        if let (Some(serde_json::Value::Object(def)), Some(root)) = (def, schema.as_object_mut()) {
            root.remove("$ref");
            for (k, v) in def {
                root.insert(k, v);
            }
        }
    }
    schema
}

/// The core's questions (the front ends add those answered with files or pages: `export`,
/// `report`).
pub static CORE_QUESTIONS: [&dyn AnyQuestion; 14] = [
    &listed::<super::PoseRequest>(),
    &listed::<super::FkRequest>(),
    &listed::<super::CheckRequest>(),
    &listed::<super::TrackRequest>(),
    &listed::<super::PatientRequest>(),
    &listed::<super::ExerciseRequest>(),
    &listed::<super::ReachRequest>(),
    &listed::<super::CertifyRequest>(),
    &listed::<super::OptimizeRequest>(),
    &listed::<super::HolesRequest>(),
    &listed::<super::PlanRequest>(),
    &listed::<super::StudyRequest>(),
    &listed::<super::SessionRequest>(),
    &listed::<super::CalibrateRequest>(),
];
