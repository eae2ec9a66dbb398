//! `gearsweep report DIR [-o REPORT_DIR] [--run ID] [--sweep-dir DIR]`: figures and an
//! `index.html` from a dataset (`src/report/`, docs/REPORT.md).

use std::path::PathBuf;

use super::Failure;
use crate::report::{self, Options};

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub(super) struct ReportArgs {
    /// Dataset folder (the --out of `gearsweep run`; default: $GEARSWEEP_OUT).
    #[arg(env = "GEARSWEEP_OUT")]
    dir: PathBuf,
    /// Output folder for the figures and index.html (default DIR/report).
    #[arg(short = 'o', long = "out")]
    out: Option<PathBuf>,
    /// Run of the single-run figures: a run id or a unique prefix of one (default: the
    /// flexible-ring run with the largest rim fluctuation).
    #[arg(long)]
    run: Option<String>,
    /// Folder the frozen sweep's `system` path is relative to (default: the dataset's frozen
    /// inputs, `DIR/inputs/`; for a dataset without them, the folder of the sweep file it was
    /// created from).
    #[arg(long)]
    sweep_dir: Option<PathBuf>,
}

pub(super) fn run(a: &ReportArgs) -> Result<(), Failure> {
    let opts = Options {
        out: a.out.clone(),
        run: a.run.clone(),
        sweep_dir: a.sweep_dir.clone(),
    };
    let s = report::generate(&a.dir, &opts).map_err(|e| {
        if e.is_input() {
            Failure::Input(e.to_string())
        } else {
            Failure::Engine(e.into())
        }
    })?;
    for n in &s.notes {
        eprintln!("note: {n}");
    }
    outln!(
        "{}: {} figures ({}), index.html",
        s.out.display(),
        s.figures.len(),
        s.figures.join(", ")
    );
    Ok(())
}
