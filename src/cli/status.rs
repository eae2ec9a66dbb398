//! `gearsweep status DIR [--shards N] [--json]`: done / failed / missing runs per shard, from
//! the committed parts alone, and the `--array=` list of shards still to run.

use std::path::PathBuf;

use crate::cli::{Failure, print_json};
use crate::sweep::plan::shard_range;
use crate::sweep::store::{self, Layout, Manifest};

/// Arguments of `status`.
#[derive(Debug, clap::Args)]
pub(crate) struct StatusArgs {
    /// Dataset folder (default: $GEARSWEEP_OUT).
    #[arg(env = "GEARSWEEP_OUT")]
    dir: PathBuf,
    /// Shard count to report by (default: the sweep file's `[output] shards`, else 1).
    #[arg(long)]
    shards: Option<u64>,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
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

pub(crate) fn run(a: &StatusArgs) -> Result<(), Failure> {
    let layout = Layout::new(&a.dir);
    let m = Manifest::read(&layout).map_err(|e| Failure::Input(e.to_string()))?;
    let n = a.shards.or(m.shards).unwrap_or(1);
    if n == 0 {
        return Err(Failure::Input("--shards must be ≥ 1".into()));
    }
    let sc = store::scan(&layout, m.total, &m.spec_hash, false)
        .map_err(|e| Failure::Engine(e.into()))?;
    let count = |b: &store::Bits| -> Vec<u64> {
        (0..n)
            .map(|i| {
                let r = shard_range(m.total, i, n);
                b.count_range(r.start, r.end)
            })
            .collect()
    };
    let done = count(&sc.done);
    let failed = count(&sc.failed);
    let mut rows = Vec::new();
    let mut todo = Vec::new();
    for i in 0..n {
        let r = shard_range(m.total, i, n);
        let runs = r.end - r.start;
        let d = done[i as usize];
        let missing = runs - d;
        if missing > 0 {
            todo.push(i);
        }
        rows.push(serde_json::json!({
            "shard": i, "start": r.start, "end": r.end, "runs": runs,
            "done": d, "ok": d - failed[i as usize], "failed": failed[i as usize], "missing": missing,
        }));
    }
    let total_done = sc.n_done;
    let array = array_list(&todo);
    if a.json {
        return print_json(&serde_json::json!({
            "name": m.name, "spec_hash": m.spec_hash, "total_runs": m.total,
            "done": total_done, "failed": sc.n_failed, "missing": m.total - total_done,
            "complete": total_done == m.total,
            "parts": sc.parts.len(), "duplicate_rows": sc.duplicates,
            "damaged_parts": sc.quarantined, "orphan_parts": sc.orphans,
            "shards": rows, "array": array,
        }));
    }
    outln!(
        "sweep {} (spec hash {}): {} runs",
        m.name,
        &m.spec_hash[..16.min(m.spec_hash.len())],
        m.total
    );
    outln!(
        "done {} ({} failed), missing {}, {} runs parts",
        total_done,
        sc.n_failed,
        m.total - total_done,
        sc.parts.len()
    );
    for r in rows.iter().take(64) {
        outln!(
            "  shard {:>4}: {:>8} runs, {:>8} done, {:>6} failed, {:>8} missing",
            r["shard"],
            r["runs"],
            r["done"],
            r["failed"],
            r["missing"]
        );
    }
    if !sc.quarantined.is_empty() {
        outln!(
            "damaged parts (quarantined by the next run): {}",
            sc.quarantined.join(", ")
        );
    }
    if todo.is_empty() {
        outln!("complete");
    } else {
        outln!("--array={array}");
    }
    Ok(())
}
