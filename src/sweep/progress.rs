//! Progress reporting of a sweep run.
//!
//! Owns: the terminal bar (indicatif: runs done/total, runs/s, ETA, failures) when stderr is a
//! terminal, and otherwise a plain status line on stderr every 30 s (batch logs), both behind
//! the [`Progress`] trait the runner calls.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use crate::sweep::runner::Progress;

/// Interval of the plain status lines.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(30);

#[derive(Debug, Default)]
struct Counts {
    todo: AtomicU64,
    already: AtomicU64,
    done: AtomicU64,
    failed: AtomicU64,
    stop: AtomicBool,
}

/// Where the plain lines go (stderr, or a test's buffer).
type Sink = Arc<Mutex<Box<dyn Write + Send>>>;

/// Bar on a terminal, periodic lines otherwise.
pub struct Reporter {
    label: String,
    bar: Option<ProgressBar>,
    counts: Arc<Counts>,
    started: Mutex<Option<Instant>>,
    ticker: Mutex<Option<std::thread::JoinHandle<()>>>,
    interval: Duration,
    sink: Sink,
}

impl std::fmt::Debug for Reporter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reporter")
            .field("label", &self.label)
            .field("bar", &self.bar.is_some())
            .field("interval", &self.interval)
            .finish_non_exhaustive()
    }
}

fn emit(sink: &Sink, line: &str) {
    let mut w = sink.lock().expect("lock");
    let _ = writeln!(w, "{line}");
    let _ = w.flush();
}

impl Reporter {
    /// A reporter for shard `label`; `quiet` disables all output.
    pub fn new(label: &str, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(0);
            b.set_style(
                ProgressStyle::with_template(
                    "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} runs  {per_sec}  ETA {eta}  {msg}",
                )
                .expect("valid template"),
            );
            b.set_prefix(label.to_string());
            b
        });
        Self {
            label: label.into(),
            bar,
            counts: Arc::new(Counts::default()),
            started: Mutex::new(None),
            ticker: Mutex::new(None),
            interval: PLAIN_INTERVAL,
            sink: Arc::new(Mutex::new(Box::new(std::io::stderr()))),
        }
        .with_quiet(quiet)
    }

    /// A plain-line reporter (no bar) writing to `sink` every `interval`.
    pub fn plain(label: &str, interval: Duration, sink: Box<dyn Write + Send>) -> Self {
        Self {
            label: label.into(),
            bar: None,
            counts: Arc::new(Counts::default()),
            started: Mutex::new(None),
            ticker: Mutex::new(None),
            interval,
            sink: Arc::new(Mutex::new(sink)),
        }
    }

    fn with_quiet(self, quiet: bool) -> Self {
        if quiet {
            self.counts.stop.store(true, Ordering::Relaxed);
        }
        self
    }

    fn line(label: &str, c: &Counts, t0: Instant) -> String {
        let done = c.done.load(Ordering::Relaxed);
        let todo = c.todo.load(Ordering::Relaxed);
        let secs = t0.elapsed().as_secs_f64();
        let rate = done as f64 / secs.max(1e-9);
        let eta = if rate > 0.0 {
            format!("{:.0} s", (todo.saturating_sub(done)) as f64 / rate)
        } else {
            "?".into()
        };
        format!(
            "{label}: {done}/{todo} runs ({} done before), {rate:.2} runs/s, ETA {eta}, {} failed",
            c.already.load(Ordering::Relaxed),
            c.failed.load(Ordering::Relaxed)
        )
    }
}

impl Progress for Reporter {
    fn start(&self, todo: u64, already: u64) {
        self.counts.todo.store(todo, Ordering::Relaxed);
        self.counts.already.store(already, Ordering::Relaxed);
        let t0 = Instant::now();
        *self.started.lock().expect("lock") = Some(t0);
        if let Some(b) = &self.bar {
            b.set_length(todo);
            b.set_message("0 failed");
            return;
        }
        if self.counts.stop.load(Ordering::Relaxed) {
            return;
        }
        emit(&self.sink, &Self::line(&self.label, &self.counts, t0));
        let counts = self.counts.clone();
        let label = self.label.clone();
        let (interval, sink) = (self.interval, self.sink.clone());
        let poll = interval.min(Duration::from_millis(50));
        let h = std::thread::spawn(move || {
            let mut last = Instant::now();
            while !counts.stop.load(Ordering::Relaxed) {
                std::thread::sleep(poll);
                if last.elapsed() >= interval {
                    last = Instant::now();
                    emit(&sink, &Self::line(&label, &counts, t0));
                }
            }
        });
        *self.ticker.lock().expect("lock") = Some(h);
    }

    fn run_done(&self, failed: bool) {
        self.counts.done.fetch_add(1, Ordering::Relaxed);
        if failed {
            self.counts.failed.fetch_add(1, Ordering::Relaxed);
        }
        if let Some(b) = &self.bar {
            b.inc(1);
            if failed {
                b.set_message(format!(
                    "{} failed",
                    self.counts.failed.load(Ordering::Relaxed)
                ));
            }
        }
    }

    fn finish(&self) {
        let quiet = self.counts.stop.swap(true, Ordering::Relaxed);
        if let Some(h) = self.ticker.lock().expect("lock").take() {
            let _ = h.join();
        }
        if let Some(b) = &self.bar {
            b.finish();
        } else if !quiet && let Some(t0) = *self.started.lock().expect("lock") {
            emit(&self.sink, &Self::line(&self.label, &self.counts, t0));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Default)]
    struct Buf(Arc<Mutex<Vec<u8>>>);
    impl Write for Buf {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn plain_lines_at_start_every_interval_and_at_the_end() {
        let buf = Buf::default();
        let r = Reporter::plain("s 0/1", Duration::from_millis(20), Box::new(buf.clone()));
        r.start(10, 5);
        for i in 0..4 {
            r.run_done(i == 2);
        }
        // Wait until at least one periodic line is out (bounded, not a timing assertion).
        let t = Instant::now();
        while String::from_utf8_lossy(&buf.0.lock().unwrap())
            .lines()
            .count()
            < 2
        {
            assert!(t.elapsed() < Duration::from_secs(60), "no periodic line");
            std::thread::sleep(Duration::from_millis(10));
        }
        r.finish();
        let text = String::from_utf8(buf.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() >= 3, "{text}");
        assert!(
            lines[0].starts_with("s 0/1: 0/10 runs (5 done before)"),
            "{text}"
        );
        let last = lines.last().unwrap();
        assert!(
            last.starts_with("s 0/1: 4/10 runs (5 done before), "),
            "{text}"
        );
        assert!(
            last.contains("runs/s, ETA ") && last.ends_with(", 1 failed"),
            "{text}"
        );
        // After finish, no more lines.
        let n = lines.len();
        std::thread::sleep(Duration::from_millis(60));
        assert_eq!(
            String::from_utf8_lossy(&buf.0.lock().unwrap())
                .lines()
                .count(),
            n
        );
    }
}
