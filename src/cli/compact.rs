//! `gearsweep compact DIR [--target-rows N]`: verify every part, quarantine damaged and
//! redundant parts and stray files, merge small parts of each table (values unchanged, one row
//! per run).

use std::path::PathBuf;

use crate::cli::Failure;
use crate::sweep::store::{self, Layout, Manifest, Schemas};

/// Arguments of `compact`.
#[derive(Debug, clap::Args)]
pub(crate) struct CompactArgs {
    /// Dataset folder (default: $GEARSWEEP_OUT).
    #[arg(env = "GEARSWEEP_OUT")]
    dir: PathBuf,
    /// Largest number of runs in a merged part.
    #[arg(long, default_value_t = 100_000)]
    target_rows: usize,
}

pub(crate) fn run(a: &CompactArgs) -> Result<(), Failure> {
    let layout = Layout::new(&a.dir);
    let m = Manifest::read(&layout).map_err(|e| Failure::Input(e.to_string()))?;
    let s = Schemas::from_manifest(&m).map_err(|e| Failure::Input(e.to_string()))?;
    let r = store::compact(&layout, &s, m.total, a.target_rows.max(1))
        .map_err(|e| Failure::Engine(e.into()))?;
    outln!(
        "compacted {}: {} runs parts → {} ({} merged, {} duplicate rows written once)",
        a.dir.display(),
        r.parts_before,
        r.parts_after,
        r.merged,
        r.duplicate_rows_merged
    );
    for q in &r.quarantined {
        outln!("quarantined damaged part (its runs are recomputed by the next `run`): {q}");
    }
    for q in &r.redundant {
        outln!("quarantined redundant part (its rows are in another part): runs/{q}");
    }
    for q in &r.stray_moved {
        outln!("moved stray file to {}/.quarantine/: {q}", a.dir.display());
    }
    if r.skipped > 0 {
        outln!(
            "{} group(s) left unmerged (the merged name is taken by another part)",
            r.skipped
        );
    }
    Ok(())
}
