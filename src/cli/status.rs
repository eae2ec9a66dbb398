//! `gearsweep status DIR [--shards N] [--json] [--verify]`: done / failed / missing runs per
//! shard (whole continuation chains per shard for a chained dataset, as the planner splits
//! it), from the committed parts alone, the `--array=` list of shards still to run, and what
//! readers would trip over (damaged or missing parts of any table, runs held twice, stray files,
//! orphan channel parts) with the action for each.

use std::path::{Path, PathBuf};

use crate::cli::{Failure, print_json};
use crate::sweep::plan::shard_range;
use crate::sweep::store::{self, Layout, Manifest, Problem, ScanOptions, ScanResult, Verify};
use crate::sweep::tables::TableKind;

/// Arguments of `status`.
#[derive(Debug, clap::Args)]
pub(crate) struct StatusArgs {
    /// Dataset folder (default: $GEARSWEEP_OUT).
    #[arg(env = "GEARSWEEP_OUT")]
    dir: PathBuf,
    /// Shard count to report by (default: the count of the shards that ran, from their
    /// status files, the latest if they differ; else the sweep file's `[output] shards`, else 1).
    #[arg(long)]
    shards: Option<u64>,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Hash every part of every table against its checksum record (reads every byte; without
    /// it only lengths are checked).
    #[arg(long)]
    verify: bool,
}

/// Compact `--array=` list: `0,2-4,7`.
pub(crate) fn array_list(idx: &[u64]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && idx[j + 1] == idx[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            idx[i].to_string()
        } else {
            format!("{}-{}", idx[i], idx[j])
        });
        i = j + 1;
    }
    out.join(",")
}

/// The shard count of the runs into this dataset: `N` of the newest
/// `.status/shard-IIIII-of-NNNNN.json` (every `run`, finished or interrupted, writes one).
fn ran_shards(layout: &Layout) -> Option<u64> {
    let newest = std::fs::read_dir(layout.status())
        .ok()?
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let n = name
                .strip_suffix(".json")?
                .rsplit_once("-of-")?
                .1
                .parse::<u64>()
                .ok()?;
            Some((e.metadata().ok()?.modified().ok()?, n))
        })
        .max()?;
    Some(newest.1).filter(|&n| n > 0)
}

pub(crate) fn run(a: &StatusArgs) -> Result<(), Failure> {
    let layout = Layout::new(&a.dir);
    let m = Manifest::read(&layout).map_err(|e| Failure::Input(e.to_string()))?;
    let n = match a.shards {
        Some(n) => {
            check_shards(&m, n).map_err(|rule| Failure::Input(format!("--shards {n}: {rule}")))?;
            n
        }
        // The split of the last run, or of the sweep file; one too fine to list per shard
        // (`run --shard I/N` takes any N) is shown as one shard.
        None => ran_shards(&layout)
            .or(m.shards)
            .filter(|&n| check_shards(&m, n).is_ok())
            .unwrap_or(1),
    };
    let o = ScanOptions {
        repair: false,
        verify: if a.verify { Verify::Full } else { Verify::Size },
        move_stray: false,
    };
    let sc = store::scan_with(&layout, m.total, &m.spec_hash, &o)
        .map_err(|e| Failure::Engine(e.into()))?;
    let (rows, todo) = shard_rows(&m, &sc, n);
    let array = array_list(&todo);
    let actions = actions(&a.dir, &sc, &array);
    let all_done = sc.n_done == m.total;
    let clean = sc.duplicates == 0 && sc.stray.is_empty() && sc.damaged.is_empty();
    if a.json {
        return print_json(&serde_json::json!({
            "name": m.name, "spec_hash": m.spec_hash, "total_runs": m.total,
            "done": sc.n_done, "failed": sc.n_failed, "missing": m.total - sc.n_done,
            "all_done": all_done, "clean": clean, "complete": all_done && clean,
            "verified": if sc.hashed { "blake3" } else { "length" },
            "parts": sc.parts.len(), "duplicate_rows": sc.duplicates,
            "redundant_parts": sc.redundant, "damaged_parts": sc.quarantined,
            "damaged": sc.damaged, "orphan_parts": sc.orphans, "stray_files": sc.stray,
            "unverified_parts": sc.unverified.len(),
            "tables": tables_json(&sc), "actions": actions,
            "shards": rows, "array": array, "chains": chains_json(&m, &sc),
        }));
    }
    print_text(&m, &sc, &rows, &actions);
    if todo.is_empty() && clean {
        outln!("complete");
    } else if !todo.is_empty() {
        outln!("--array={array}");
    }
    Ok(())
}

/// Runs per continuation chain of the dataset (`None`: its runs are independent).
fn chain_runs(m: &Manifest) -> Option<u64> {
    m.chain_runs.filter(|&l| l > 0 && m.total.is_multiple_of(l))
}

/// What a shard count splits: the chains of a chained dataset (whole chains go to shards),
/// else the runs.
fn split_units(m: &Manifest) -> u64 {
    chain_runs(m).map_or(m.total, |l| m.total / l)
}

/// Check a shard count for the dataset: 1 ≤ n ≤ its chains (chained) or runs. The error is
/// the rule.
fn check_shards(m: &Manifest, n: u64) -> Result<(), String> {
    let units = split_units(m);
    crate::sweep::plan::check_shard_count(n, units).map_err(|e| match chain_runs(m) {
        Some(l) => format!(
            "{e}; whole chains go to shards and this dataset has {units} chains of {l} runs"
        ),
        None => e,
    })
}

/// Global index range of shard `i` of `n`: the planner's split (`Plan::shard_range`), whole
/// chains for a chained dataset.
fn dataset_shard_range(m: &Manifest, i: u64, n: u64) -> std::ops::Range<u64> {
    match chain_runs(m) {
        None => shard_range(m.total, i, n),
        Some(l) => {
            let r = shard_range(m.total / l, i, n);
            r.start * l..r.end * l
        }
    }
}

/// Chains of `l` runs in the global index range `r`, and how many of them have every run done.
fn chain_counts(sc: &ScanResult, r: &std::ops::Range<u64>, l: u64) -> (u64, u64) {
    let chains = (r.end - r.start) / l;
    let complete = (0..chains)
        .filter(|c| {
            let a = r.start + c * l;
            sc.done.count_range(a, a + l) == l
        })
        .count() as u64;
    (chains, complete)
}

/// Per-shard JSON rows and the shards with missing runs.
fn shard_rows(m: &Manifest, sc: &ScanResult, n: u64) -> (Vec<serde_json::Value>, Vec<u64>) {
    let mut rows = Vec::new();
    let mut todo = Vec::new();
    for i in 0..n {
        let r = dataset_shard_range(m, i, n);
        let runs = r.end - r.start;
        let d = sc.done.count_range(r.start, r.end);
        let f = sc.failed.count_range(r.start, r.end);
        if runs > d {
            todo.push(i);
        }
        let mut row = serde_json::json!({
            "shard": i, "start": r.start, "end": r.end, "runs": runs,
            "done": d, "ok": d - f, "failed": f, "missing": runs - d,
        });
        if let Some(l) = chain_runs(m) {
            let (chains, complete) = chain_counts(sc, &r, l);
            row["chains"] = chains.into();
            row["complete_chains"] = complete.into();
        }
        rows.push(row);
    }
    (rows, todo)
}

/// The dataset's chains as JSON (null when unchained): chains, runs per chain, complete ones.
fn chains_json(m: &Manifest, sc: &ScanResult) -> serde_json::Value {
    let Some(l) = chain_runs(m) else {
        return serde_json::Value::Null;
    };
    let (chains, complete) = chain_counts(sc, &(0..m.total), l);
    serde_json::json!({ "chains": chains, "runs_per_chain": l, "complete_chains": complete })
}

/// Per table: committed parts, damaged (by problem), orphans, stray files.
fn tables_json(sc: &ScanResult) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for t in TableKind::COMMIT_ORDER.iter().rev() {
        let t = t.as_str();
        let prefix = format!("{t}/");
        let pick = |v: &[String]| -> Vec<String> {
            v.iter()
                .filter_map(|x| x.strip_prefix(&prefix).map(str::to_string))
                .collect()
        };
        let damaged: Vec<&store::Damage> = sc.damaged.iter().filter(|d| d.table == t).collect();
        let missing = damaged
            .iter()
            .filter(|d| d.problem == Problem::Missing)
            .count();
        out.insert(
            t.into(),
            serde_json::json!({
                "damaged": damaged, "missing_parts": missing,
                "orphans": pick(&sc.orphans), "stray": pick(&sc.stray),
            }),
        );
    }
    serde_json::Value::Object(out)
}

/// What to do about each finding, one line each.
fn actions(dir: &Path, sc: &ScanResult, array: &str) -> Vec<String> {
    let d = dir.display();
    let mut v = Vec::new();
    if !sc.damaged.is_empty() {
        v.push(format!(
            "{} damaged batch(es): rerun the sweep's `gearsweep run … --out {d}`; it moves them to {d}/.quarantine/ and recomputes their runs",
            sc.damaged.len()
        ));
    }
    if sc.duplicates > 0 {
        v.push(format!(
            "{} runs are held by two parts (readers see them twice): run `gearsweep compact {d}` (one row per run; redundant parts to {d}/.quarantine/)",
            sc.duplicates
        ));
    }
    if !sc.stray.is_empty() {
        v.push(format!(
            "{} stray file(s) in the table folders (readers may fail on them or read their rows twice): move them out, or run `gearsweep compact {d}` (moves them to {d}/.quarantine/)",
            sc.stray.len()
        ));
    }
    if !sc.orphans.is_empty() {
        v.push(format!(
            "{} channel part(s) without a runs part (a batch being committed, or cut off by a kill): join on run_id to ignore them; the next `run` recomputes their batch and quarantines them after {} min",
            sc.orphans.len(),
            store::ORPHAN_AGE.as_secs() / 60
        ));
    }
    if !array.is_empty() {
        v.push(format!(
            "runs missing: rerun the sweep into {d} (shards --array={array})"
        ));
    }
    v
}

fn print_text(m: &Manifest, sc: &ScanResult, rows: &[serde_json::Value], actions: &[String]) {
    outln!(
        "sweep {} (spec hash {}): {} runs",
        m.name,
        &m.spec_hash[..16.min(m.spec_hash.len())],
        m.total
    );
    outln!(
        "done {} ({} failed), missing {}, {} runs parts, {} duplicate rows (parts checked by {})",
        sc.n_done,
        sc.n_failed,
        m.total - sc.n_done,
        sc.parts.len(),
        sc.duplicates,
        if sc.hashed { "blake3" } else { "length" }
    );
    if let Some(l) = chain_runs(m) {
        let c = chains_json(m, sc);
        outln!(
            "continuation: {} chains of {l} runs, {} complete (whole chains go to shards)",
            c["chains"],
            c["complete_chains"]
        );
    }
    for r in rows.iter().take(64) {
        let chains = match (r.get("chains"), r.get("complete_chains")) {
            (Some(c), Some(k)) => format!(", {c:>6} chains ({k} complete)"),
            _ => String::new(),
        };
        outln!(
            "  shard {:>4}: {:>8} runs, {:>8} done, {:>6} failed, {:>8} missing{chains}",
            r["shard"],
            r["runs"],
            r["done"],
            r["failed"],
            r["missing"]
        );
    }
    for d in &sc.damaged {
        outln!("damaged: {}/{}: {}", d.table, d.part, d.problem);
    }
    for p in &sc.redundant {
        outln!("duplicate: runs/{p}: every row is also in another part");
    }
    for f in &sc.stray {
        outln!("stray: {f}");
    }
    for f in sc.orphans.iter().take(16) {
        outln!("orphan: {f}");
    }
    if !sc.unverified.is_empty() {
        outln!(
            "{} runs parts have no checksum record (written by an older engine): lengths and hashes not checked",
            sc.unverified.len()
        );
    }
    for a in actions {
        outln!("action: {a}");
    }
}
