//! Progress on stderr: a bar on a terminal (indicatif, hidden with `--json`); when stderr is
//! not a terminal (a log file, a pipe), a plain line every [`LOG_EVERY`] once the work has run
//! that long, with the share done and an estimate of the time left — with or without `--json`,
//! whose answer is on stdout.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often a long run writes its progress line when stderr is not a terminal.
pub const LOG_EVERY: Duration = Duration::from_secs(10);

/// A progress indicator: a bar on an interactive stderr (optionally only once the work has run
/// for a while, so quick runs stay silent), progress lines otherwise.
pub struct Progress {
    bar: Option<ProgressBar>,
    shown_after: Option<(Instant, Duration)>,
    log: Option<LogLines>,
}

/// Progress lines for a stderr that is not a terminal, written by a timer thread (a stage may
/// run long between two steps).
struct LogLines {
    state: Arc<LogState>,
    timer: Option<std::thread::JoinHandle<()>>,
}

struct LogState {
    what: String,
    /// The stage of a staged run (the study's), shown after `what`.
    stage: Mutex<String>,
    start: Instant,
    last: Mutex<Instant>,
    done: AtomicU64,
    total: AtomicU64,
    finished: AtomicBool,
}

impl LogLines {
    fn new(what: &str, total: u64) -> LogLines {
        let now = Instant::now();
        let state = Arc::new(LogState {
            what: what.to_string(),
            stage: Mutex::new(String::new()),
            start: now,
            last: Mutex::new(now),
            done: AtomicU64::new(0),
            total: AtomicU64::new(total),
            finished: AtomicBool::new(false),
        });
        let s = state.clone();
        let timer = std::thread::Builder::new()
            .name("progress".into())
            .spawn(move || {
                while !s.finished.load(Ordering::Relaxed) {
                    std::thread::park_timeout(Duration::from_millis(250));
                    if !s.finished.load(Ordering::Relaxed) {
                        s.tick();
                    }
                }
            })
            .ok();
        LogLines { state, timer }
    }

    fn finish(&mut self) {
        self.state.finished.store(true, Ordering::Relaxed);
        if let Some(t) = self.timer.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

impl Drop for LogLines {
    fn drop(&mut self) {
        self.finish();
    }
}

impl LogState {
    fn tick(&self) {
        let now = Instant::now();
        let Ok(mut last) = self.last.lock() else {
            return;
        };
        if now.duration_since(*last) < LOG_EVERY {
            return;
        }
        *last = now;
        let (done, total) = (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        );
        let elapsed = now.duration_since(self.start).as_secs_f64();
        let what = match self.stage.lock().map(|s| s.clone()) {
            Ok(s) if !s.is_empty() => format!("{}, {s}", self.what),
            _ => self.what.clone(),
        };
        // Within a stage: the estimate is the stage's.
        eprintln!("{}", log_line(&what, done, total, elapsed));
    }
}

/// `what: 12/40 (30 %) after 21 s, about 49 s left` (no estimate before any step is done).
fn log_line(what: &str, done: u64, total: u64, elapsed_s: f64) -> String {
    let mut s = format!("progress: {what}: {done}");
    if total > 0 {
        let share = done as f64 / total as f64;
        s.push_str(&format!("/{total} ({:.0} %)", 100.0 * share));
        s.push_str(&format!(" after {elapsed_s:.0} s"));
        if done > 0 && done < total {
            let left = elapsed_s * (total - done) as f64 / done as f64;
            s.push_str(&format!(", about {left:.0} s left"));
        }
    } else if done == 0 {
        // Work that counts no steps yet (a stage without progress of its own).
        s = format!("progress: {what}: still running after {elapsed_s:.0} s");
    } else {
        s.push_str(&format!(" after {elapsed_s:.0} s"));
    }
    s
}

impl Progress {
    /// A bar of `total` steps labelled `what`; on a terminal hidden when `quiet`.
    pub fn new(total: u64, what: &str, quiet: bool) -> Self {
        Progress::drawn(total, what, quiet, ProgressDrawTarget::stderr())
    }

    fn drawn(total: u64, what: &str, quiet: bool, target: ProgressDrawTarget) -> Self {
        if !std::io::stderr().is_terminal() {
            return Progress {
                bar: None,
                shown_after: None,
                log: Some(LogLines::new(what, total)),
            };
        }
        if quiet {
            return Progress {
                bar: None,
                shown_after: None,
                log: None,
            };
        }
        let bar = ProgressBar::with_draw_target(Some(total), target);
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} ({elapsed})")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar.set_message(what.to_string());
        Progress {
            bar: Some(bar),
            shown_after: None,
            log: None,
        }
    }

    /// Like [`Progress::new`], but the bar appears only when the work is still running after
    /// `delay`.
    pub fn delayed(total: u64, what: &str, quiet: bool, delay: Duration) -> Self {
        // Hidden from the start: nothing is drawn before the delay.
        let mut p = Progress::drawn(total, what, quiet, ProgressDrawTarget::hidden());
        if p.bar.is_some() {
            p.shown_after = Some((Instant::now(), delay));
        }
        p
    }

    fn reveal(&self) {
        if let (Some(b), Some((start, delay))) = (&self.bar, self.shown_after) {
            if b.is_hidden() && start.elapsed() >= delay {
                b.set_draw_target(ProgressDrawTarget::stderr());
            }
        }
    }

    /// One more step done.
    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
            self.reveal();
        }
        if let Some(l) = &self.log {
            l.state.done.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Set the position and the total (for work whose size is known only once it runs).
    pub fn set_of(&self, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.set_length(total);
            b.set_position(done);
            self.reveal();
        }
        if let Some(l) = &self.log {
            l.state.done.store(done, Ordering::Relaxed);
            l.state.total.store(total, Ordering::Relaxed);
        }
    }

    /// A new stage of the work: its name, position and total.
    pub fn set_stage(&self, stage: &str, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.set_message(stage.to_string());
        }
        if let Some(l) = &self.log {
            if let Ok(mut s) = l.state.stage.lock() {
                if *s != stage {
                    *s = stage.to_string();
                }
            }
        }
        self.set_of(done, total);
    }

    /// Show a question's progress: its stage, position and total.
    pub fn show(&self, p: pkm_core::request::Progress) {
        match p.stage {
            Some(stage) => self.set_stage(stage, p.done as u64, p.total as u64),
            None => self.set_of(p.done as u64, p.total as u64),
        }
    }

    /// Run `question`, this indicator following its progress; finished when it ends.
    pub fn run<Q: pkm_core::request::Question>(&self, question: &Q) -> pkm_core::Result<Q::Answer> {
        let on_progress = |p| self.show(p);
        let answer = question.run(&pkm_core::request::RunContext::new().on_progress(&on_progress));
        self.finish();
        answer
    }

    /// Remove the bar (or stop the lines).
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if let Some(l) = &self.log {
            l.state.finished.store(true, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::log_line;

    #[test]
    fn a_progress_line_says_the_share_done_and_the_time_left() {
        assert_eq!(
            log_line("layouts", 30, 120, 20.0),
            "progress: layouts: 30/120 (25 %) after 20 s, about 60 s left"
        );
        assert_eq!(
            log_line("pieces proven", 0, 40, 12.0),
            "progress: pieces proven: 0/40 (0 %) after 12 s"
        );
        assert_eq!(
            log_line("check", 3, 0, 11.0),
            "progress: check: 3 after 11 s"
        );
        assert_eq!(
            log_line("check", 0, 0, 20.0),
            "progress: check: still running after 20 s"
        );
    }
}
