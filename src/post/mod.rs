//! Layer 3, post-processing: one run from system to metrics, spectra and time series.

pub mod checks;
pub mod metrics;
pub mod record;
pub mod resonance;
pub mod run;
pub mod spectrum;
