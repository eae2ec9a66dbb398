//! Canonical systems shared by tests, benches and examples: the paper's gear set and
//! the Lin & Parker (1999) example. They are parsed from the very files shipped in
//! `sweeps/systems/`, so the library and the command line cannot drift apart.

use crate::model::raw::RawSystem;
use crate::model::ring::{RingModel, parse_ring_modes};
use crate::model::system::System;
use crate::source::{SourceMap, parse_toml};

/// Text of `sweeps/systems/paper-l-ring.toml`.
pub const PAPER_L_RING_TOML: &str = include_str!("../../sweeps/systems/paper-l-ring.toml");
/// Text of `sweeps/systems/paper-l-ring-modes.csv` (the paper's Table 2 as ring modes).
pub const PAPER_L_RING_MODES_CSV: &str =
    include_str!("../../sweeps/systems/paper-l-ring-modes.csv");
/// Text of `sweeps/systems/paper-l-ring-fitted.toml` (the paper's ring as a structure fitted
/// to Table 2, docs/RING.md §7.2; it names no other file).
pub const PAPER_L_RING_FITTED_TOML: &str =
    include_str!("../../sweeps/systems/paper-l-ring-fitted.toml");
/// Text of `sweeps/systems/lin-parker-1999.toml`.
pub const LIN_PARKER_1999_TOML: &str = include_str!("../../sweeps/systems/lin-parker-1999.toml");

fn with_planets(file: &str, text: &str, n: usize, enforce_assembly: bool) -> System {
    let (mut raw, map): (RawSystem, SourceMap) =
        parse_toml(file, text).expect("shipped system file parses");
    raw.planets.count = n as i64;
    if !enforce_assembly {
        raw.planets.enforce_assembly = Some(false);
    }
    System::from_raw(raw, &map, &embedded).expect("shipped system file is valid")
}

/// The shipped files a canonical system may name, from the binary itself.
pub fn embedded(name: &str) -> Result<String, String> {
    match name {
        "paper-l-ring-modes.csv" => Ok(PAPER_L_RING_MODES_CSV.to_string()),
        other => Err(format!("`{other}` is not a shipped file")),
    }
}

/// The paper's set (Table 1) with `n` planets, equally spaced (3 or 5 assemble; for 4 use
/// [`paper_l_ring_forced`]).
pub fn paper_l_ring(n: usize) -> System {
    with_planets(
        "sweeps/systems/paper-l-ring.toml",
        PAPER_L_RING_TOML,
        n,
        true,
    )
}

/// The paper's set (as shipped: N = 3) with `key = value` overrides as on the command line
/// (`--set`), its files attached from the embedded copies.
pub fn paper_l_ring_with(sets: &[(&str, &str)]) -> System {
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    System::from_toml_str_with_sets("paper-l-ring.toml", PAPER_L_RING_TOML, &sets, &embedded)
        .expect("the shipped paper set with valid overrides")
}

/// The paper's set with `n` equally spaced planets even where they cannot be assembled (the
/// paper's own choice for N = 4).
pub fn paper_l_ring_forced(n: usize) -> System {
    with_planets(
        "sweeps/systems/paper-l-ring.toml",
        PAPER_L_RING_TOML,
        n,
        false,
    )
}

/// The Lin & Parker (1999) example with `n` equally spaced planets.
pub fn lin_parker_1999(n: usize) -> System {
    with_planets(
        "sweeps/systems/lin-parker-1999.toml",
        LIN_PARKER_1999_TOML,
        n,
        true,
    )
}

/// The paper's ring modes (Table 2 with the paper's mode classes, thin-ring shapes and
/// masses; assumptions in the CSV header and docs/RING.md), mesh radius = the paper set's ring
/// pitch radius (307.8 mm).
pub fn paper_modes() -> RingModel {
    let file = "sweeps/systems/paper-l-ring-modes.csv";
    let modes = parse_ring_modes(
        file,
        PAPER_L_RING_MODES_CSV,
        crate::model::excitation::DEFAULT_RING_DAMPING,
    )
    .expect("shipped ring modes parse");
    let sys = paper_l_ring(3);
    let mesh_radius = sys
        .gears()
        .as_ref()
        .expect("paper set has gears")
        .ring
        .pitch;
    RingModel {
        modes,
        mesh_radius,
        source: format!("table {file}"),
    }
}
