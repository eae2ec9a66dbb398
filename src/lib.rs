//! gearsweep: parameter sweeps of planetary gear dynamics with a flexible (L-shaped) ring gear.
//!
//! Layers, each using only those before it (brief §7): [`source`] (input locations) →
//! [`model`] (geometry, stiffness, lumped assembly; no I/O) → [`solve`] (modal analysis,
//! integration) → [`post`] (what a run yields) → [`sweep`] (spec, plan, runner, Parquet store)
//! → [`report`] (figures from a dataset, the validation document) → [`cli`]. See
//! `docs/ARCHITECTURE.md` and `docs/SWEEPS.md`.

pub mod cli;
pub mod model;
pub mod post;
pub mod report;
pub mod solve;
pub mod source;
pub mod sweep;

/// Version of the physical model; part of every run's identity hash.
pub const MODEL_VERSION: &str = "1";
