//! Progress reporting of a sweep run.
//!
//! Owns: the terminal bar (indicatif: runs done/total, runs/s, ETA, failures) when stderr is a
//! terminal, and otherwise a plain status line on stderr every 30 s (batch logs), both behind
//! the [`Progress`] trait the runner calls; the ETA rule ([`eta_secs`]).
//!
//! ETA: the runs of a shard are taken in grid order, and their cost follows the grid (a
//! `ring.model` axis puts the slow flexible-ring runs after the rigid ones; the steps per run
//! change along a speed axis), so the mean rate so far extrapolates the cheap start. The ETA is
//! the remaining runs at the slower of the mean rate and the recent rate (indicatif's smoothed
//! rate on the bar; the rate since the previous line for the plain lines): it follows a
//! slowdown as soon as it shows, and never assumes a speed-up.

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
                    "{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} runs  {per_sec}  ETA {slow_eta}  {msg}",
                )
                .expect("valid template")
                .with_key(
                    "slow_eta",
                    |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                        let eta = eta_secs(
                            s.len().unwrap_or(0),
                            s.pos(),
                            s.elapsed().as_secs_f64(),
                            Some(s.per_sec()),
                        );
                        let _ = write!(w, "{}", eta_text(eta));
                    },
                ),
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

    /// The status line; `prev` is the (time, runs done) of the previous line, for the recent
    /// rate of the ETA.
    fn line(label: &str, c: &Counts, t0: Instant, prev: Option<(Instant, u64)>) -> String {
        let done = c.done.load(Ordering::Relaxed);
        let todo = c.todo.load(Ordering::Relaxed);
        let secs = t0.elapsed().as_secs_f64();
        let rate = done as f64 / secs.max(1e-9);
        let recent = prev.and_then(|(t, d)| {
            let dt = t.elapsed().as_secs_f64();
            (dt > 0.0).then(|| done.saturating_sub(d) as f64 / dt)
        });
        let eta = eta_text(eta_secs(todo, done, secs, recent));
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
        emit(&self.sink, &Self::line(&self.label, &self.counts, t0, None));
        let counts = self.counts.clone();
        let label = self.label.clone();
        let (interval, sink) = (self.interval, self.sink.clone());
        let poll = interval.min(Duration::from_millis(50));
        let h = std::thread::spawn(move || {
            let mut last = (Instant::now(), 0);
            while !counts.stop.load(Ordering::Relaxed) {
                std::thread::sleep(poll);
                if last.0.elapsed() >= interval {
                    emit(&sink, &Self::line(&label, &counts, t0, Some(last)));
                    last = (Instant::now(), counts.done.load(Ordering::Relaxed));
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
            emit(&self.sink, &Self::line(&self.label, &self.counts, t0, None));
        }
    }
}

/// Seconds left for `todo - done` runs after `elapsed_s` seconds, at the slower of the mean
/// rate and `recent_rate` (runs/s; ignored when absent or not positive): `None` before the
/// first run is done.
pub fn eta_secs(todo: u64, done: u64, elapsed_s: f64, recent_rate: Option<f64>) -> Option<f64> {
    if done == 0 || elapsed_s <= 0.0 {
        return None;
    }
    let mean = done as f64 / elapsed_s;
    let rate = match recent_rate {
        Some(r) if r > 0.0 && r.is_finite() => r.min(mean),
        _ => mean,
    };
    Some(todo.saturating_sub(done) as f64 / rate)
}

fn eta_text(eta: Option<f64>) -> String {
    eta.map_or_else(|| "?".into(), |s| format!("{s:.0} s"))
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

    /// A shard whose runs slow down: the ETA uses the recent (slower) rate, not the mean one;
    /// a speed-up is not extrapolated.
    #[test]
    fn eta_follows_a_slowdown_and_ignores_a_speedup() {
        // 100 runs in 10 s (mean 10 runs/s), recently 2 runs/s: 900 left at 2/s.
        assert_eq!(eta_secs(1000, 100, 10.0, Some(2.0)), Some(450.0));
        // Recently faster than the mean: the mean rate.
        assert_eq!(eta_secs(1000, 100, 10.0, Some(50.0)), Some(90.0));
        assert_eq!(eta_secs(1000, 100, 10.0, None), Some(90.0));
        assert_eq!(eta_secs(1000, 100, 10.0, Some(0.0)), Some(90.0));
        assert_eq!(eta_secs(1000, 0, 10.0, Some(1.0)), None);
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
