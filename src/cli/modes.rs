//! `gearsweep modes SYSTEM [--planets N] [--ring rigid|modal] [--json]`: natural frequencies at
//! mean mesh stiffness ([`crate::post::modes::ModesReport`]).
//!
//! - `--ring rigid` (the default when the system's `ring.model` is `rigid`): the Lin & Parker
//!   (1999) lumped model at Ω_c = 0, grouped by degeneracy and classified.
//! - `--ring modal` (the default when `ring.model = "modal"`): the coupled modal analysis of
//!   `solve::coupled` (docs/RING.md §4): the lumped model plus the ring's elastic modes,
//!   coupled through the ring–planet meshes at the t = 0 contact points; per mode its class, the
//!   ring's share of the kinetic energy and the ring orders m that share holds.

use super::{Failure, SystemArgs, load_system_with, print_report, print_text};
use crate::model::raw::RingModelKind;
use crate::post::modes::ModesReport;

/// Arguments of `modes`.
#[derive(Debug, clap::Args)]
pub(super) struct ModesArgs {
    #[command(flatten)]
    system: SystemArgs,
    /// Ring model: `rigid` (lumped modes, Lin & Parker) or `modal` (coupled with the ring's
    /// elastic modes from `ring.modes_file` or `ring.source = "analytic"`). Default: the system's
    /// `ring.model`.
    #[arg(long)]
    ring: Option<String>,
}

pub(super) fn run(a: &ModesArgs) -> Result<(), Failure> {
    let sets = super::system_overrides(&a.system, a.ring.as_deref())?;
    let sys = load_system_with(&a.system.system, &sets)?;
    let result = if sys.ring().model == RingModelKind::Modal {
        coupled_modes(&sys, a.system.json)
    } else {
        lumped_modes(&sys, a.system.json)
    };
    for w in sys.warnings() {
        eprintln!("warning: {w}");
    }
    result
}

fn lumped_modes(sys: &crate::model::system::System, json: bool) -> Result<(), Failure> {
    let caches = crate::solve::run::Caches::new();
    let report = ModesReport::lumped(sys, &caches).map_err(|e| Failure::Engine(e.into()))?;
    render(&report, json)
}

fn coupled_modes(sys: &crate::model::system::System, json: bool) -> Result<(), Failure> {
    let engine = |e: String| Failure::Engine(anyhow::anyhow!("{e}"));
    let caches = crate::solve::run::Caches::new();
    let d = crate::solve::run::equations(sys, &caches).map_err(|e| engine(e.to_string()))?;
    let ring_modes = d.ring().map_or(0, |r| r.modes.len());
    let report =
        ModesReport::coupled(sys, &d, ring_modes).map_err(|e| Failure::Engine(e.into()))?;
    render(&report, json)
}

fn render(report: &ModesReport, json: bool) -> Result<(), Failure> {
    if json {
        return print_report(report);
    }
    print_text(report);
    Ok(())
}
