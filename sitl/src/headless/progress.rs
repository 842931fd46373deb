//! Progress of long headless work (`octolink batch`, `sweep`, `compare`): the one home of it.
//!
//! On a terminal (stderr is a TTY) an indicatif bar on stderr; otherwise plain lines on stderr,
//! one per tenth of the work and one at the end (`batch: 300/1000 (30%)`), so logs of CI, Slurm
//! or Kubernetes stay short and readable. [`Progress::hidden`] prints nothing (tests, library
//! callers). Never writes to stdout: stdout carries the commands' results. Thread-safe: rayon
//! workers call [`Progress::inc`] concurrently.
//!
//! May use `indicatif` and `std` only.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

enum Sink {
    Bar(ProgressBar),
    Lines,
    Hidden,
}

/// Counts finished items out of a known total and shows it (see the module documentation).
pub struct Progress {
    label: String,
    total: usize,
    done: AtomicUsize,
    sink: Sink,
}

impl Progress {
    /// A bar on a terminal, plain lines otherwise. `label` names the work (`batch`, `sweep`);
    /// `total` is the number of items, >= 0.
    pub fn new(label: &str, total: usize) -> Self {
        if std::io::stderr().is_terminal() {
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} ({percent}%, eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar());
            bar.set_style(style);
            bar.set_prefix(label.to_string());
            Self::with_sink(label, total, Sink::Bar(bar))
        } else {
            Self::with_sink(label, total, Sink::Lines)
        }
    }

    /// Plain lines on stderr whether or not it is a terminal.
    pub fn lines(label: &str, total: usize) -> Self {
        Self::with_sink(label, total, Sink::Lines)
    }

    /// Shows nothing; still counts.
    pub fn hidden(total: usize) -> Self {
        Self::with_sink("", total, Sink::Hidden)
    }

    fn with_sink(label: &str, total: usize, sink: Sink) -> Self {
        Self {
            label: label.to_string(),
            total,
            done: AtomicUsize::new(0),
            sink,
        }
    }

    /// Items finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }

    /// One more item finished.
    pub fn inc(&self) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        match &self.sink {
            Sink::Bar(bar) => bar.inc(1),
            Sink::Lines => {
                // A line each time the count crosses a tenth of the total (and at the end).
                let tenth = |n: usize| (n * 10).checked_div(self.total).unwrap_or(10);
                if done == self.total || tenth(done) != tenth(done - 1) {
                    let pct = (100 * done).checked_div(self.total).unwrap_or(100);
                    let mut err = std::io::stderr().lock();
                    // A closed stderr must not stop the work.
                    let _ = writeln!(err, "{}: {done}/{} ({pct}%)", self.label, self.total);
                }
            }
            Sink::Hidden => {}
        }
    }

    /// The work is over: clear the bar (plain lines need nothing).
    pub fn finish(&self) {
        if let Sink::Bar(bar) = &self.sink {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_from_many_threads() {
        let p = Progress::hidden(400);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| (0..100).for_each(|_| p.inc()));
            }
        });
        assert_eq!(p.done(), 400);
        let l = Progress::lines("test", 0);
        l.inc();
        assert_eq!(l.done(), 1);
        l.finish();
    }
}
