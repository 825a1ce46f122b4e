//! Cooperative cancellation of the computations (optimize, the study, the hole search,
//! certification, a check's builds): a caller that cannot kill the process — the Python module
//! on Ctrl-C, a server cancelling one job — cancels that job's [`CancelToken`], and its
//! computation returns [`Error::Interrupted`] at its next check (within a fraction of a second).
//!
//! A job runs on a thread pool of its own whose threads watch its token
//! ([`run_cancellable`], or [`crate::request::RunContext::cancelled_by`] for a question), so
//! cancelling it stops that job alone, and nothing is left set for the next one. There is no
//! process-wide switch.

use crate::error::{Error, Result};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

thread_local! {
    /// The token of the job this thread works for (the threads of its pool).
    static JOB: RefCell<Option<CancelToken>> = const { RefCell::new(None) };
}

/// True when the job this thread works for was cancelled.
pub fn requested() -> bool {
    JOB.with(|j| j.borrow().as_ref().is_some_and(CancelToken::is_cancelled))
}

/// `Err(Error::Interrupted)` when a stop was requested.
pub fn check() -> Result<()> {
    if requested() {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

/// One job's stop switch: cheap to clone (every clone is the same switch).
#[derive(Clone, Debug, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    /// A token not cancelled.
    pub fn new() -> CancelToken {
        CancelToken::default()
    }

    /// Ask the job to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// True once [`CancelToken::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Run `work` on a thread pool of its own (`threads` threads, 0 for one per core) whose threads
/// watch `token`: [`check`] and [`requested`] inside it (and in every parallel loop it starts)
/// see the token cancelled. Fails only when the pool cannot be started.
pub fn run_cancellable<R: Send>(
    token: &CancelToken,
    threads: usize,
    work: impl FnOnce() -> R + Send,
) -> Result<R> {
    let watched = token.clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|k| format!("pkm-job-{k}"))
        .start_handler(move |_| JOB.with(|j| *j.borrow_mut() = Some(watched.clone())))
        .build()
        .map_err(|e| Error::Output(format!("cannot start a job's threads: {e}")))?;
    Ok(pool.install(work))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jobs_token_stops_that_job_alone() {
        let (a, b) = (CancelToken::new(), CancelToken::new());
        a.cancel();
        // Every thread of a's pool sees it, inside parallel loops too; b's and others do not.
        let seen = run_cancellable(&a, 2, || {
            use rayon::prelude::*;
            (0..64).into_par_iter().all(|_| requested())
        })
        .unwrap();
        assert!(seen);
        assert!(run_cancellable(&b, 2, || check().is_ok()).unwrap());
        assert!(!requested());
        assert!(matches!(
            run_cancellable(&a, 1, check).unwrap(),
            Err(Error::Interrupted)
        ));
    }
}
