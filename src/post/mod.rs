//! Layer 3, post-processing: one run from system to metrics, spectra and time series, and the
//! serialisable reports the command line prints (`info`, `modes`, `resonance_map`, `ring`, `run_report`).

mod carrier_branch;
pub mod checks;
pub mod coexist;
pub mod info;
pub mod metrics;
pub mod modes;
pub mod orbit;
pub mod peaks;
pub mod record;
pub mod resonance;
pub mod resonance_forces;
pub mod resonance_map;
pub mod ring;
pub mod run;
pub mod run_report;
pub mod spectrum;
