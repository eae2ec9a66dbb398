//! What `gearsweep plan` reports: the plan's axes, total, parts and shard split, and the disk
//! and wall-time estimates from timed calibration runs ([`PlanEstimate`], built once by
//! [`plan_estimate`]; serialised as the `plan --json` object of docs/CLI.md, displayed as the
//! text report).
//!
//! Disk: the calibration records are encoded as they would be committed (runs, spectra and
//! time-series Parquet bytes); the growth from one encoded row to all of them gives the bytes
//! per row, and what one row's part holds beyond a row is counted once per part. Wall time:
//! [`runner::wall_estimate`] (total · mean / threads, with two standard errors).

use std::fmt;
use std::time::Duration;

use serde::Serialize;

use crate::sweep::plan::{Plan, StructureCount};
use crate::sweep::runner;
use crate::sweep::store::{self, EncodeError, RunRecord, Schemas};
use crate::sweep::tables::TableKind;

/// Shards listed one per line by the text report; the rest are counted.
const SHARDS_SHOWN: usize = 16;

/// Why the estimate could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// Encoding the calibration records (for the disk estimate) failed.
    #[error(transparent)]
    Encode(#[from] EncodeError),
}

/// One digit of the product.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisSummary {
    /// Key paths varied together (one, or a zip group, or the random keys).
    pub keys: Vec<String>,
    /// Number of values of the digit.
    pub values: u64,
}

/// One shard's global index range [start, end).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct ShardSummary {
    /// Shard index.
    pub shard: u64,
    /// First global index.
    pub start: u64,
    /// One past the last global index.
    pub end: u64,
    /// Runs in the shard.
    pub runs: u64,
}

/// The calibration runs behind the estimates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationSummary {
    /// Runs timed.
    pub runs: usize,
    /// Mean time of one run (s); `None` without runs.
    pub seconds_per_run: Option<f64>,
    /// `run G: message` of each failed calibration run.
    pub failed: Vec<String>,
    /// Threads the runs were timed on (and the wall estimate assumes).
    pub threads: usize,
}

/// The ring structures' modal analyses: how many the sweep needs and what one costs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RingStructures {
    /// Distinct ring structures whose modes the runs couple (an upper bound when `exact` is
    /// false): the modal analyses the sweep costs, each done once.
    pub distinct: u64,
    /// Whether `distinct` was counted exactly.
    pub exact: bool,
    /// Mean wall time of one modal analysis timed so far (plan load and calibration), s;
    /// `None` when none was made.
    pub seconds_per_analysis: Option<f64>,
    /// Wall time the analyses add to the sweep on the estimate's threads, s (in
    /// `estimate.wall_seconds`).
    pub wall_seconds: Option<f64>,
}

/// The modal analyses of ring structures done by the calibration runs (the rest of their
/// time is per run) and by the plan so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RingCost {
    /// Analyses made during the calibration.
    pub calibration_analyses: usize,
    /// Their wall time, s.
    pub calibration_seconds: f64,
    /// Analyses made in all (plan load and calibration).
    pub analyses: usize,
    /// Their wall time, s.
    pub seconds: f64,
}

/// The continuation chains of a chained plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainSummary {
    /// Key path of the continuation axis.
    pub axis: String,
    /// Chain directions (`up`, `down`).
    pub directions: Vec<&'static str>,
    /// Number of chains (each its own line of the other axes and direction).
    pub chains: u64,
    /// Runs per chain (sequential; chains run in parallel and go to shards whole).
    pub runs_per_chain: u64,
}

/// The estimates; each `None` without calibration runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Bytes of the finished dataset's Parquet parts.
    pub disk_bytes: Option<u64>,
    /// Wall time of the whole sweep on the calibration's threads (s).
    pub wall_seconds: Option<f64>,
    /// Two standard errors of `wall_seconds` (s); `None` with fewer than two runs.
    #[serde(rename = "wall_seconds_2se")]
    pub wall_seconds_two_se: Option<f64>,
}

/// Everything `gearsweep plan` reports about a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanEstimate {
    /// Sweep name.
    pub name: String,
    /// Spec hash (hex).
    pub spec_hash: String,
    /// Digits of the product, first slowest.
    pub axes: Vec<AxisSummary>,
    /// Runs in the plan.
    pub total_runs: u64,
    /// Runs per committed part.
    pub batch_size: u64,
    /// Parts of the finished dataset's runs table, ⌈total / batch size⌉.
    pub parts: u64,
    /// The continuation chains (absent for a plan without `[continuation]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chains: Option<ChainSummary>,
    /// The shard split.
    pub shards: Vec<ShardSummary>,
    /// The calibration runs.
    pub calibration: CalibrationSummary,
    /// The ring structures' modal analyses (in the wall-time estimate once each).
    pub ring_structures: RingStructures,
    /// Disk and wall-time estimates.
    pub estimate: Estimate,
}

/// The wall time of the ring structures' analyses: ⌈distinct / threads⌉ rounds of the mean
/// analysis time (s), and the structures' summary.
fn ring_structures(count: StructureCount, ring: &RingCost, threads: usize) -> RingStructures {
    let per = (ring.analyses > 0).then(|| ring.seconds / ring.analyses as f64);
    RingStructures {
        distinct: count.distinct,
        exact: count.exact,
        seconds_per_analysis: per,
        wall_seconds: per.map(|t| count.distinct.div_ceil(threads.max(1) as u64) as f64 * t),
    }
}

/// The report of `plan` split into `shards` (≥ 1) from the calibration runs `cal` (record and
/// wall time of each, as [`runner::calibrate`] returns them) timed on `threads` threads, with
/// the ring structures' analyses `ring`: the calibration's share of them is taken out of the
/// per-run time and the plan's distinct structures are added once each.
pub fn plan_estimate(
    plan: &Plan,
    shards: u64,
    threads: usize,
    cal: &[(RunRecord, Duration)],
    ring: &RingCost,
) -> Result<PlanEstimate, EstimateError> {
    let recs: Vec<&RunRecord> = cal.iter().map(|(r, _)| r).collect();
    let share = if cal.is_empty() {
        0.0
    } else {
        ring.calibration_seconds / cal.len() as f64
    };
    let secs: Vec<f64> = cal
        .iter()
        .map(|(_, d)| (d.as_secs_f64() - share).max(0.0))
        .collect();
    let rings = ring_structures(plan.ring_structures(), ring, threads);
    // Runs of one chain are sequential: at most one thread per chain is busy.
    let busy = threads.min(usize::try_from(plan.chains()).unwrap_or(usize::MAX));
    let wall = runner::wall_estimate(&secs, plan.total(), busy.max(1)).map(|mut w| {
        w.wall += rings.wall_seconds.unwrap_or(0.0);
        w
    });
    let parts = plan.total().div_ceil(plan.output().batch_size);
    let disk = disk_bytes(&Schemas::of(plan), &recs, plan.total(), parts)?;
    let failed = cal
        .iter()
        .filter_map(|(r, _)| {
            r.outcome
                .as_ref()
                .err()
                .map(|e| format!("run {}: {e}", r.grid_index))
        })
        .collect();
    Ok(PlanEstimate {
        name: plan.name().to_string(),
        spec_hash: plan.spec_hash().to_string(),
        axes: plan
            .dim_summary()
            .into_iter()
            .map(|(keys, values)| AxisSummary { keys, values })
            .collect(),
        total_runs: plan.total(),
        batch_size: plan.output().batch_size,
        parts,
        chains: plan.chain().map(|c| ChainSummary {
            axis: c.key.clone(),
            directions: c.directions.iter().map(|d| d.as_str()).collect(),
            chains: plan.chains(),
            runs_per_chain: c.len(),
        }),
        shards: (0..shards)
            .map(|i| {
                let r = plan.shard_range(i, shards);
                ShardSummary {
                    shard: i,
                    start: r.start,
                    end: r.end,
                    runs: r.end - r.start,
                }
            })
            .collect(),
        calibration: CalibrationSummary {
            runs: secs.len(),
            seconds_per_run: wall.map(|e| e.per_run),
            failed,
            threads,
        },
        ring_structures: rings,
        estimate: Estimate {
            disk_bytes: disk,
            wall_seconds: wall.map(|e| e.wall),
            wall_seconds_two_se: wall.and_then(|e| e.two_se),
        },
    })
}

/// Dataset bytes for `total` runs in `parts` parts: per-row bytes from the growth between 1
/// and n encoded rows (at least 1), plus the rest of a one-row part once per part. `None`
/// without records.
fn disk_bytes(
    s: &Schemas,
    recs: &[&RunRecord],
    total: u64,
    parts: u64,
) -> Result<Option<u64>, EstimateError> {
    if recs.is_empty() {
        return Ok(None);
    }
    let one = encoded_bytes(s, &recs[..1])?;
    let (row, part) = if recs.len() > 1 {
        let all = encoded_bytes(s, recs)?;
        let row = all.saturating_sub(one) / (recs.len() as u64 - 1);
        (row.max(1), one.saturating_sub(row))
    } else {
        (one, 0)
    };
    Ok(Some(row * total + part * parts))
}

/// Parquet bytes of `recs` as one batch of each table (the runs part and the channel parts
/// that have rows).
fn encoded_bytes(s: &Schemas, recs: &[&RunRecord]) -> Result<u64, EncodeError> {
    let runs = store::encode_runs(s, recs)?;
    let mut n = store::parquet_bytes(s, TableKind::Runs, &[runs], &[])?.len() as u64;
    for k in [TableKind::Spectra, TableKind::Timeseries] {
        if let Some(b) = store::encode_channels(s, k, recs)? {
            n += store::parquet_bytes(s, k, &[b], &[])?.len() as u64;
        }
    }
    Ok(n)
}

impl fmt::Display for PlanEstimate {
    /// The text report of `gearsweep plan` (lines without a final newline).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "sweep {} (spec hash {})",
            self.name,
            &self.spec_hash[..16]
        )?;
        writeln!(f, "axes (first varies slowest):")?;
        for a in &self.axes {
            writeln!(f, "  {:>10} × {}", a.values, a.keys.join(" + "))?;
        }
        writeln!(f, "total runs: {}", self.total_runs)?;
        writeln!(
            f,
            "parts: {} of ≤ {} runs per shard-batch",
            self.parts, self.batch_size
        )?;
        if let Some(c) = &self.chains {
            writeln!(
                f,
                "continuation: {} chains of {} runs along {} ({}); a chain's runs run in order, chains in parallel, whole chains per shard",
                c.chains,
                c.runs_per_chain,
                c.axis,
                c.directions.join(" + ")
            )?;
        }
        writeln!(f, "shards: {}", self.shards.len())?;
        let per_chain = self.chains.as_ref().map(|c| c.runs_per_chain);
        for s in self.shards.iter().take(SHARDS_SHOWN) {
            let chains = per_chain.map_or(String::new(), |l| format!(" ({} chains)", s.runs / l));
            writeln!(
                f,
                "  shard {}: runs [{}, {}) = {}{chains}",
                s.shard, s.start, s.end, s.runs
            )?;
        }
        if self.shards.len() > SHARDS_SHOWN {
            writeln!(f, "  … ({} more)", self.shards.len() - SHARDS_SHOWN)?;
        }
        self.fmt_estimate(f)?;
        for e in &self.calibration.failed {
            write!(f, "\ncalibration run failed: {e}")?;
        }
        Ok(())
    }
}

impl PlanEstimate {
    /// The calibration and estimate lines (the last without a newline).
    fn fmt_estimate(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.calibration;
        let e = &self.estimate;
        let (Some(t), Some(d), Some(w)) = (c.seconds_per_run, e.disk_bytes, e.wall_seconds) else {
            return write!(f, "calibration: none (--calibrate 0)");
        };
        writeln!(
            f,
            "calibration: {} runs (a stratified sample, {} threads), {t:.4} s per run",
            c.runs, c.threads
        )?;
        let r = &self.ring_structures;
        if r.distinct > 0 {
            let bound = if r.exact { "" } else { "at most " };
            let per = r.seconds_per_analysis.map_or(String::new(), |t| {
                format!(", {t:.3} s each, once per structure")
            });
            writeln!(
                f,
                "ring structures: {bound}{} distinct modal analyses{per}",
                r.distinct
            )?;
        }
        writeln!(f, "estimate: {:.1} MB on disk", d as f64 / 1e6)?;
        let band = e.wall_seconds_two_se.map_or(String::new(), |s| {
            format!(" ± {s:.0} s (two standard errors of the sample)")
        });
        write!(
            f,
            "estimate: {w:.0} s wall time on {} threads ({:.2} h){band}",
            c.threads,
            w / 3600.0
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::post::record::RunOutput;

    use crate::sweep::plan::paper_plan as plan;

    fn failed(g: u64, secs: f64) -> (RunRecord, Duration) {
        let rec = RunRecord {
            grid_index: g,
            run_id: format!("id{g}"),
            shard: 0,
            finished_at_us: 0,
            axes: vec![toml::Value::Integer(100 * (g as i64 + 1))],
            outcome: Err::<RunOutput, _>("diverged".into()),
            warnings: Vec::new(),
            chain: None,
        };
        (rec, Duration::from_secs_f64(secs))
    }

    #[test]
    fn estimate_counts_parts_shards_and_scales_the_calibration() {
        let p = plan(
            "[axes]\n\"operating.sun_speed_rpm\" = { from = 100, to = 1000, step = 100 }\n[output]\nbatch_size = 4\n",
        );
        let cal = [failed(1, 1.0), failed(5, 3.0)];
        let e = plan_estimate(&p, 3, 2, &cal, &RingCost::default()).unwrap();
        assert_eq!((e.total_runs, e.batch_size, e.parts), (10, 4, 3));
        assert_eq!(
            e.axes,
            [AxisSummary {
                keys: vec!["operating.sun_speed_rpm".into()],
                values: 10
            }]
        );
        let ranges: Vec<(u64, u64)> = e.shards.iter().map(|s| (s.start, s.end)).collect();
        assert_eq!(ranges, [(0, 3), (3, 6), (6, 10)]);
        assert_eq!(e.calibration.failed, ["run 1: diverged", "run 5: diverged"]);
        assert_eq!(e.calibration.seconds_per_run, Some(2.0));
        assert_eq!(e.estimate.wall_seconds, Some(10.0));
        assert!(e.estimate.disk_bytes.unwrap() > 10);
        let v = serde_json::to_value(&e).unwrap();
        assert_eq!(
            v["estimate"]["wall_seconds_2se"],
            e.estimate.wall_seconds_two_se.unwrap()
        );
        assert_eq!(v["shards"][2]["runs"], 4);
        let text = e.to_string();
        assert!(text.contains("  shard 2: runs [6, 10) = 4\n"), "{text}");
        assert!(
            text.ends_with("calibration run failed: run 5: diverged"),
            "{text}"
        );
        let none = plan_estimate(&p, 1, 2, &[], &RingCost::default()).unwrap();
        assert_eq!(none.estimate.disk_bytes, None);
        assert!(
            none.to_string()
                .ends_with("calibration: none (--calibrate 0)")
        );
    }
}
