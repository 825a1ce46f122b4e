//! `pkm serve`: a local HTTP server with one embedded page and a JSON API over the core's
//! requests.
//!
//! - `GET /` the page (HTML, JS and CSS embedded in the binary; nothing fetched);
//! - `GET /api/info` the robots, their layouts and the built-in exercises;
//! - `POST /api/<question>` with the core's request JSON (`pkm <command> … --print-request`)
//!   answers exactly the JSON `pkm <command> … --json` prints; with `?stream=1` the answer comes
//!   as server-sent events: `progress` (`{"done", "total"}`), `note` (`{"note"}`: e.g. what
//!   certify's box budget allows, before it runs), then `answer` or `error` (`cancelled` when
//!   stopped);
//! - `POST /api/cancel` stops the running long computation.
//!
//! `POST /api/report` answers `{"html": …}`: the page `pkm report` writes, its figures inline.
//!
//! `export` answers `pkm export --json`'s outcome (file names without a folder) with the files'
//! contents in `files` (`{name: text}`), for the page to download: the server writes nothing.
//!
//! Long questions (optimize, holes, plan, certify, study) run one at a time and stop when the
//! client goes away; quick ones (pose, fk, check, exercise) run side by side. Bad requests get
//! 400 with `{field, value, reason}`, bodies over [`MAX_BODY_BYTES`] 413, unknown routes 404.
//! The server writes no file.

use axum::body::{Body, Bytes};
use axum::extract::{DefaultBodyLimit, Path, Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use pkm_core::error::{Error, RequestError, Result};
use pkm_core::request::{
    CertifyRequest, CheckRequest, ExerciseRequest, ExportRequest, FkAnswer, FkRequest, HolesReply,
    HolesRequest, OptimizeRequest, PlanRequest, PoseRequest, StudyRequest,
};
use serde::{Deserialize, Serialize};
use std::net::{IpAddr, SocketAddr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use tokio::sync::{mpsc, Semaphore};

/// The largest request body accepted (bytes): 16 MiB, room for a recorded exercise inline.
pub const MAX_BODY_BYTES: usize = 16 * 1024 * 1024;

/// Quick questions answered at once (each on a blocking thread).
const QUICK_AT_ONCE: usize = 8;

/// The page, embedded.
const PAGE: &str = include_str!("page.html");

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
    /// Open the page in the default browser once listening.
    #[arg(long)]
    pub open: bool,
}

/// The questions the API answers.
const QUESTIONS: [&str; 10] = [
    "pose", "fk", "check", "exercise", "export", "certify", "optimize", "holes", "plan", "study",
];

fn is_long(question: &str) -> bool {
    matches!(
        question,
        "certify" | "optimize" | "holes" | "plan" | "study"
    )
}

/// Shared state: the long-job slot and the quick-job limit.
struct Shared {
    long: Arc<Semaphore>,
    quick: Arc<Semaphore>,
}

type AppState = Arc<Shared>;

/// The router (also used by the tests and the benchmark).
pub fn router() -> Router {
    let state = Arc::new(Shared {
        long: Arc::new(Semaphore::new(1)),
        quick: Arc::new(Semaphore::new(QUICK_AT_ONCE)),
    });
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/api/info", get(info))
        .route("/api/cancel", post(cancel))
        .route("/api/read", post(read_file))
        .route("/api/report", post(report_page))
        .route("/api/{question}", post(question).get(not_posted))
        .fallback(|| async {
            error_response(
                StatusCode::NOT_FOUND,
                RequestError::new("route", "", "no such route: see GET /api/info"),
            )
        })
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .with_state(state)
}

fn error_response(status: StatusCode, e: RequestError) -> Response {
    (status, Json(e)).into_response()
}

/// A library error as an HTTP answer: bad input 400 with `{field, value, reason}`.
fn error_of(e: &Error) -> (StatusCode, RequestError) {
    match e {
        Error::Request(r) => (StatusCode::BAD_REQUEST, r.clone()),
        Error::Interrupted => (
            StatusCode::SERVICE_UNAVAILABLE,
            RequestError::new("", "", "cancelled"),
        ),
        Error::Output(m) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            RequestError::new("", "", m.clone()),
        ),
        e => (
            StatusCode::BAD_REQUEST,
            RequestError::new("", "", e.to_string()),
        ),
    }
}

#[derive(Serialize)]
struct RobotInfo {
    name: String,
    layouts: Vec<(String, [f64; 11])>,
    capacity_n: Option<[f64; 4]>,
    /// The bored holes of its `built` catalogue, per anchor (base 1-4, mobile 1-3).
    holes: [Vec<pkm_core::holes::Hole>; 7],
}

#[derive(Serialize)]
struct Info {
    version: &'static str,
    questions: [&'static str; 10],
    max_body_bytes: usize,
    robots: Vec<RobotInfo>,
    exercises: Vec<(String, String, f64)>,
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
        questions: QUESTIONS,
        max_body_bytes: MAX_BODY_BYTES,
        robots,
        exercises,
    })
    .into_response()
}

/// A question asked with GET: 405 for a question (it takes a POSTed request), 404 otherwise.
async fn not_posted(Path(q): Path<String>) -> Response {
    if QUESTIONS.contains(&q.as_str()) {
        error_response(
            StatusCode::METHOD_NOT_ALLOWED,
            RequestError::new("method", "GET", "POST the request JSON to this question"),
        )
    } else {
        error_response(
            StatusCode::NOT_FOUND,
            RequestError::new("route", &q, "no such route: see GET /api/info"),
        )
    }
}

/// A file the page was given (dropped or chosen): its name and text.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRequest {
    /// `trajectory` (a trajectory or prescription TOML, or a lab 100 Hz pose file), `lab` (a
    /// lab folder's pose, length and force files, in `files`), `robot` (a robot TOML) or
    /// `catalogue` (a hole catalogue TOML).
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
            "a file is a `trajectory`, a `lab` folder, a `robot` or a `catalogue`",
        ))),
    }
}

async fn read_file(body: Bytes) -> Response {
    match tokio::task::spawn_blocking(move || read_text(&body)).await {
        Ok(Ok(v)) => Json(v).into_response(),
        Ok(Err(e)) => {
            let (status, r) = error_of(&e);
            error_response(status, r)
        }
        Err(e) => error_response(
            StatusCode::INTERNAL_SERVER_ERROR,
            RequestError::new("", "", e.to_string()),
        ),
    }
}

/// The HTML report of exercises on a layout (`pkm report`'s page, its figures inline), for a
/// download: `{"html": …}`.
fn report_html(body: &[u8]) -> Result<serde_json::Value> {
    let (model, exercises, options) = parse::<pkm_core::request::ReportRequest>(body)?.prepare()?;
    let report = pkm_report::sections::exercises_report(
        std::slice::from_ref(&model),
        &exercises,
        &options,
        &|| {},
    )?;
    Ok(serde_json::json!({ "html": pkm_report::html::render(&report) }))
}

async fn report_page(State(state): State<AppState>, body: Bytes) -> Response {
    let Ok(permit) = state.quick.clone().acquire_owned().await else {
        return error_response(
            StatusCode::SERVICE_UNAVAILABLE,
            RequestError::new("", "", "the server is shutting down"),
        );
    };
    match tokio::task::spawn_blocking(move || {
        let r = report_html(&body);
        drop(permit);
        r
    })
    .await
    {
        Ok(Ok(v)) => Json(v).into_response(),
        Ok(Err(e)) => {
            let (status, r) = error_of(&e);
            error_response(status, r)
        }
        Err(e) => error_response(
            StatusCode::INTERNAL_SERVER_ERROR,
            RequestError::new("", "", e.to_string()),
        ),
    }
}

async fn cancel() -> Response {
    pkm_core::interrupt::request();
    Json(serde_json::json!({"cancelled": true})).into_response()
}

#[derive(Deserialize)]
struct StreamParam {
    #[serde(default)]
    stream: Option<String>,
}

/// What a computation says while it runs.
#[derive(Debug)]
pub enum Update {
    /// `(done, total)` (total 0 when unknown).
    Progress(usize, usize),
    /// A line to show before the answer (e.g. what certify's box budget allows).
    Note(String),
}

/// Where a computation's updates go.
type Progress = mpsc::UnboundedSender<Update>;

/// Parse a request body, naming what is wrong.
fn parse<T: serde::de::DeserializeOwned>(body: &[u8]) -> Result<T> {
    serde_json::from_slice(body).map_err(|e| {
        let field = match e.classify() {
            serde_json::error::Category::Data => "request",
            _ => "body",
        };
        Error::Request(RequestError::new(field, "", e.to_string()))
    })
}

fn json_of<T: Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::Output(format!("cannot write JSON: {e}")))
}

/// Answer `question` for `body`, reporting progress: the JSON the CLI prints.
pub fn answer(question: &str, body: &[u8], progress: &Progress) -> Result<serde_json::Value> {
    let tick = |d: usize, t: usize| {
        let _ = progress.send(Update::Progress(d, t));
    };
    match question {
        "pose" => json_of(&parse::<PoseRequest>(body)?.run()?),
        "fk" => match parse::<FkRequest>(body)?.run()? {
            FkAnswer::One(r) => json_of(&r),
            FkAnswer::All(all) => json_of(&all),
        },
        "check" => json_of(&parse::<CheckRequest>(body)?.run(&tick)?),
        "exercise" => json_of(&parse::<ExerciseRequest>(body)?.run(&tick)?),
        "certify" => {
            let request = parse::<CertifyRequest>(body)?;
            request.validate()?;
            if let Some(note) = request.budget_note()? {
                let _ = progress.send(Update::Note(note));
            }
            json_of(&request.run_with(&|p| tick(p.pieces_done, p.pieces))?)
        }
        "export" => {
            // The files come back in the answer (for a download); nothing is written here.
            let p = parse::<ExportRequest>(body)?.prepare()?;
            let name = pkm_report::export::file_stem(
                &p.name
                    .clone()
                    .unwrap_or_else(|| format!("{}_{}", p.trajectory.name(), p.model.label())),
            );
            let (outcome, files) = pkm_report::export::export_contents(
                &p.model,
                &p.trajectory,
                p.rate_hz,
                &p.options,
                p.tolerance.as_ref(),
                std::path::Path::new(""),
                &name,
            )?;
            let mut v = json_of(&outcome)?;
            let files: serde_json::Map<String, serde_json::Value> = files
                .into_iter()
                .map(|(path, bytes)| {
                    (
                        path.display().to_string(),
                        serde_json::Value::String(String::from_utf8_lossy(&bytes).into_owned()),
                    )
                })
                .collect();
            v["files"] = serde_json::Value::Object(files);
            Ok(v)
        }
        "optimize" => {
            let r: OptimizeRequest = parse(body)?;
            r.validate()?;
            let total = r.starts * r.seeds;
            let done = std::sync::atomic::AtomicUsize::new(0);
            json_of(&r.run(&|| {
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                tick(d, total);
            })?)
        }
        "holes" => match parse::<HolesRequest>(body)?.run(&|d, t| tick(d, t))? {
            HolesReply::Best(b) => json_of(&b),
            HolesReply::Suggest(s) => json_of(&s),
        },
        "plan" => {
            let r: PlanRequest = parse(body)?;
            json_of(&r.run(&|k| tick(k, 0))?)
        }
        "study" => {
            let r: StudyRequest = parse(body)?;
            let done = std::sync::atomic::AtomicUsize::new(0);
            json_of(&r.run(&|| {
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                tick(d, 0);
            })?)
        }
        q => Err(Error::Request(RequestError::new(
            "question",
            q,
            format!("not a question: expected one of {}", QUESTIONS.join(", ")),
        ))),
    }
}

/// Stops the long computation when the client goes away before it ends.
struct CancelOnDrop {
    done: Arc<AtomicBool>,
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if !self.done.load(Ordering::SeqCst) {
            pkm_core::interrupt::request();
        }
    }
}

/// 413 with the cap.
fn too_large() -> Response {
    error_response(
        StatusCode::PAYLOAD_TOO_LARGE,
        RequestError::new(
            "body",
            "",
            format!("the request body is larger than {MAX_BODY_BYTES} bytes"),
        ),
    )
}

async fn question(
    State(state): State<AppState>,
    Path(q): Path<String>,
    Query(params): Query<StreamParam>,
    headers: HeaderMap,
    body: Body,
) -> Response {
    // Refused on its announced length, before a byte of it is read.
    let announced = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if announced.is_some_and(|n| n > MAX_BODY_BYTES as u64) {
        return too_large();
    }
    let body: Bytes = match axum::body::to_bytes(body, MAX_BODY_BYTES).await {
        Ok(b) => b,
        Err(_) => return too_large(),
    };
    if !QUESTIONS.contains(&q.as_str()) {
        return error_response(
            StatusCode::NOT_FOUND,
            RequestError::new(
                "question",
                &q,
                format!("not a question: expected one of {}", QUESTIONS.join(", ")),
            ),
        );
    }
    let stream = params.stream.as_deref().is_some_and(|s| s != "0");
    let long = is_long(&q);
    let permit = if long {
        match state.long.clone().try_acquire_owned() {
            Ok(p) => p,
            Err(_) => {
                return error_response(
                    StatusCode::CONFLICT,
                    RequestError::new(
                        "question",
                        &q,
                        "another long computation is running: wait for it or POST /api/cancel",
                    ),
                )
            }
        }
    } else {
        match state.quick.clone().acquire_owned().await {
            Ok(p) => p,
            Err(_) => {
                return error_response(
                    StatusCode::SERVICE_UNAVAILABLE,
                    RequestError::new("", "", "the server is shutting down"),
                )
            }
        }
    };
    if long {
        pkm_core::interrupt::clear();
    }
    let (tx, rx) = mpsc::unbounded_channel();
    let done = Arc::new(AtomicBool::new(false));
    let guard = long.then(|| CancelOnDrop { done: done.clone() });
    let finished = done.clone();
    let work = tokio::task::spawn_blocking(move || {
        let r = answer(&q, &body, &tx);
        finished.store(true, Ordering::SeqCst);
        drop(permit);
        r
    });
    if !stream {
        let _guard = guard;
        return match work.await {
            Ok(Ok(v)) => Json(v).into_response(),
            Ok(Err(e)) => {
                let (status, r) = error_of(&e);
                error_response(status, r)
            }
            Err(e) => error_response(
                StatusCode::INTERNAL_SERVER_ERROR,
                RequestError::new("", "", format!("the computation failed: {e}")),
            ),
        };
    }
    // Progress events until the work ends, then its answer; dropping the stream (the client
    // went away) drops the guard, which stops a long computation.
    let events = futures_util::stream::unfold(
        (rx, Some(work), guard, false),
        |(mut rx, work, guard, ended)| async move {
            if ended {
                return None;
            }
            let mut work = work?;
            tokio::select! {
                biased;
                Some(update) = rx.recv() => {
                    let ev = match update {
                        Update::Progress(d, t) => Event::default()
                            .event("progress")
                            .data(format!("{{\"done\":{d},\"total\":{t}}}")),
                        Update::Note(n) => Event::default()
                            .event("note")
                            .data(serde_json::json!({ "note": n }).to_string()),
                    };
                    Some((Ok::<_, std::convert::Infallible>(ev), (rx, Some(work), guard, false)))
                }
                r = &mut work => {
                    let ev = match r {
                        Ok(Ok(v)) => Event::default().event("answer").data(v.to_string()),
                        Ok(Err(Error::Interrupted)) => {
                            Event::default().event("cancelled").data("{}")
                        }
                        Ok(Err(e)) => Event::default()
                            .event("error")
                            .data(serde_json::to_string(&error_of(&e).1).unwrap_or_default()),
                        Err(e) => Event::default().event("error").data(
                            serde_json::to_string(&RequestError::new("", "", e.to_string()))
                                .unwrap_or_default(),
                        ),
                    };
                    Some((Ok(ev), (rx, None, guard, true)))
                }
            }
        },
    );
    let mut response = Sse::new(events)
        .keep_alive(KeepAlive::default())
        .into_response();
    response
        .headers_mut()
        .insert(header::CACHE_CONTROL, "no-store".parse().expect("a header"));
    response
}

/// `pkm serve`.
pub fn serve_cmd(a: &ServeArgs) -> Result<i32> {
    let ip: IpAddr = a.host.parse().map_err(|_| {
        Error::input(format!(
            "--host: '{}' is not an IP address (e.g. 127.0.0.1 or ::1)",
            a.host
        ))
    })?;
    if !ip.is_loopback() {
        eprintln!(
            "pkm: warning: serving on {ip}, reachable from other machines: anyone who can reach \
             it can run computations on this one"
        );
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| Error::Output(format!("cannot start the server's runtime: {e}")))?;
    runtime.block_on(async move {
        let addr = SocketAddr::new(ip, a.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| Error::io(addr, "bind", e))?;
        let local = listener
            .local_addr()
            .map_err(|e| Error::io(addr, "bind", e))?;
        let url = format!("http://{local}/");
        println!("pkm serve: {url} (Ctrl-C stops it)");
        if a.open {
            open_browser(&url);
        }
        axum::serve(listener, router())
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
                pkm_core::interrupt::request();
                eprintln!("pkm serve: stopping");
            })
            .await
            .map_err(|e| Error::Output(format!("the server stopped: {e}")))
    })?;
    Ok(0)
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
