//! Execution: one shard of a plan on a local rayon pool, isolated runs, batched commits.
//!
//! Owns: the walk over the shard's index range skipping the runs already committed (lazy: no
//! list of pending runs is built), the grouping into batches aligned to multiples of the batch size (so the same batch gets the
//! same part name in every process), the workers (each run under `catch_unwind` plus the run
//! function's typed error: a failed run is a `failed` row, the sweep goes on) and the collector
//! that commits each batch as soon as all its runs are in, and the early stop ([`Stop`]: no run
//! is started once it is requested, the runs under way finish, and every finished run is
//! committed, those of unfinished batches as a part of their own). Generic over the run
//! function so the solver is one argument at the binary edge.

use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::model::system::System;
use crate::post::record::{METRIC_COLUMNS, OutputOptions, RunOutput};
use crate::post::run::Continued;
use crate::solve::run::{Caches, Handover};
use crate::sweep::plan::{Plan, Resolved};
use crate::sweep::rng;
use crate::sweep::store::{self, ChainRecord, Layout, RunRecord, Schemas, StoreError};

/// What the progress reporter is told.
pub trait Progress: Sync {
    /// Called once with the number of runs to do now and already done in the shard.
    fn start(&self, todo: u64, already: u64);
    /// Called after each finished run (failed or not).
    fn run_done(&self, failed: bool);
    /// Called after each committed batch.
    fn committed(&self, _runs: usize) {}
    /// Called at the end.
    fn finish(&self) {}
}

/// A silent reporter.
#[derive(Debug, Default)]
pub struct Quiet;

impl Progress for Quiet {
    fn start(&self, _: u64, _: u64) {}
    fn run_done(&self, _: bool) {}
}

/// Threads committing complete batches: two, so that one batch is encoded while another waits
/// for its fsyncs (independent of the worker count; they are idle unless runs are very fast).
pub const COMMITTERS: usize = 2;

/// Which part of the plan to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSel {
    /// Shard index.
    pub index: u64,
    /// Shard count.
    pub count: u64,
}

/// Options of a run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// Shard.
    pub shard: ShardSel,
    /// `--resume`: the dataset must exist.
    pub resume: bool,
}

/// A request to stop a shard before its end, shared between whoever asks (a signal handler,
/// a test) and the workers, which read it before they start each run. Zero means "go on"; any
/// other value is the reason, by convention the number of the signal that asked.
#[derive(Debug, Clone, Default)]
pub struct Stop(Arc<AtomicUsize>);

impl Stop {
    /// A stop not requested yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The flag itself, for a signal handler to store its signal number into.
    pub fn flag(&self) -> Arc<AtomicUsize> {
        self.0.clone()
    }

    /// Ask the shard to stop, for `reason` (non-zero; zero is taken as 1).
    pub fn request(&self, reason: usize) {
        self.0.store(reason.max(1), Ordering::SeqCst);
    }

    /// The reason, once a stop was requested.
    pub fn requested(&self) -> Option<usize> {
        match self.0.load(Ordering::SeqCst) {
            0 => None,
            r => Some(r),
        }
    }
}

/// Result of running a shard.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// Runs in the shard.
    pub in_shard: u64,
    /// Runs already committed before this invocation.
    pub already_done: u64,
    /// Runs computed now.
    pub computed: u64,
    /// Of those, failed.
    pub failed_now: u64,
    /// Failed runs in the shard in all (committed before or now).
    pub failed_total: u64,
    /// Parts quarantined by the start-up scan.
    pub quarantined: Vec<String>,
    /// Runs computed now with plausibility warnings (the `warnings` column).
    pub warned_now: u64,
    /// The warnings of the first [`WARNING_EXAMPLES`] of them, `run G: …`.
    pub warning_examples: Vec<String>,
    /// Seconds.
    pub seconds: f64,
    /// The [`Stop`] reason when the shard stopped before its end (its finished runs are
    /// committed; the rest are still to run); `None` when every run of the shard is done.
    pub interrupted: Option<usize>,
}

/// Runs whose warnings [`Summary::warning_examples`] spells out.
pub const WARNING_EXAMPLES: usize = 3;

/// Errors of a sweep run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EngineError {
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The thread pool could not be built.
    #[error("cannot build the thread pool: {0}")]
    Pool(String),
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

/// Check a run output against the metric contract ([`METRIC_COLUMNS`]): one value per column,
/// of the column's type or null. A violation fails the run, not the sweep.
pub fn check_output(o: &RunOutput) -> Result<(), String> {
    use crate::post::record::{ColumnType as T, Value as V};
    if o.metrics.len() != METRIC_COLUMNS.len() {
        return Err(format!(
            "run output has {} metrics, the contract has {} columns",
            o.metrics.len(),
            METRIC_COLUMNS.len()
        ));
    }
    for (c, v) in METRIC_COLUMNS.iter().zip(&o.metrics) {
        let ok = matches!(
            (c.ty, v),
            (_, V::Null)
                | (T::F64, V::F64(_))
                | (T::I64, V::I64(_))
                | (T::Str, V::Str(_))
                | (T::Bool, V::Bool(_))
                | (T::ListF64, V::ListF64(_))
        );
        if !ok {
            return Err(format!(
                "metric `{}` is {v:?}, the contract says {}",
                c.name,
                c.ty.as_str()
            ));
        }
    }
    Ok(())
}

/// A run function of the engine: one run of a system, optionally from a continuation chain
/// predecessor's end state, returning its output and (for a function that can continue a
/// chain) what it hands on. Any `Fn(&System, &OutputOptions, &Caches) -> Result<RunOutput, E>`
/// is one (it ignores the start state and hands nothing on, so its chained runs start on their
/// own); [`Simulate`] is the solver's, with continuation.
pub trait RunFn: Sync {
    /// Run `system` from `from` (ignored by a function that cannot continue a chain).
    fn run(
        &self,
        system: &System,
        opts: &OutputOptions,
        caches: &Caches,
        from: Option<&Handover>,
    ) -> Result<(RunOutput, Option<Continued>), String>;
}

impl<F, E> RunFn for F
where
    F: Fn(&System, &OutputOptions, &Caches) -> Result<RunOutput, E> + Sync,
    E: std::fmt::Display,
{
    fn run(
        &self,
        system: &System,
        opts: &OutputOptions,
        caches: &Caches,
        _from: Option<&Handover>,
    ) -> Result<(RunOutput, Option<Continued>), String> {
        self(system, opts, caches)
            .map(|o| (o, None))
            .map_err(|e| e.to_string())
    }
}

/// The solver's run function ([`crate::post::run::simulate_from`]): continues chains.
#[derive(Debug, Clone, Copy, Default)]
pub struct Simulate;

impl RunFn for Simulate {
    fn run(
        &self,
        system: &System,
        opts: &OutputOptions,
        caches: &Caches,
        from: Option<&Handover>,
    ) -> Result<(RunOutput, Option<Continued>), String> {
        crate::post::run::simulate_from(system, opts, caches, from)
            .map(|(o, c)| (o, Some(c)))
            .map_err(|e| e.to_string())
    }
}

/// Compute run `index` in isolation, with the caches `caches` the runs share (a chained run
/// as the first of its chain: see [`run_one_from`]).
pub fn run_one<F>(plan: &Plan, index: u64, shard: u64, f: &F, caches: &Caches) -> RunRecord
where
    F: RunFn + ?Sized,
{
    run_one_from(plan, index, shard, f, caches, None).0
}

/// Compute run `index` in isolation from `from` (its chain predecessor's end state), with the
/// caches `caches` the runs share: its record and the end state it hands to its successor
/// (`None` for a failed run or a function that hands nothing on). A panic or an error is a
/// failed record.
pub fn run_one_from<F>(
    plan: &Plan,
    index: u64,
    shard: u64,
    f: &F,
    caches: &Caches,
    from: Option<&Handover>,
) -> (RunRecord, Option<Handover>)
where
    F: RunFn + ?Sized,
{
    let opts = OutputOptions {
        timeseries: plan.output().timeseries,
        timeseries_decimation: plan.output().decimation,
    };
    let r = catch_unwind(AssertUnwindSafe(|| {
        let res = plan.resolve(index);
        let outcome = match &res.system {
            Ok(sys) => f
                .run(sys, &opts, caches, from)
                .and_then(|(o, c)| check_output(&o).map(|()| (o, c))),
            Err(e) => Err(format!("invalid system: {e}")),
        };
        (res, outcome)
    }));
    match r {
        Ok((res, outcome)) => {
            let mut warnings = res
                .system
                .as_ref()
                .map(|s| s.warnings().to_vec())
                .unwrap_or_default();
            let (outcome, continued) = match outcome {
                Ok((o, c)) => (Ok(o), c),
                Err(e) => (Err(e), None),
            };
            let chain = chain_record(plan, &res, continued.as_ref(), &mut warnings);
            let rec = RunRecord {
                grid_index: index,
                run_id: res.run_id,
                shard,
                finished_at_us: crate::sweep::store::now_us(),
                axes: res.assignment.values,
                outcome,
                warnings,
                chain,
            };
            (rec, continued.map(|c| c.end))
        }
        Err(p) => {
            // The panic may have come from resolving; resolve again for the identity columns.
            let res = catch_unwind(AssertUnwindSafe(|| plan.resolve(index)));
            let (run_id, axes, chain) = match res {
                Ok(r) => {
                    let chain = chain_record(plan, &r, None, &mut Vec::new());
                    (r.run_id, r.assignment.values, chain)
                }
                Err(_) => (
                    crate::sweep::identity::hash_text("gearsweep-panic", &index.to_string()),
                    plan.assignment(index).values,
                    None,
                ),
            };
            let rec = RunRecord {
                grid_index: index,
                run_id,
                shard,
                finished_at_us: crate::sweep::store::now_us(),
                axes,
                outcome: Err(format!("panic: {}", panic_message(p.as_ref()))),
                warnings: Vec::new(),
                chain,
            };
            (rec, None)
        }
    }
}

/// The continuation columns of a resolved run (`None` without continuation); a state change
/// above the plan's `max_state_change` adds a warning to `warnings`.
fn chain_record(
    plan: &Plan,
    res: &Resolved,
    continued: Option<&Continued>,
    warnings: &mut Vec<String>,
) -> Option<ChainRecord> {
    let pos = res.chain?;
    let chained = continued.is_some_and(|c| c.chained);
    let state_change = continued.and_then(|c| c.state_change);
    let limit = plan.chain().map_or(f64::INFINITY, |c| c.max_state_change);
    if let Some(x) = state_change.filter(|&x| x > limit) {
        warnings.push(format!(
            "continuation: the state changed by {x:.3} (relative) from the predecessor's end state, more than max_state_change = {limit}: the step along `{}` may be too coarse to follow the branch, or the chain jumped to another branch (docs/SWEEPS.md, \"Continuation\")",
            plan.chain().map_or("", |c| c.key.as_str())
        ));
    }
    Some(ChainRecord {
        branch: pos.chain,
        direction: pos.direction.as_str(),
        position: pos.position,
        predecessor: res.predecessor.clone().filter(|_| chained),
        state_change,
        end_state: continued.map(|c| c.end.to_vec()),
    })
}

/// Run one shard of `plan` into `layout` with run function `f` to its end ([`run_shard_until`]
/// with a stop never requested).
pub fn run_shard<F>(
    plan: &Plan,
    layout: &Layout,
    opts: RunOptions,
    f: &F,
    progress: &dyn Progress,
) -> Result<Summary, EngineError>
where
    F: RunFn + ?Sized,
{
    run_shard_until(plan, layout, opts, f, progress, &Stop::new())
}

/// Run one shard of `plan` into `layout` with run function `f`: open the dataset, scan what
/// is committed, compute the rest ([`ShardWork::compute`]) until the shard's end or `stop`,
/// write the shard's status file. After a stop every finished run is committed and
/// [`Summary::interrupted`] says why; a rerun computes the rest.
pub fn run_shard_until<F>(
    plan: &Plan,
    layout: &Layout,
    opts: RunOptions,
    f: &F,
    progress: &dyn Progress,
    stop: &Stop,
) -> Result<Summary, EngineError>
where
    F: RunFn + ?Sized,
{
    let t0 = Instant::now();
    store::open_dataset(layout, plan, opts.shard.count, opts.resume)?;
    let range = plan.shard_range(opts.shard.index, opts.shard.count);
    // The shard's own parts are hashed (a damaged batch is quarantined and recomputed now);
    // other shards' parts get the cheap length check.
    let o = store::ScanOptions {
        repair: true,
        verify: store::Verify::Range(range.clone()),
        move_stray: false,
    };
    let sc = store::scan_with(layout, plan.total(), plan.spec_hash(), &o)?;
    let failed_before = sc.failed.count_range(range.start, range.end);
    let already = sc.done.count_range(range.start, range.end);
    let todo = (range.end - range.start) - already;
    let mut summary = Summary {
        in_shard: range.end - range.start,
        already_done: already,
        quarantined: sc.quarantined.clone(),
        ..Default::default()
    };
    progress.start(todo, already);
    if todo == 0 {
        progress.finish();
        write_status(layout, plan, opts.shard, &summary, failed_before)?;
        summary.failed_total = failed_before;
        summary.seconds = t0.elapsed().as_secs_f64();
        return Ok(summary);
    }
    let work = ShardWork {
        plan,
        layout,
        schemas: Schemas::of(plan),
        parts: sc.parts.clone(),
        done: sc.done,
        range,
        shard: opts.shard.index,
        progress,
        caches: Caches::new(),
        stop,
    };
    work.compute(opts.threads, f, &mut summary)?;
    progress.finish();
    summary.failed_total = failed_before + summary.failed_now;
    summary.interrupted = stop
        .requested()
        .filter(|_| summary.already_done + summary.computed < summary.in_shard);
    summary.seconds = t0.elapsed().as_secs_f64();
    write_status(layout, plan, opts.shard, &summary, failed_before)?;
    Ok(summary)
}

/// What the workers, the collector and the committers of one shard share.
struct ShardWork<'a> {
    plan: &'a Plan,
    layout: &'a Layout,
    schemas: Schemas,
    /// The committed runs parts (where a resumed chain reads its predecessor's end state).
    parts: Vec<store::PartInfo>,
    /// Runs committed before this invocation (skipped).
    done: store::Bits,
    /// The shard's global index range.
    range: std::ops::Range<u64>,
    /// Shard index (recorded in each row and part name).
    shard: u64,
    progress: &'a dyn Progress,
    /// The shard's caches (PEM tables), shared by its workers.
    caches: Caches,
    /// Read before each run: once requested, no run starts.
    stop: &'a Stop,
}

/// A complete batch for the committers: part name and its records in grid-index order.
type Batch = (String, Vec<RunRecord>);

impl ShardWork<'_> {
    /// Compute the shard's pending runs on `threads` workers, committing each batch as soon as
    /// all its runs are in; counts into `summary`. The first commit error stops the workers and
    /// is returned.
    fn compute<F>(&self, threads: usize, f: &F, summary: &mut Summary) -> Result<(), EngineError>
    where
        F: RunFn + ?Sized,
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("gearsweep-run-{i}"))
            .build()
            .map_err(|e| EngineError::Pool(e.to_string()))?;
        // Workers take global indices (or, for a chained plan, chains) in order from a shared
        // counter (no pending list is materialised) and skip the done ones.
        let chain_len = self.plan.chain().map(|c| c.len());
        let next = AtomicU64::new(chain_len.map_or(self.range.start, |l| self.range.start / l));
        let abort = AtomicBool::new(false);
        // Bounded: when runs are faster than commits, workers wait instead of piling finished
        // records up in memory (peak memory is set by the batch size and the thread count, not
        // by the grid).
        let (tx, rx) = mpsc::sync_channel::<RunRecord>(4 * threads.max(1));
        // Committers: complete batches are committed by a few I/O threads, so the fsync
        // latencies of different batches overlap (each batch keeps its own order: channel parts
        // before the runs part). The queue is bounded, so at most COMMITTERS batches wait.
        let (ctx, crx) = mpsc::sync_channel::<Batch>(COMMITTERS);
        let crx = std::sync::Mutex::new(crx);
        let commit_err: std::sync::Mutex<Option<StoreError>> = std::sync::Mutex::new(None);
        std::thread::scope(|ts| {
            let (next, abort) = (&next, &abort);
            ts.spawn(move || {
                pool.broadcast(|_| match chain_len {
                    None => self.work(f, next, abort, tx.clone()),
                    Some(len) => self.work_chains(f, len, next, abort, tx.clone()),
                });
                drop(tx);
            });
            for _ in 0..COMMITTERS {
                let (crx, commit_err) = (&crx, &commit_err);
                ts.spawn(move || self.commit_loop(crx, commit_err, abort));
            }
            self.collect(&rx, ctx, summary);
        });
        // The scope has joined the committers: their first error, if any.
        match commit_err.into_inner().expect("lock") {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }

    /// One worker: take the next global index until the shard's end (or an abort, or a
    /// requested stop), skip the done ones, send each record to the collector.
    fn work<F>(&self, f: &F, next: &AtomicU64, abort: &AtomicBool, tx: mpsc::SyncSender<RunRecord>)
    where
        F: RunFn + ?Sized,
    {
        loop {
            if abort.load(Ordering::Relaxed) || self.stop.requested().is_some() {
                break;
            }
            let g = next.fetch_add(1, Ordering::Relaxed);
            if g >= self.range.end {
                break;
            }
            if self.done.contains(g) {
                continue;
            }
            let rec = run_one(self.plan, g, self.shard, f, &self.caches);
            if tx.send(rec).is_err() {
                break;
            }
        }
    }

    /// One worker of a chained plan: take the next chain (of `len` runs) until the shard's end
    /// (or an abort, or a requested stop) and run its pending runs in chain order, each from
    /// its predecessor's end state: the one just computed, or for a predecessor committed
    /// before, the one stored with it. A run whose predecessor failed starts on its own.
    fn work_chains<F>(
        &self,
        f: &F,
        len: u64,
        next: &AtomicU64,
        abort: &AtomicBool,
        tx: mpsc::SyncSender<RunRecord>,
    ) where
        F: RunFn + ?Sized,
    {
        loop {
            let c = next.fetch_add(1, Ordering::Relaxed);
            if c * len >= self.range.end {
                break;
            }
            let mut prev: Option<Handover> = None;
            for g in c * len..(c + 1) * len {
                if self.done.contains(g) {
                    prev = None;
                    continue;
                }
                if abort.load(Ordering::Relaxed) || self.stop.requested().is_some() {
                    return;
                }
                let from = if g == c * len {
                    None
                } else if self.done.contains(g - 1) {
                    self.stored_state(g - 1)
                } else {
                    prev.take()
                };
                let (rec, end) =
                    run_one_from(self.plan, g, self.shard, f, &self.caches, from.as_ref());
                prev = end;
                if tx.send(rec).is_err() {
                    return;
                }
            }
        }
    }

    /// The end state committed with run `g` (`None`: failed, or unreadable: the successor
    /// then starts on its own and records no predecessor).
    fn stored_state(&self, g: u64) -> Option<Handover> {
        store::read_end_state(self.layout, &self.parts, g)
            .ok()
            .flatten()
            .and_then(|v| Handover::from_slice(&v))
    }

    /// One committer: commit the batches it receives; after the first error (recorded in
    /// `commit_err`, which also aborts the workers) only drain the queue.
    fn commit_loop(
        &self,
        crx: &std::sync::Mutex<mpsc::Receiver<Batch>>,
        commit_err: &std::sync::Mutex<Option<StoreError>>,
        abort: &AtomicBool,
    ) {
        loop {
            let job = crx.lock().expect("lock").recv();
            let Ok((name, v)) = job else { break };
            if commit_err.lock().expect("lock").is_some() {
                continue;
            }
            let refs: Vec<&RunRecord> = v.iter().collect();
            match store::commit_batch(self.layout, &self.schemas, &name, &refs) {
                Ok(()) => self.progress.committed(v.len()),
                Err(e) => {
                    abort.store(true, Ordering::Relaxed);
                    commit_err.lock().expect("lock").get_or_insert(e);
                }
            }
        }
    }

    /// Runs of batch `k` still to do: the not-done indices of [kB, (k+1)B) ∩ the shard range.
    fn expected(&self, k: u64) -> usize {
        let bsize = self.plan.output().batch_size;
        let a = (k * bsize).max(self.range.start);
        let b = ((k + 1) * bsize).min(self.range.end);
        ((b - a) - self.done.count_range(a, b)) as usize
    }

    /// The collector: count each finished run, group the records by batch (global index /
    /// batch size) and hand a batch to the committers once all its pending runs are in. When
    /// the workers end on a requested stop, the finished runs of the batches still open are
    /// handed over too, each batch's as one part (workers take indices in order and finish
    /// what they took, so these runs are the batch's first pending ones; a rerun computes the
    /// batch's rest into a part of a different name).
    fn collect(
        &self,
        rx: &mpsc::Receiver<RunRecord>,
        ctx: mpsc::SyncSender<Batch>,
        summary: &mut Summary,
    ) {
        let bsize = self.plan.output().batch_size;
        let mut open: HashMap<u64, (usize, Vec<RunRecord>)> = HashMap::new();
        for rec in rx.iter() {
            let failed = rec.outcome.is_err();
            self.progress.run_done(failed);
            summary.computed += 1;
            if failed {
                summary.failed_now += 1;
            }
            if !rec.warnings.is_empty() {
                summary.warned_now += 1;
                if summary.warning_examples.len() < WARNING_EXAMPLES {
                    let w = format!("run {}: {}", rec.grid_index, rec.warnings.join("; "));
                    summary.warning_examples.push(w);
                }
            }
            let k = rec.grid_index / bsize;
            let slot = open
                .entry(k)
                .or_insert_with(|| (self.expected(k), Vec::new()));
            slot.1.push(rec);
            if slot.1.len() == slot.0 {
                let (_, v) = open.remove(&k).expect("present");
                if ctx.send(self.batch(k, v)).is_err() {
                    return;
                }
            }
        }
        if self.stop.requested().is_some() {
            let mut rest: Vec<(u64, Vec<RunRecord>)> =
                open.into_iter().map(|(k, (_, v))| (k, v)).collect();
            rest.sort_by_key(|(k, _)| *k);
            for (k, v) in rest {
                if ctx.send(self.batch(k, v)).is_err() {
                    return;
                }
            }
        }
        drop(ctx);
    }

    /// Batch `k`'s finished records `v` (non-empty) in grid-index order, with their part name.
    fn batch(&self, k: u64, mut v: Vec<RunRecord>) -> Batch {
        v.sort_by_key(|r| r.grid_index);
        let first = v[0].grid_index;
        let last = v[v.len() - 1].grid_index;
        (store::part_name(self.shard, k, first, last), v)
    }
}

fn write_status(
    layout: &Layout,
    plan: &Plan,
    shard: ShardSel,
    s: &Summary,
    failed_before: u64,
) -> Result<(), StoreError> {
    let v = serde_json::json!({
        "sweep": plan.name(),
        "spec_hash": plan.spec_hash(),
        "shard": shard.index,
        "shards": shard.count,
        "in_shard": s.in_shard,
        "already_done": s.already_done,
        "computed": s.computed,
        "failed_now": s.failed_now,
        "failed_total": failed_before + s.failed_now,
        "seconds": s.seconds,
        "interrupted": s.interrupted.is_some(),
        "finished_unix": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
        "note": "informational: `gearsweep status` reads the committed parts, not this file",
    });
    let name = format!("shard-{:05}-of-{:05}.json", shard.index, shard.count);
    store::commit_file(
        layout,
        &layout.status().join(name),
        serde_json::to_string_pretty(&v)
            .expect("json serialises")
            .as_bytes(),
    )
}

/// The grid indices [`calibrate`] times: a stratified sample of `n` runs (n ≤ total), one
/// drawn uniformly from each of the n equal strata [k·T/n, (k+1)·T/n) of the grid, with draws
/// seeded by the spec hash (the same sweep gives the same sample). Stratification keeps the
/// sample spread over every axis block, so a grid whose run times vary by 10× along an axis
/// (speed: the low speeds take the longest) is not estimated from its first, middle and last
/// runs only.
pub fn calibration_indices(plan: &Plan, n: u64) -> Vec<u64> {
    let n = n.min(plan.total());
    let seed = rng::stream(0x6361_6c69_6272_6174, plan.spec_hash());
    (0..n)
        .map(|k| {
            let (lo, hi) = (k * plan.total() / n, (k + 1) * plan.total() / n);
            let u = rng::uniform01(seed, k, 0);
            (lo + ((hi - lo) as f64 * u) as u64).min(hi - 1)
        })
        .collect()
}

/// Calibration runs [`calibrate`] always completes before its time budget may stop it.
pub const CALIBRATION_MIN_RUNS: usize = 3;

/// Time real runs for `plan`'s estimates: the runs of [`calibration_indices`], executed on
/// `threads` threads as a sweep would run them (so each run's time includes the contention
/// of its neighbours). The strata are taken in a seeded random order, and no run starts once
/// `budget` has passed and [`CALIBRATION_MIN_RUNS`] are done, so the runs timed are still a
/// random subset of the strata (an unbiased sample) when the sweep's runs are slow. Returned
/// in index order.
pub fn calibrate<F>(
    plan: &Plan,
    n: u64,
    threads: usize,
    budget: Duration,
    f: &F,
) -> Vec<(RunRecord, Duration)>
where
    F: RunFn + ?Sized,
{
    let mut idx = calibration_indices(plan, n);
    // Fisher–Yates with the seeded draws (Knuth, TAOCP vol. 2, 3.4.2 Algorithm P).
    let seed = rng::stream(0x006f_7264_6572, plan.spec_hash());
    for k in (1..idx.len()).rev() {
        let j = ((k + 1) as f64 * rng::uniform01(seed, k as u64, 0)) as usize;
        idx.swap(k, j.min(k));
    }
    let start = Instant::now();
    let done = AtomicU64::new(0);
    let caches = &Caches::new();
    let time = |&g: &u64| {
        if start.elapsed() > budget && done.load(Ordering::SeqCst) >= CALIBRATION_MIN_RUNS as u64 {
            return None;
        }
        let t = Instant::now();
        let r = run_one(plan, g, 0, f, caches);
        done.fetch_add(1, Ordering::SeqCst);
        Some((r, t.elapsed()))
    };
    let mut out: Vec<(RunRecord, Duration)> = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
    {
        Ok(pool) => pool.install(|| idx.par_iter().with_max_len(1).filter_map(time).collect()),
        Err(_) => idx.iter().filter_map(time).collect(),
    };
    out.sort_by_key(|(r, _)| r.grid_index);
    out
}

/// Wall-time estimate of a sweep from its calibration runs ([`wall_estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallEstimate {
    /// Mean time of one calibration run (s).
    pub per_run: f64,
    /// total · mean / threads (s).
    pub wall: f64,
    /// Two standard errors of `wall` (s); `None` with fewer than two runs.
    pub two_se: Option<f64>,
}

/// Wall-time estimate of a sweep of `total` runs on `threads` threads from the calibration
/// runs' times `secs`: total · mean / threads, and two standard errors of it,
/// 2 · total · s / (√n · threads) with s the sample standard deviation (the simple-random-
/// sample error, which bounds the stratified sample's; Cochran, *Sampling Techniques*, 3rd ed.
/// 1977, §5.6). `None` without calibration runs.
pub fn wall_estimate(secs: &[f64], total: u64, threads: usize) -> Option<WallEstimate> {
    if secs.is_empty() {
        return None;
    }
    let n = secs.len() as f64;
    let mean = secs.iter().sum::<f64>() / n;
    let scale = total as f64 / threads.max(1) as f64;
    let two_se = (secs.len() > 1).then(|| {
        let var = secs.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / (n - 1.0);
        2.0 * scale * (var / n).sqrt()
    });
    Some(WallEstimate {
        per_run: mean,
        wall: mean * scale,
        two_se,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::post::record::Value;
    use crate::sweep::store::Layout;

    use crate::sweep::plan::paper_plan as plan;

    #[test]
    fn calibration_is_one_seeded_draw_per_stratum() {
        let p =
            plan("[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 7000, step = 10 }\n");
        assert_eq!(p.total(), 691);
        let a = calibration_indices(&p, 32);
        assert_eq!(a, calibration_indices(&p, 32), "seeded by the spec hash");
        assert_eq!(a.len(), 32);
        for (k, &g) in a.iter().enumerate() {
            let (lo, hi) = (k as u64 * 691 / 32, (k as u64 + 1) * 691 / 32);
            assert!(
                (lo..hi).contains(&g),
                "stratum {k}: {g} not in [{lo}, {hi})"
            );
        }
        // Not the stratum starts: the draws spread inside the strata.
        assert!(a.iter().enumerate().any(|(k, &g)| g != k as u64 * 691 / 32));
        // More runs asked for than the grid holds: every run once.
        let q = plan("[axes]\n\"planets.count\" = [3, 4, 5]\n");
        assert_eq!(calibration_indices(&q, 32), vec![0, 1, 2]);
    }

    #[test]
    fn wall_estimate_is_the_sample_mean_with_two_standard_errors() {
        assert_eq!(wall_estimate(&[], 100, 2), None);
        assert_eq!(
            wall_estimate(&[0.5], 100, 2),
            Some(WallEstimate {
                per_run: 0.5,
                wall: 25.0,
                two_se: None
            })
        );
        // Mean 2, sample variance ((−1)² + 0 + 1²) / 2 = 1: 2 · (1000 / 4) · √(1/3).
        let e = wall_estimate(&[1.0, 2.0, 3.0], 1000, 4).unwrap();
        assert!((e.per_run - 2.0).abs() < 1e-12);
        assert!((e.wall - 500.0).abs() < 1e-9);
        assert!((e.two_se.unwrap() - 500.0 / 3f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn calibration_times_the_sample_and_stops_at_its_budget() {
        let p =
            plan("[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 7000, step = 10 }\n");
        let f = |_: &System, _: &OutputOptions, _: &Caches| -> Result<RunOutput, String> {
            std::thread::sleep(Duration::from_millis(20));
            Err("not computed".into())
        };
        let all = calibrate(&p, 8, 2, Duration::from_secs(60), &f);
        let idx: Vec<u64> = all.iter().map(|(r, _)| r.grid_index).collect();
        assert_eq!(idx, calibration_indices(&p, 8));
        assert!(all.iter().all(|(_, d)| *d >= Duration::from_millis(20)));
        // A zero budget still times the minimum, and no more than one run per thread beyond.
        let few = calibrate(&p, 32, 2, Duration::ZERO, &f);
        assert!(
            (CALIBRATION_MIN_RUNS..=CALIBRATION_MIN_RUNS + 2).contains(&few.len()),
            "{} runs",
            few.len()
        );
        let sample = calibration_indices(&p, 32);
        assert!(few.iter().all(|(r, _)| sample.contains(&r.grid_index)));
        assert!(
            few.windows(2)
                .all(|w| w[0].0.grid_index < w[1].0.grid_index)
        );
    }

    #[test]
    fn panics_errors_and_contract_violations_become_failed_rows() {
        let p = plan(
            "[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 1000, step = 100 }\n[output]\nbatch_size = 3\n",
        );
        let f = |s: &System, o: &OutputOptions, c: &Caches| -> Result<RunOutput, String> {
            let rpm = s.operating().sun_speed_rpm;
            if rpm == 300.0 {
                panic!("boom at {rpm}");
            }
            if rpm == 700.0 {
                return Err("diverged".into());
            }
            if rpm == 900.0 {
                let mut o = crate::post::run::simulate(s, o, c).map_err(|e| e.to_string())?;
                o.metrics[0] = Value::Str("not a float".into());
                return Ok(o);
            }
            crate::post::run::simulate(s, o, c).map_err(|e| e.to_string())
        };
        let dir = tempfile::tempdir().unwrap();
        let layout = Layout::new(dir.path().join("out"));
        let opts = RunOptions {
            threads: 3,
            shard: ShardSel { index: 0, count: 1 },
            resume: false,
        };
        let s = run_shard(&p, &layout, opts, &f, &Quiet).unwrap();
        assert_eq!((s.computed, s.failed_now), (10, 3));
        let sc = store::scan(&layout, p.total(), p.spec_hash(), false).unwrap();
        assert_eq!(sc.done.to_vec(), (0..10).collect::<Vec<_>>());
        assert_eq!(sc.failed.to_vec(), vec![2, 6, 8]);
        let bad = run_one(&p, 8, 0, &f, &Caches::new()).outcome.unwrap_err();
        let first = crate::post::record::METRIC_COLUMNS[0].name;
        assert!(bad.contains(&format!("metric `{first}`")), "{bad}");
        let names: Vec<&str> = sc.parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                store::part_name(0, 0, 0, 2),
                store::part_name(0, 1, 3, 5),
                store::part_name(0, 2, 6, 8),
                store::part_name(0, 3, 9, 9)
            ]
        );
        let r = run_one(&p, 2, 0, &f, &Caches::new());
        assert_eq!(r.outcome.unwrap_err(), "panic: boom at 300");
        let r = run_one(&p, 0, 0, &f, &Caches::new());
        let out = r.outcome.unwrap();
        // Run 0 is the 100 rpm point: its carrier frequency is that system's.
        let sys = p.resolve(0).system.unwrap();
        let f_c = sys.kinematics().unwrap().f_carrier;
        assert_eq!(sys.operating().sun_speed_rpm, 100.0);
        assert_eq!(out.metric("f_carrier_hz"), Some(&Value::F64(f_c)));
    }

    #[test]
    fn a_stop_commits_every_finished_run_and_a_rerun_computes_only_the_rest() {
        let p = plan(
            "[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 1000, step = 100 }\n[output]\nbatch_size = 3\n",
        );
        let stop = Stop::new();
        // The fifth run (index 4, in the middle of batch 1) asks for the stop while it runs.
        let f = |s: &System, o: &OutputOptions, c: &Caches| -> Result<RunOutput, String> {
            if s.operating().sun_speed_rpm == 500.0 {
                stop.request(15);
            }
            crate::post::run::simulate(s, o, c).map_err(|e| e.to_string())
        };
        let dir = tempfile::tempdir().unwrap();
        let layout = Layout::new(dir.path().join("out"));
        let opts = RunOptions {
            threads: 1,
            shard: ShardSel { index: 0, count: 1 },
            resume: false,
        };
        let s = run_shard_until(&p, &layout, opts, &f, &Quiet, &stop).unwrap();
        assert_eq!((s.computed, s.interrupted), (5, Some(15)));
        let sc = store::scan(&layout, p.total(), p.spec_hash(), false).unwrap();
        assert_eq!(sc.done.to_vec(), (0..5).collect::<Vec<_>>());
        let names: Vec<&str> = sc.parts.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [store::part_name(0, 0, 0, 2), store::part_name(0, 1, 3, 4)]
        );
        // The rerun (no stop) computes the other five, batch 1's rest as a part of its own.
        let s = run_shard(&p, &layout, opts, &crate::post::run::simulate, &Quiet).unwrap();
        assert_eq!((s.already_done, s.computed, s.interrupted), (5, 5, None));
        let sc = store::scan(&layout, p.total(), p.spec_hash(), false).unwrap();
        assert_eq!(sc.done.to_vec(), (0..10).collect::<Vec<_>>());
        assert_eq!(sc.duplicates, 0);
        assert!(
            sc.parts
                .iter()
                .any(|q| q.name == store::part_name(0, 1, 5, 5))
        );
        // A stop requested before the start computes nothing and says so.
        let other = Layout::new(dir.path().join("other"));
        let s = run_shard_until(&p, &other, opts, &f, &Quiet, &stop).unwrap();
        assert_eq!((s.computed, s.interrupted), (0, Some(15)));
    }
}
