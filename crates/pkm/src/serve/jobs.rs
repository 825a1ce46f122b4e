//! Running questions: each on a thread pool of its own that watches its own cancel token, so a
//! cancel, a client that leaves or a `DELETE /api/jobs/{id}` stops that job alone.
//!
//! Long questions (reach, certify, optimize, holes, plan, study) run one at a time; quick ones (pose,
//! fk, check, exercise, export) up to [`QUICK_AT_ONCE`] side by side, with at most
//! [`QUICK_WAITING`] more queued (beyond, 503 with a `Retry-After`).

use super::guard::error;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use pkm_core::error::{Error, RequestError, Result};
use pkm_core::interrupt::CancelToken;
use pkm_core::request::{AnyQuestion, Progress, RunContext};
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::{mpsc, OwnedSemaphorePermit, Semaphore};

/// Quick questions answered at once.
pub const QUICK_AT_ONCE: usize = 8;
/// Quick questions waiting for a place, at most.
pub const QUICK_WAITING: usize = 64;
/// Jobs started with `POST /api/jobs/…` whose events were not read to the end, at most.
pub const MAX_JOBS: usize = 16;

/// What a computation says while it runs, and how it ends.
#[derive(Debug)]
pub enum Update {
    /// How far it has come (a stage's total known when the stage begins).
    Progress(Progress),
    /// A line to show before the answer (e.g. what certify's box budget allows).
    Note(String),
    /// The answer.
    Answer(serde_json::Value),
    /// The error that ended it ([`Error::Interrupted`] when cancelled).
    Failed(Error),
}

/// A job started through the jobs API.
struct JobEntry {
    token: CancelToken,
    events: Option<mpsc::UnboundedReceiver<Update>>,
}

/// The server's places for jobs.
pub struct Runner {
    long: Arc<Semaphore>,
    quick: Arc<Semaphore>,
    waiting: AtomicUsize,
    /// The tokens of the jobs running, and whether each is long (what `POST /api/cancel`
    /// stops).
    running: Mutex<HashMap<u64, (CancelToken, bool)>>,
    jobs: Mutex<HashMap<String, JobEntry>>,
    next: AtomicUsize,
}

/// A started computation: its updates, its token and its place (held until it ends).
pub struct Started {
    /// Updates, the last one the answer or the failure.
    pub updates: mpsc::UnboundedReceiver<Update>,
    /// Its stop switch.
    pub token: CancelToken,
}

impl Default for Runner {
    fn default() -> Self {
        Runner {
            long: Arc::new(Semaphore::new(1)),
            quick: Arc::new(Semaphore::new(QUICK_AT_ONCE)),
            waiting: AtomicUsize::new(0),
            running: Mutex::new(HashMap::new()),
            jobs: Mutex::new(HashMap::new()),
            next: AtomicUsize::new(1),
        }
    }
}

impl Runner {
    async fn place(
        &self,
        question: &dyn AnyQuestion,
    ) -> std::result::Result<OwnedSemaphorePermit, Response> {
        let name = question.name();
        if question.long() {
            return self.long.clone().try_acquire_owned().map_err(|_| {
                error(
                    StatusCode::CONFLICT,
                    "question",
                    name,
                    "another long computation is running: wait for it, or cancel it (DELETE \
                     /api/jobs/{id}, or POST /api/cancel)",
                )
            });
        }
        if let Ok(p) = self.quick.clone().try_acquire_owned() {
            return Ok(p);
        }
        if self.waiting.fetch_add(1, Ordering::SeqCst) >= QUICK_WAITING {
            self.waiting.fetch_sub(1, Ordering::SeqCst);
            let mut r = error(
                StatusCode::SERVICE_UNAVAILABLE,
                "question",
                name,
                format!(
                    "{QUICK_AT_ONCE} questions are being answered and {QUICK_WAITING} wait: try \
                     again in a second"
                ),
            );
            r.headers_mut()
                .insert(header::RETRY_AFTER, header::HeaderValue::from_static("1"));
            return Err(r);
        }
        let p = self.quick.clone().acquire_owned().await;
        self.waiting.fetch_sub(1, Ordering::SeqCst);
        p.map_err(|_| {
            error(
                StatusCode::SERVICE_UNAVAILABLE,
                "",
                "",
                "the server is shutting down",
            )
        })
    }

    /// Start `question` on `body`: refused (409/503) when it has no place.
    pub async fn start(
        self: &Arc<Self>,
        question: &'static dyn AnyQuestion,
        body: axum::body::Bytes,
    ) -> std::result::Result<Started, Response> {
        let permit = self.place(question).await?;
        let token = CancelToken::new();
        let long = question.long();
        let key = self.next.fetch_add(1, Ordering::Relaxed) as u64;
        lock(&self.running).insert(key, (token.clone(), long));
        let (tx, rx) = mpsc::unbounded_channel();
        let (watched, runner) = (token.clone(), self.clone());
        tokio::task::spawn_blocking(move || {
            // Long jobs use every core; quick ones two threads, so that a check stays quick
            // beside a long job.
            let threads = if long { 0 } else { 2 };
            let on_progress = |p: Progress| {
                let _ = tx.send(Update::Progress(p));
            };
            let on_note = |n: &str| {
                let _ = tx.send(Update::Note(n.to_string()));
            };
            let cx = RunContext::new()
                .on_progress(&on_progress)
                .on_note(&on_note)
                .cancelled_by(watched, threads);
            let result = question.answer_json(&body, &cx);
            // The place is free before the client hears the end: it may ask again at once.
            lock(&runner.running).remove(&key);
            drop(permit);
            let _ = tx.send(match result {
                Ok(v) => Update::Answer(v),
                Err(e) => Update::Failed(e),
            });
        });
        Ok(Started { updates: rx, token })
    }

    /// Stop every job running (the server is shutting down).
    pub fn cancel_all(&self) {
        for (t, _) in lock(&self.running).values() {
            t.cancel();
        }
    }

    /// Stop every long job running; how many there were.
    pub fn cancel_long(&self) -> usize {
        let running = lock(&self.running);
        let long: Vec<_> = running.values().filter(|(_, long)| *long).collect();
        for (t, _) in &long {
            t.cancel();
        }
        long.len()
    }

    /// Start a job kept under an id for `GET /api/jobs/{id}/events`.
    pub async fn start_job(
        self: &Arc<Self>,
        question: &'static dyn AnyQuestion,
        body: axum::body::Bytes,
    ) -> std::result::Result<String, Response> {
        if lock(&self.jobs).len() >= MAX_JOBS {
            return Err(error(
                StatusCode::SERVICE_UNAVAILABLE,
                "jobs",
                "",
                format!(
                    "{MAX_JOBS} jobs are waiting for their events to be read: read or delete one"
                ),
            ));
        }
        let started = self.start(question, body).await?;
        let mut random = [0u8; 8];
        let _ = getrandom::fill(&mut random);
        let id = format!(
            "{}-{}",
            self.next.fetch_add(1, Ordering::Relaxed),
            random
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect::<String>()
        );
        lock(&self.jobs).insert(
            id.clone(),
            JobEntry {
                token: started.token,
                events: Some(started.updates),
            },
        );
        Ok(id)
    }

    /// The events of job `id` (once), with its token; the job is forgotten when they end.
    pub fn take_events(
        &self,
        id: &str,
    ) -> std::result::Result<(mpsc::UnboundedReceiver<Update>, CancelToken), Response> {
        let mut jobs = lock(&self.jobs);
        let Some(job) = jobs.get_mut(id) else {
            return Err(no_job(id));
        };
        match job.events.take() {
            Some(rx) => Ok((rx, job.token.clone())),
            None => Err(error(
                StatusCode::CONFLICT,
                "id",
                id,
                "this job's events are being read already",
            )),
        }
    }

    /// Forget job `id` (its events were read to the end).
    pub fn forget(&self, id: &str) {
        lock(&self.jobs).remove(id);
    }

    /// Cancel job `id` and forget it.
    pub fn delete(&self, id: &str) -> Response {
        match lock(&self.jobs).remove(id) {
            Some(job) => {
                job.token.cancel();
                axum::Json(serde_json::json!({ "id": id, "cancelled": true })).into_response()
            }
            None => no_job(id),
        }
    }
}

fn no_job(id: &str) -> Response {
    error(
        StatusCode::NOT_FOUND,
        "id",
        id,
        "no such job (finished and read, deleted, or never started)",
    )
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic while holding it leaves plain data behind: keep serving.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A failure as an HTTP status and its JSON ([`super::error::ApiError`]'s).
pub fn error_of(e: &Error) -> (StatusCode, RequestError) {
    let a = super::error::ApiError::from(e);
    (a.status, a.error)
}

/// Stops a job when the client waiting for it goes away before it ends.
pub struct CancelOnDrop(Option<CancelToken>);

impl CancelOnDrop {
    /// Watch `token`.
    pub fn new(token: CancelToken) -> CancelOnDrop {
        CancelOnDrop(Some(token))
    }

    /// The job ended: dropping the guard stops nothing.
    pub fn disarm(mut self) {
        self.0 = None;
    }
}

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(t) = &self.0 {
            t.cancel();
        }
    }
}

/// The result a computation's updates end with, skipping its progress.
pub async fn outcome(mut updates: mpsc::UnboundedReceiver<Update>) -> Result<serde_json::Value> {
    while let Some(u) = updates.recv().await {
        match u {
            Update::Answer(v) => return Ok(v),
            Update::Failed(e) => return Err(e),
            Update::Progress(_) | Update::Note(_) => {}
        }
    }
    Err(Error::Output(
        "the computation ended without an answer".into(),
    ))
}
