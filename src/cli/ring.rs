//! `gearsweep ring SYSTEM [--planets N] [--json | --csv]`: the ring body's section and the ring
//! modes of the system's `ring.source` ([`crate::post::ring::RingReport`]). `--csv` prints the
//! modes as a `ring-modes.v1` table that `ring.modes_file` reads back.

use super::{Failure, SystemArgs, load_system, print_report, print_text, reader_beside};
use crate::post::ring::RingReport;

/// Arguments of `ring`.
#[derive(Debug, clap::Args)]
pub(super) struct RingArgs {
    #[command(flatten)]
    system: SystemArgs,
    /// The modes as a ring-modes.v1 CSV table on stdout (schemas/ring-modes.v1.json).
    #[arg(long, conflicts_with = "json")]
    csv: bool,
}

pub(super) fn run(a: &RingArgs) -> Result<(), Failure> {
    let sys = load_system(&a.system)?;
    let report = RingReport::of(&sys, &reader_beside(&a.system.system))?;
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    if a.system.json {
        return print_report(&report);
    }
    if a.csv {
        super::print_text(&report.modes_csv());
        return Ok(());
    }
    print_text(&report);
    Ok(())
}
