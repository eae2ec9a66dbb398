//! `gearsweep compact DIR [--target-rows N]`: merge small parts of each table, values unchanged.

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
        "compacted {}: {} runs parts → {} ({} merged)",
        a.dir.display(),
        r.parts_before,
        r.parts_after,
        r.merged
    );
    Ok(())
}
