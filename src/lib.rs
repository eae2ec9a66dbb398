//! gearsweep: parameter sweeps of planetary gear dynamics with a flexible (L-shaped) ring gear.
//!
//! It reproduces and extends the rigid–flexible coupled model of *Study on Structural
//! Vibration Characteristics of L-Shaped Flexible Ring Gear and Establishment of System
//! Coupling Vibration Model* (the seed paper, key `[paper]`), on the lumped planetary model of
//! Lin & Parker, *Analytical characterization of the unique properties of planetary gear free
//! vibration*, J. Vib. Acoust. 121(3):316–321 (1999). Full citations of every source:
//! `docs/REFERENCES.md`; the published values the tests and `gearsweep validate` compare
//! against: [`model::reference`].
//!
//! Layers, each using only those before it (imports point downward only): [`source`] (input
//! locations; with [`rng`], the SplitMix64 generator, a base every layer may use) →
//! [`model`] (geometry, stiffness, lumped assembly; no I/O) → [`solve`] (modal analysis,
//! integration) → [`post`] (what a run yields) → [`sweep`] (spec, plan, runner, Parquet store)
//! → [`report`] (figures from a dataset, the validation document) → [`cli`]. See
//! `docs/ARCHITECTURE.md` and `docs/SWEEPS.md`.

pub mod cli;
pub mod model;
pub mod post;
pub mod report;
pub mod rng;
pub mod solve;
pub mod source;
pub mod sweep;

/// Version of the physical model; part of every run's identity hash.
pub const MODEL_VERSION: &str = "1";
