//! `pkm serve`: a local HTTP server with one embedded page and a JSON API over the core's
//! requests.
//!
//! - `GET /` the page (HTML, JS and CSS embedded in the binary; nothing fetched), once the launch
//!   link `/?token=…` has set the page's cookie;
//! - `GET /api/info` the robots, their layouts, the built-in exercises and the questions;
//! - `GET /api/schema` the JSON Schema of every question's request and answer, keyed by name;
//! - `POST /api/<question>` with the core's request JSON (`pkm <command> … --print-request`)
//!   answers exactly the JSON `pkm <command> … --json` prints; with `?stream=1` the answer comes
//!   as server-sent events: `progress` (`{"done", "total"}`), `note` (`{"note"}`: e.g. what
//!   certify's box budget allows, before it runs), then `answer` or `error` (`cancelled` when
//!   stopped);
//! - jobs as resources: `POST /api/jobs/<question>` starts one and answers `{"id"}`,
//!   `GET /api/jobs/{id}/events` streams its events (as above), `DELETE /api/jobs/{id}` cancels
//!   that job alone;
//! - `POST /api/cancel` stops the running long computation (nothing else, and nothing later).
//!
//! `POST /api/report` answers `{"html": …}`: the page `pkm report` writes, its figures inline.
//!
//! `export` answers `pkm export --json`'s outcome (file names without a folder) with the files'
//! contents in `files` (`{name: text}`), for the page to download: the server writes nothing.
//!
//! Every `/api/` request needs the launch token, and a request from another origin or for
//! another host is refused (see [`guard`]); paths in requests name files inside the server's
//! root folder only (`--root`, see [`pkm_core::files`]). Each job runs on threads of its own
//! and stops when its client goes away (see [`jobs`]). Bad requests get 400 with
//! `{field, value, reason}`, bodies over [`MAX_BODY_BYTES`] 413, unknown routes 404; every error
//! is JSON. The server writes no file.

pub mod error;
pub mod guard;
pub mod jobs;

use axum::body::{Body, Bytes};
use axum::extract::{Path, Query, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use guard::error;
use jobs::{error_of, CancelOnDrop, Runner, Update};
use pkm_core::error::{Error, RequestError, Result};
use pkm_core::request::{from_json as parse, AnyQuestion};
use pkm_report::questions::ALL_QUESTIONS;
use serde::{Deserialize, Serialize};
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

/// The largest request body accepted (bytes): 16 MiB, room for a recorded exercise inline.
pub const MAX_BODY_BYTES: usize = 16 * 1024 * 1024;

/// The most samples a request's grid or export may hold (a check keeps about 1.4 kB a
/// sample: about 0.4 GB; 50 minutes at the controller's 100 Hz).
pub const SERVER_SAMPLE_LIMIT: usize = 300_000;

/// Connections open at once; more wait to be accepted.
pub const MAX_CONNECTIONS: usize = 256;

/// The page, embedded; its script is served apart so that the page's policy admits scripts
/// from the server only.
const PAGE: &str = include_str!("page.html");
const PAGE_JS: &str = include_str!("page.js");

/// Arguments of `pkm serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Port to listen on (0: any free port, printed).
    #[arg(long, default_value_t = 8754)]
    pub port: u16,
    /// Address to bind (default 127.0.0.1, this machine only). Another address exposes the
    /// robot's designer to the network: a warning is printed.
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDR")]
    pub host: String,
    /// Open the page (the launch link, with its token) in the default browser once listening.
    #[arg(long)]
    pub open: bool,
    /// The token every request must present (default: the PKM_TOKEN environment variable, else a
    /// random one per launch, printed in the launch link).
    #[arg(long, value_name = "TOKEN")]
    pub token: Option<String>,
    /// The only folder whose files requests may name (default: the working directory); paths are
    /// resolved, links included, and must stay inside it.
    #[arg(long, value_name = "DIR")]
    pub root: Option<std::path::PathBuf>,
    /// Seconds a client may take to send a request's headers or its body, and an idle
    /// connection stays open.
    #[arg(long, default_value_t = 30, value_name = "S")]
    pub timeout: u64,
}

/// Shared state: the jobs and how long a body may take.
struct Shared {
    runner: Arc<Runner>,
    body_timeout: Duration,
}

type AppState = Arc<Shared>;

/// The router behind `guard`.
fn router(guard: guard::Guard, body_timeout: Duration, runner: Arc<Runner>) -> Router {
    let state = Arc::new(Shared {
        runner,
        body_timeout,
    });
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route(
            "/page.js",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
                    PAGE_JS,
                )
            }),
        )
        .route("/api/info", get(info))
        .route(
            "/api/schema",
            get(|| async { Json(pkm_report::questions::schema_document()) }),
        )
        .route("/api/cancel", post(cancel))
        .route("/api/read", post(read_file))
        // POST names a question, DELETE a job's id.
        .route("/api/jobs/{name}", post(start_job).delete(delete_job))
        .route("/api/jobs/{id}/events", get(job_events))
        .route("/api/{question}", post(question).get(not_posted))
        .fallback(|| async {
            error(
                StatusCode::NOT_FOUND,
                "route",
                "",
                "no such route: see GET /api/info",
            )
        })
        .with_state(state)
        // The guard is the outer layer: a request without the token is refused before its
        // body is looked at.
        .layer(axum::middleware::from_fn(body_cap))
        .layer(axum::middleware::from_fn_with_state(
            Arc::new(guard),
            guard::layer,
        ))
}

fn failure(e: &Error) -> Response {
    error::ApiError::from(e).into_response()
}

/// The body cap, one layer over every route: a request announcing more than
/// [`MAX_BODY_BYTES`] is refused before its body is read (413), and a body that grows past the
/// cap stops there (its reader gets the limit's error, answered 413 too).
async fn body_cap(request: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let announced = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if announced.is_some_and(|n| n > MAX_BODY_BYTES as u64) {
        return too_large();
    }
    let request = request.map(|b| Body::new(http_body_util::Limited::new(b, MAX_BODY_BYTES)));
    next.run(request).await
}

#[derive(Serialize)]
struct RobotInfo {
    name: String,
    layouts: Vec<(String, [f64; 11])>,
    capacity_n: Option<[f64; 4]>,
    /// The bored holes of its `built` catalogue, per anchor (base 1-4, mobile 1-3).
    holes: [Vec<pkm_core::holes::Hole>; 7],
    /// The exercises made for it (name, description, duration in s, whether it carries the
    /// patient's force), when it has its own: the page offers these instead of the paper's.
    exercises: Vec<(String, String, f64, bool)>,
}

#[derive(Serialize)]
struct QuestionInfo {
    name: &'static str,
    summary: &'static str,
    long: bool,
    /// Its `model` takes no layout: it searches its own.
    own_layouts: bool,
}

#[derive(Serialize)]
struct Info {
    version: &'static str,
    /// The questions' names, in order.
    questions: Vec<&'static str>,
    /// The questions that run one at a time.
    long_questions: Vec<&'static str>,
    /// Each question: its name, what it answers, whether it is long.
    question_list: Vec<QuestionInfo>,
    max_body_bytes: usize,
    robots: Vec<RobotInfo>,
    exercises: Vec<(String, String, f64)>,
    /// The paper's and pkm's terms in plain words, the reports' glossary.
    glossary: &'static [(&'static str, &'static str)],
}

fn robot_info(r: &pkm_core::robot::Robot) -> RobotInfo {
    RobotInfo {
        layouts: pkm_core::robot::PresetList::of(r)
            .0
            .into_iter()
            .map(|(n, g)| (n, g.to_array()))
            .collect(),
        capacity_n: r.actuators.as_ref().map(|a| a.capacity_n),
        holes: pkm_core::holes::Catalogue::built_for(r).holes,
        exercises: pkm_core::exercise::robot_exercises(r)
            .unwrap_or_default()
            .into_iter()
            .filter_map(|e| {
                let t = pkm_core::exercise::generate(&e.prescription, &e.patient).ok()?;
                let force = t.trajectory().ok()?.force().is_some();
                Some((
                    e.name.to_string(),
                    e.description.to_string(),
                    t.derived.duration_s,
                    force,
                ))
            })
            .collect(),
        name: r.name.clone(),
    }
}

async fn info() -> Response {
    let robots = pkm_core::robot::ROBOT_PRESETS
        .iter()
        .filter_map(|n| pkm_core::robot::Robot::preset(n).ok())
        .map(|r| robot_info(&r))
        .collect();
    let exercises = pkm_core::trajectory::builtin_names()
        .iter()
        .filter_map(|n| {
            let t = pkm_core::trajectory::builtin(n).ok()?;
            Some((n.to_string(), t.description().to_string(), t.duration()))
        })
        .collect();
    Json(Info {
        version: env!("CARGO_PKG_VERSION"),
        questions: ALL_QUESTIONS.iter().map(|q| q.name()).collect(),
        long_questions: ALL_QUESTIONS
            .iter()
            .filter(|q| q.long())
            .map(|q| q.name())
            .collect(),
        question_list: ALL_QUESTIONS
            .iter()
            .map(|q| QuestionInfo {
                name: q.name(),
                summary: q.summary(),
                long: q.long(),
                own_layouts: q.own_layouts(),
            })
            .collect(),
        max_body_bytes: MAX_BODY_BYTES,
        robots,
        exercises,
        glossary: pkm_report::html::GLOSSARY,
    })
    .into_response()
}

/// A question asked with GET: 405 for a question (it takes a POSTed request), 404 otherwise.
async fn not_posted(Path(q): Path<String>) -> Response {
    if pkm_report::questions::question(&q).is_some() {
        error(
            StatusCode::METHOD_NOT_ALLOWED,
            "method",
            "GET",
            "POST the request JSON to this question",
        )
    } else {
        error(
            StatusCode::NOT_FOUND,
            "route",
            &q,
            "no such route: see GET /api/info",
        )
    }
}

/// The body of a request: refused on its announced length before a byte of it is read, read
/// within the time allowed and the cap, and a JSON object (an array or a scalar would be taken
/// as a struct's fields in order).
async fn read_body(
    body: Body,
    timeout: Duration,
    empty_ok: bool,
) -> std::result::Result<Bytes, Response> {
    // The cap is the body_cap layer's (the body arrives limited); here the time it may take.
    let bytes = match tokio::time::timeout(timeout, axum::body::to_bytes(body, usize::MAX)).await {
        Err(_) => {
            return Err(error(
                StatusCode::REQUEST_TIMEOUT,
                "body",
                "",
                format!("the body did not arrive within {} s", timeout.as_secs()),
            ))
        }
        Ok(Err(_)) => return Err(too_large()),
        Ok(Ok(b)) => b,
    };
    match bytes.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Ok(bytes),
        None if empty_ok => Ok(bytes),
        _ => Err(error(
            StatusCode::BAD_REQUEST,
            "body",
            "",
            "a request is a JSON object ({…})",
        )),
    }
}

/// A file the page was given (dropped or chosen): its name and text.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRequest {
    /// `trajectory` (a trajectory or prescription TOML, or a lab 100 Hz pose file), `lab` (a
    /// lab folder's pose, length and force files, in `files`), `patient` (a patient file),
    /// `robot` (a robot TOML) or `catalogue` (a hole catalogue TOML).
    kind: String,
    /// The file's name (its stem names the exercise), or the lab folder's.
    name: String,
    /// Its text (not with `lab`).
    #[serde(default)]
    text: String,
    /// With `lab`: the folder's files.
    #[serde(default)]
    files: Vec<NamedText>,
    /// With `lab`: the robot whose configurations the length file is matched against (default
    /// the 3UPS-RPU).
    #[serde(default)]
    robot: Option<pkm_core::request::RobotSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NamedText {
    name: String,
    text: String,
}

/// Read a file's text into what requests carry inline: `{"trajectory": …}` (an exercise's
/// `inline`; a lab folder's also with its `triplet` report), `{"robot": …, "info": …}` (a
/// model's `robot`, with its layouts and holes) or `{"catalogue": …, "holes": …}` (a holes
/// request's `catalogue`, with the holes of each anchor).
fn read_text(body: &[u8]) -> Result<serde_json::Value> {
    let f: FileRequest = parse(body)?;
    let path = std::path::Path::new(&f.name);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "file".into());
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if f.kind != "lab" {
        // A field another kind reads would be ignored here: refused instead.
        for (given, field, what) in [
            (
                !f.files.is_empty(),
                "files",
                "only a `lab` folder is given as several files",
            ),
            (
                f.robot.is_some(),
                "robot",
                "only a `lab` folder is matched against a robot",
            ),
        ] {
            if given {
                return Err(Error::Request(RequestError::new(field, "", what)));
            }
        }
    } else if !f.text.is_empty() {
        return Err(Error::Request(RequestError::new(
            "text",
            "",
            "a `lab` folder comes as `files`, each with its name and text",
        )));
    }
    match f.kind.as_str() {
        "trajectory" => {
            use pkm_core::trajectory::{Path as TPath, Recorded, Trajectory};
            let t = if is_toml && pkm_core::exercise::Prescription::is_prescription_toml(&f.text) {
                let mut p = pkm_core::exercise::Prescription::from_toml_str(&f.text, &f.name)?;
                p.name.get_or_insert(stem);
                let patient = p.patient_in(None).map_err(|e| e.context(&f.name))?;
                pkm_core::exercise::generate(&p, &patient)?.trajectory()?
            } else if is_toml {
                Trajectory::Analytic(TPath::from_toml_str(&f.text, &f.name)?)
            } else {
                Trajectory::Recorded(Recorded::from_cart_text(&f.text, &f.name, stem)?)
            };
            Ok(serde_json::json!({ "trajectory": t, "duration_s": t.duration() }))
        }
        "lab" => {
            let robot = pkm_core::request::ModelSpec {
                robot: f.robot.clone().unwrap_or_default(),
                ..Default::default()
            }
            .robot()?;
            let files: Vec<(String, String)> =
                f.files.into_iter().map(|n| (n.name, n.text)).collect();
            let (t, report) =
                pkm_core::trajectory::read_triplet_texts(&f.name, &files, Some(&robot), None)?;
            Ok(serde_json::json!({
                "trajectory": t, "duration_s": t.duration(), "triplet": report,
                "summary": report.summary(),
            }))
        }
        "patient" => {
            let p = pkm_core::exercise::Patient::from_toml_str(&f.text, &f.name)?;
            Ok(serde_json::json!({ "patient": p }))
        }
        "robot" => {
            let r = pkm_core::robot::Robot::from_toml_str(&f.text, &f.name)?;
            Ok(serde_json::json!({ "robot": r, "info": robot_info(&r) }))
        }
        "catalogue" => {
            // A catalogue file does not depend on the robot (only `built` does).
            let robot = pkm_core::robot::Robot::upv_3ups_rpu();
            let spec = pkm_core::request::CatalogueSpec::Text(pkm_core::request::CatalogueText {
                source: f.name.clone(),
                toml: f.text,
            });
            let c = spec.catalogue(&robot, "text")?;
            let layouts: f64 = c.holes.iter().map(|h| h.len() as f64).product();
            Ok(serde_json::json!({
                "catalogue": spec, "name": c.name, "holes": c.holes, "layouts": layouts,
                "configurations": c.configurations,
            }))
        }
        k => Err(Error::Request(RequestError::new(
            "kind",
            k,
            "a file is a `trajectory`, a `lab` folder, a `patient`, a `robot` or a `catalogue`",
        ))),
    }
}

async fn read_file(State(state): State<AppState>, body: Body) -> Response {
    let body = match read_body(body, state.body_timeout, false).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    match tokio::task::spawn_blocking(move || read_text(&body)).await {
        Ok(Ok(v)) => Json(v).into_response(),
        Ok(Err(e)) => failure(&e),
        Err(e) => error(StatusCode::INTERNAL_SERVER_ERROR, "", "", e.to_string()),
    }
}

/// `POST /api/cancel`: stop the long computations running now (none later).
async fn cancel(State(state): State<AppState>, body: Body) -> Response {
    if let Err(r) = read_body(body, state.body_timeout, true).await {
        return r;
    }
    let stopped = state.runner.cancel_long();
    Json(serde_json::json!({ "cancelled": stopped > 0, "jobs": stopped })).into_response()
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StreamParam {
    #[serde(default)]
    stream: Option<String>,
}

/// `stream` is `0|1|true|false`; anything else is refused.
fn wants_stream(p: &StreamParam) -> std::result::Result<bool, Response> {
    match p.stream.as_deref() {
        None | Some("0") | Some("false") => Ok(false),
        Some("1") | Some("true") => Ok(true),
        Some(v) => Err(error(
            StatusCode::BAD_REQUEST,
            "stream",
            v,
            "stream is 0, 1, true or false",
        )),
    }
}

/// 413 with the cap.
fn too_large() -> Response {
    error(
        StatusCode::PAYLOAD_TOO_LARGE,
        "body",
        "",
        format!("the request body is larger than {MAX_BODY_BYTES} bytes"),
    )
}

fn not_a_question(q: &str) -> Response {
    let names: Vec<_> = ALL_QUESTIONS.iter().map(|q| q.name()).collect();
    error(
        StatusCode::NOT_FOUND,
        "question",
        q,
        format!("not a question: expected one of {}", names.join(", ")),
    )
}

/// The question named `q`, or the 404 naming those there are.
fn question_named(q: &str) -> std::result::Result<&'static dyn AnyQuestion, Response> {
    pkm_report::questions::question(q).ok_or_else(|| not_a_question(q))
}

async fn question(
    State(state): State<AppState>,
    Path(q): Path<String>,
    Query(params): Query<StreamParam>,
    body: Body,
) -> Response {
    let q = match question_named(&q) {
        Ok(q) => q,
        Err(r) => return r,
    };
    let stream = match wants_stream(&params) {
        Ok(s) => s,
        Err(r) => return r,
    };
    let body = match read_body(body, state.body_timeout, false).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    let started = match state.runner.start(q, body).await {
        Ok(s) => s,
        Err(r) => return r,
    };
    // The client going away (this future or the stream dropped) stops the job.
    let guard = CancelOnDrop::new(started.token.clone());
    if !stream {
        let r = jobs::outcome(started.updates).await;
        guard.disarm();
        return match r {
            Ok(v) => Json(v).into_response(),
            Err(e) => failure(&e),
        };
    }
    event_stream(started.updates, guard, || {})
}

/// Server-sent events of a job's updates: `progress`, `note`, then `answer`, `error` or
/// `cancelled`; dropping the stream (the client went away) drops `guard`, which stops the job.
fn event_stream(
    updates: tokio::sync::mpsc::UnboundedReceiver<Update>,
    guard: CancelOnDrop,
    on_end: impl FnOnce() + Send + 'static,
) -> Response {
    let events = futures_util::stream::unfold(
        (updates, Some(guard), Some(on_end)),
        |(mut rx, guard, on_end)| async move {
            guard.as_ref()?;
            let update = rx.recv().await;
            let (ev, last) = match update {
                Some(Update::Progress(p)) => (
                    Event::default()
                        .event("progress")
                        .data(serde_json::to_string(&p).unwrap_or_default()),
                    false,
                ),
                Some(Update::Note(n)) => (
                    Event::default()
                        .event("note")
                        .data(serde_json::json!({ "note": n }).to_string()),
                    false,
                ),
                Some(Update::Answer(v)) => {
                    (Event::default().event("answer").data(v.to_string()), true)
                }
                Some(Update::Failed(Error::Interrupted)) => {
                    (Event::default().event("cancelled").data("{}"), true)
                }
                Some(Update::Failed(e)) => (
                    Event::default()
                        .event("error")
                        .data(serde_json::to_string(&error_of(&e).1).unwrap_or_default()),
                    true,
                ),
                None => (
                    Event::default().event("error").data(
                        serde_json::to_string(&RequestError::new(
                            "",
                            "",
                            "the computation ended without an answer",
                        ))
                        .unwrap_or_default(),
                    ),
                    true,
                ),
            };
            if last {
                // Ended: nothing to stop any more.
                if let Some(g) = guard {
                    g.disarm();
                }
                if let Some(f) = on_end {
                    f();
                }
                return Some((Ok::<_, std::convert::Infallible>(ev), (rx, None, None)));
            }
            Some((Ok(ev), (rx, guard, on_end)))
        },
    );
    Sse::new(events)
        .keep_alive(KeepAlive::default())
        .into_response()
}

/// `POST /api/jobs/{question}`: start a job, answer its id.
async fn start_job(State(state): State<AppState>, Path(q): Path<String>, body: Body) -> Response {
    let question = match question_named(&q) {
        Ok(q) => q,
        Err(r) => return r,
    };
    let body = match read_body(body, state.body_timeout, false).await {
        Ok(b) => b,
        Err(r) => return r,
    };
    match state.runner.start_job(question, body).await {
        Ok(id) => (
            StatusCode::ACCEPTED,
            Json(serde_json::json!({
                "id": id, "question": q, "events": format!("/api/jobs/{id}/events"),
            })),
        )
            .into_response(),
        Err(r) => r,
    }
}

/// `GET /api/jobs/{id}/events`: the job's events (one reader); it is forgotten when they end,
/// and stopped when the reader leaves first.
async fn job_events(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    let (updates, token) = match state.runner.take_events(&id) {
        Ok(x) => x,
        Err(r) => return r,
    };
    let runner = state.runner.clone();
    event_stream(updates, CancelOnDrop::new(token), move || {
        runner.forget(&id)
    })
}

/// `DELETE /api/jobs/{id}`: cancel that job alone.
async fn delete_job(State(state): State<AppState>, Path(id): Path<String>) -> Response {
    state.runner.delete(&id)
}

/// The launch token: `--token`, else `PKM_TOKEN`, else 24 random bytes in hex.
fn launch_token(a: &ServeArgs) -> Result<String> {
    let given = a
        .token
        .clone()
        .map(|t| ("--token", t))
        .or_else(|| std::env::var("PKM_TOKEN").ok().map(|t| ("PKM_TOKEN", t)));
    match given {
        Some((from, t)) => {
            if t.is_empty()
                || !t
                    .bytes()
                    .all(|b| b.is_ascii_graphic() && !b";,\"\\%&+=?#".contains(&b))
            {
                return Err(Error::input(format!(
                    "{from}: a token is printable ASCII without spaces or ; , \" \\ % & + = ? #"
                )));
            }
            Ok(t)
        }
        None => {
            let mut bytes = [0u8; 24];
            getrandom::fill(&mut bytes)
                .map_err(|e| Error::Output(format!("cannot draw a random token: {e}")))?;
            Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
        }
    }
}

/// `pkm serve`.
pub fn serve_cmd(a: &ServeArgs) -> Result<i32> {
    let ip: IpAddr = a.host.parse().map_err(|_| {
        Error::input(format!(
            "--host: '{}' is not an IP address (e.g. 127.0.0.1 or ::1)",
            a.host
        ))
    })?;
    if !(1..=3600).contains(&a.timeout) {
        return Err(Error::input(format!(
            "--timeout: {} s is not in 1..=3600",
            a.timeout
        )));
    }
    let token = launch_token(a)?;
    let root = match &a.root {
        Some(r) => r.clone(),
        None => std::env::current_dir().map_err(|e| Error::io(".", "resolve", e))?,
    };
    pkm_core::files::confine_to(&root).map_err(|e| match e {
        Error::Io { .. } => Error::input(format!("--root: {e}")),
        e => e.context("--root"),
    })?;
    // Each request's memory bounded: a check keeps about 1.4 kB per sample.
    pkm_core::trajectory::sampling::limit_samples(SERVER_SAMPLE_LIMIT);
    if !ip.is_loopback() {
        eprintln!(
            "pkm: warning: serving on {ip}, reachable from other machines: anyone who can reach \
             it and has the token can run computations on this one, and the token travels \
             unencrypted"
        );
    }
    let timeout = Duration::from_secs(a.timeout);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::Output(format!("cannot start the server's runtime: {e}")))?;
    let runner = Arc::new(Runner::default());
    let jobs = runner.clone();
    let served = runtime.block_on(async move {
        let addr = SocketAddr::new(ip, a.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| Error::io(addr, "bind", e))?;
        let local = listener
            .local_addr()
            .map_err(|e| Error::io(addr, "bind", e))?;
        let shown = if ip.is_unspecified() {
            SocketAddr::new(IpAddr::from([127, 0, 0, 1]), local.port())
        } else {
            local
        };
        let url = format!("http://{shown}/?token={token}");
        println!(
            "pkm serve: {url} (Ctrl-C stops it; files readable under {})",
            pkm_core::files::root().map_or(root.display(), |r| r.display())
        );
        if a.open {
            open_browser(&url);
        }
        let app = router(guard::Guard::new(token, ip, local.port()), timeout, jobs);
        accept_loop(listener, app, timeout).await
    });
    // Stop what still runs, and do not wait long for it.
    runner.cancel_all();
    runtime.shutdown_timeout(Duration::from_secs(1));
    served?;
    Ok(0)
}

/// Accept connections (at most [`MAX_CONNECTIONS`] open) and serve each over HTTP/1.1 with a
/// time limit on its request headers, which also closes idle keep-alive connections.
async fn accept_loop(
    listener: tokio::net::TcpListener,
    app: Router,
    timeout: Duration,
) -> Result<()> {
    let slots = Arc::new(tokio::sync::Semaphore::new(MAX_CONNECTIONS));
    let stop = tokio::signal::ctrl_c();
    tokio::pin!(stop);
    loop {
        let slot = tokio::select! {
            _ = &mut stop => break,
            s = slots.clone().acquire_owned() => s,
        };
        let Ok(slot) = slot else { break };
        let (stream, _) = tokio::select! {
            _ = &mut stop => break,
            accepted = listener.accept() => match accepted {
                Ok(c) => c,
                // A failed accept (out of descriptors, a reset) ends that connection only.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
        };
        let service = hyper_util::service::TowerToHyperService::new(app.clone());
        tokio::spawn(async move {
            let io = hyper_util::rt::TokioIo::new(stream);
            let _ = hyper::server::conn::http1::Builder::new()
                .timer(hyper_util::rt::TokioTimer::new())
                .header_read_timeout(timeout)
                .keep_alive(true)
                .serve_connection(io, service)
                .await;
            drop(slot);
        });
    }
    eprintln!("pkm serve: stopping");
    Ok(())
}

fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(target_os = "windows") {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener).arg(url).spawn() {
        eprintln!("pkm: warning: cannot open a browser ({opener}: {e}); open {url} yourself");
    }
}

/// The router in-process (`tower::ServiceExt::oneshot`, no socket): the guard, the errors and a
/// quick question.
#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::{HeaderMap, Request};
    use tower::ServiceExt;

    const HOST: &str = "127.0.0.1:8754";

    fn app() -> Router {
        router(
            guard::Guard::new("t0k".into(), IpAddr::from([127, 0, 0, 1]), 8754),
            Duration::from_secs(5),
            Arc::new(Runner::default()),
        )
    }

    async fn send(
        method: &str,
        uri: &str,
        headers: &[(&str, &str)],
        body: &str,
    ) -> (StatusCode, HeaderMap, serde_json::Value) {
        let mut r = Request::builder().method(method).uri(uri);
        for (k, v) in headers {
            r = r.header(*k, *v);
        }
        let response = app()
            .oneshot(r.body(Body::from(body.to_string())).unwrap())
            .await
            .unwrap();
        let (parts, body) = response.into_parts();
        let bytes = axum::body::to_bytes(body, usize::MAX).await.unwrap();
        let v = serde_json::from_slice(&bytes)
            .unwrap_or_else(|_| serde_json::Value::String(String::from_utf8_lossy(&bytes).into()));
        (parts.status, parts.headers, v)
    }

    const AUTH: (&str, &str) = ("authorization", "Bearer t0k");
    const JSON: (&str, &str) = ("content-type", "application/json");

    /// The body cap is a layer: a body that grows past it without announcing its length stops
    /// there (413, one JSON error), an announced one is refused unread, and the guard still
    /// comes first (no token: 401 whatever the body).
    #[tokio::test]
    async fn the_body_cap_layer_stops_every_oversized_body() {
        let chunk = Bytes::from(vec![b' '; 1 << 20]);
        let chunks = (MAX_BODY_BYTES >> 20) + 2;
        let stream = futures_util::stream::iter(
            (0..chunks).map(move |_| Ok::<_, std::io::Error>(chunk.clone())),
        );
        let request = Request::builder()
            .method("POST")
            .uri("/api/check")
            .header("host", HOST)
            .header(AUTH.0, AUTH.1)
            .header(JSON.0, JSON.1)
            .body(Body::from_stream(stream))
            .unwrap();
        let response = app().oneshot(request).await.unwrap();
        assert_eq!(response.status(), StatusCode::PAYLOAD_TOO_LARGE);
        let body = axum::body::to_bytes(response.into_body(), usize::MAX)
            .await
            .unwrap();
        let e: serde_json::Value = serde_json::from_slice(&body).unwrap();
        assert_eq!(e["field"], "body");
        let big = (MAX_BODY_BYTES + 1).to_string();
        let (status, _, e) = send(
            "POST",
            "/api/check",
            &[("host", HOST), AUTH, JSON, ("content-length", &big)],
            "{}",
        )
        .await;
        assert_eq!(
            (status, e["field"].as_str()),
            (StatusCode::PAYLOAD_TOO_LARGE, Some("body"))
        );
        let (status, _, e) = send(
            "POST",
            "/api/check",
            &[("host", HOST), JSON, ("content-length", &big)],
            "{}",
        )
        .await;
        assert_eq!(
            (status, e["field"].as_str()),
            (StatusCode::UNAUTHORIZED, Some("token"))
        );
    }

    #[tokio::test]
    async fn the_guard_refuses_before_any_work() {
        // Method, route, headers, body; the status and the field refused.
        type Case<'a> = (
            &'a str,
            &'a str,
            Vec<(&'a str, &'a str)>,
            &'a str,
            u16,
            &'a str,
        );
        let cases: [Case; 7] = [
            ("GET", "/api/info", vec![("host", HOST)], "", 401, "token"),
            (
                "GET",
                "/api/info",
                vec![("host", HOST), ("authorization", "Bearer x")],
                "",
                403,
                "token",
            ),
            (
                "GET",
                "/api/info",
                vec![("host", "evil.example"), AUTH],
                "",
                403,
                "Host",
            ),
            (
                "GET",
                "/api/info",
                vec![("host", "127.0.0.1:9999"), AUTH],
                "",
                403,
                "Host",
            ),
            (
                "GET",
                "/api/info",
                vec![("host", HOST), ("origin", "http://localhost:3000"), AUTH],
                "",
                403,
                "Origin",
            ),
            (
                "POST",
                "/api/check",
                vec![("host", HOST), AUTH, ("content-type", "text/plain")],
                "{}",
                415,
                "Content-Type",
            ),
            (
                "POST",
                "/api/check",
                vec![("host", HOST), AUTH, JSON],
                "[]",
                400,
                "body",
            ),
        ];
        for (method, uri, headers, body, status, field) in cases {
            let (s, h, v) = send(method, uri, &headers, body).await;
            assert_eq!(s.as_u16(), status, "{method} {uri} {headers:?}: {v}");
            assert_eq!(v["field"], field, "{v}");
            assert_eq!(h["x-content-type-options"], "nosniff");
            assert!(h["content-security-policy"]
                .to_str()
                .unwrap()
                .contains("frame-ancestors 'none'"));
        }
    }

    #[tokio::test]
    async fn errors_are_json_and_a_quick_question_is_answered() {
        let ok = [("host", HOST), AUTH, JSON];
        let (s, _, v) = send("DELETE", "/api/check", &ok, "").await;
        assert_eq!(
            (s.as_u16(), v["field"].as_str()),
            (405, Some("method")),
            "{v}"
        );
        let (s, _, v) = send("GET", "/api/nothing/here", &ok, "").await;
        assert_eq!(
            (s.as_u16(), v["field"].as_str()),
            (404, Some("route")),
            "{v}"
        );
        let (s, _, v) = send("POST", "/api/check?stream=2", &ok, "{}").await;
        assert_eq!(
            (s.as_u16(), v["field"].as_str()),
            (400, Some("stream")),
            "{v}"
        );
        let (s, _, v) = send("POST", "/api/check?verbose=1", &ok, "{}").await;
        assert_eq!(s.as_u16(), 400, "{v}");
        let (s, _, v) = send(
            "POST",
            "/api/check",
            &ok,
            r#"{"exercise": {"name": "tr1"}, "limits": {"tolerance": "x"}}"#,
        )
        .await;
        assert_eq!(
            (s.as_u16(), v["field"].as_str()),
            (400, Some("limits.tolerance")),
            "{v}"
        );
        let (s, h, v) = send(
            "POST",
            "/api/pose",
            &ok,
            r#"{"model": {"geometry": "cf1"}, "pose": [0, 0.7, 0, 0]}"#,
        )
        .await;
        assert_eq!(s, StatusCode::OK, "{v}");
        assert_eq!(h["cache-control"], "no-store");
        // MODEL.md's check value for CF1 at (0, 0.70, 0, 0).
        assert!((v["det"].as_f64().unwrap() - 0.0273146).abs() < 1e-6, "{v}");
        // The launch link sets the cookie; the cookie opens the page.
        let (s, h, _) = send("GET", "/?token=t0k", &[("host", HOST)], "").await;
        assert_eq!(s, StatusCode::SEE_OTHER);
        assert_eq!(h["location"], "/");
        // A launch link with the page's state keeps the state and drops the token.
        let (s, h2, _) = send(
            "GET",
            "/?exercise=tr5&token=t0k&geometry=cf1",
            &[("host", HOST)],
            "",
        )
        .await;
        assert_eq!(s, StatusCode::SEE_OTHER);
        assert_eq!(h2["location"], "/?exercise=tr5&geometry=cf1");
        assert!(h["set-cookie"]
            .to_str()
            .unwrap()
            .contains("HttpOnly; SameSite=Strict"));
        let (s, _, page) = send(
            "GET",
            "/",
            &[("host", HOST), ("cookie", "pkm_token=t0k")],
            "",
        )
        .await;
        assert_eq!(s, StatusCode::OK);
        assert!(page.as_str().unwrap().contains("pkm designer"));
        let (s, _, _) = send("GET", "/", &[("host", HOST)], "").await;
        assert_eq!(s, StatusCode::UNAUTHORIZED);
    }

    #[tokio::test]
    async fn the_schema_lists_every_question_and_info_derives_from_the_same_list() {
        let ok = [("host", HOST), AUTH];
        let (s, _, schema) = send("GET", "/api/schema", &ok, "").await;
        assert_eq!(s, StatusCode::OK);
        let (_, _, info) = send("GET", "/api/info", &ok, "").await;
        let names: Vec<&str> = info["questions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| q.as_str().unwrap())
            .collect();
        assert_eq!(names.len(), 16);
        for q in &names {
            let props = schema[q]["request"]["properties"].as_object();
            assert!(props.is_some_and(|p| !p.is_empty()), "{q}");
            // Every question listed is answered: a field it does not have is refused by name.
            let (s, _, v) = send(
                "POST",
                &format!("/api/{q}"),
                &[("host", HOST), AUTH, JSON],
                r#"{"no_such_field": 1}"#,
            )
            .await;
            assert_eq!(s.as_u16(), 400, "{q}: {v}");
            assert!(
                v["reason"].as_str().unwrap().contains("no_such_field"),
                "{q}: {v}"
            );
        }
        let long: Vec<&str> = info["long_questions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| q.as_str().unwrap())
            .collect();
        assert_eq!(
            long,
            ["reach", "certify", "optimize", "holes", "plan", "study"]
        );
        for q in info["question_list"].as_array().unwrap() {
            let name = q["name"].as_str().unwrap();
            assert_eq!(
                q["long"].as_bool(),
                schema[name]["long"].as_bool(),
                "{name}"
            );
            assert_eq!(q["summary"], schema[name]["summary"], "{name}");
        }
        let (s, _, v) = send("POST", "/api/schema", &[("host", HOST), AUTH, JSON], "{}").await;
        assert_eq!(s.as_u16(), 405, "{v}");
    }

    #[tokio::test]
    async fn a_cancel_with_nothing_running_leaves_nothing_behind() {
        let app = app();
        let request = |method: &str, uri: &str, body: &str| {
            Request::builder()
                .method(method)
                .uri(uri)
                .header("host", HOST)
                .header(AUTH.0, AUTH.1)
                .header(JSON.0, JSON.1)
                .body(Body::from(body.to_string()))
                .unwrap()
        };
        let r = app
            .clone()
            .oneshot(request("POST", "/api/cancel", ""))
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
        let r = app
            .oneshot(request(
                "POST",
                "/api/check",
                r#"{"exercise": {"name": "tr1"}}"#,
            ))
            .await
            .unwrap();
        assert_eq!(r.status(), StatusCode::OK);
    }
}
