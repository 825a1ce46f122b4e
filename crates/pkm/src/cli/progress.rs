//! Progress bars on a terminal (indicatif), quiet with `--json` or when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// A progress bar that draws only on an interactive stderr, optionally only once the work has
/// run for a while (so quick runs stay silent).
pub struct Progress {
    bar: Option<ProgressBar>,
    shown_after: Option<(Instant, Duration)>,
}

impl Progress {
    /// A bar of `total` steps labelled `what`; hidden when `quiet` or stderr is not a terminal.
    pub fn new(total: u64, what: &str, quiet: bool) -> Self {
        Progress::drawn(total, what, quiet, ProgressDrawTarget::stderr())
    }

    fn drawn(total: u64, what: &str, quiet: bool, target: ProgressDrawTarget) -> Self {
        if quiet || !std::io::stderr().is_terminal() {
            return Progress {
                bar: None,
                shown_after: None,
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
    }

    /// Set the position and the total (for work whose size is known only once it runs).
    pub fn set_of(&self, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.set_length(total);
            b.set_position(done);
            self.reveal();
        }
    }

    /// Remove the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
