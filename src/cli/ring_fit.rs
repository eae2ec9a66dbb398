//! `gearsweep ring-fit SYSTEM [--key KEY]... [--max-iterations N] [--json]`: least squares on
//! the dimensions of the system's `[ring.structure]` so that its built-in FE modes match the
//! paper's Table 2 ([`crate::model::ring_fit`]); prints the fitted dimensions, the residual
//! per mode and whether the order of the mode families and the doublet/single pattern match.

use std::path::PathBuf;

use super::{Failure, print_json, read_text};
use crate::model::raw::RawSystem;
use crate::model::reference::published;
use crate::model::ring_fit::{self, FitOptions};
use crate::source::parse_toml;

/// Arguments of `ring-fit`.
#[derive(Debug, clap::Args)]
pub(super) struct RingFitArgs {
    /// System file (TOML) with a `[ring.structure]` table: its values are the starting point.
    system: PathBuf,
    /// A `[ring.structure]` key to fit (repeatable; each written in the system file with a
    /// value > 0). Default: those of rim_thickness_mm, web.thickness_mm, web.length_mm,
    /// flange.thickness_mm, flange.length_mm that the file writes.
    #[arg(long = "key", value_name = "KEY")]
    keys: Vec<String>,
    /// Most Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 40)]
    max_iterations: usize,
    /// Machine-readable JSON on stdout.
    #[arg(long)]
    json: bool,
}

/// The keys fitted without `--key`.
const DEFAULT_KEYS: [&str; 5] = [
    "rim_thickness_mm",
    "web.thickness_mm",
    "web.length_mm",
    "flange.thickness_mm",
    "flange.length_mm",
];

pub(super) fn run(a: &RingFitArgs) -> Result<(), Failure> {
    let text = read_text(&a.system)?;
    let file = a.system.display().to_string();
    let (raw, map) = parse_toml::<RawSystem>(&file, &text)?;
    let keys: Vec<String> = if a.keys.is_empty() {
        ring_fit::written_keys(&raw, &DEFAULT_KEYS)
    } else {
        a.keys.clone()
    };
    let opts = FitOptions {
        max_iterations: a.max_iterations,
        ..FitOptions::default()
    };
    let report =
        ring_fit::fit(&raw, &map, &keys, &published().paper.table2.modes, &opts).map_err(|e| {
            match e {
                ring_fit::FitError::Spec(s) => Failure::from(s),
                other => Failure::Engine(other.into()),
            }
        })?;
    if a.json {
        let v = serde_json::to_value(&report).map_err(|e| Failure::Engine(e.into()))?;
        return print_json(&v);
    }
    outln!("{report}");
    Ok(())
}
