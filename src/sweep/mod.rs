//! Layer 4, the sweep engine: spec, plan, run identity, runner and the Parquet dataset.
//!
//! `spec` (raw sweep-file types) → `plan` (validated plan, lazy index → parameters) →
//! `identity` (run ids) → `runner` (rayon pool, isolation, batches) → `store` (commit protocol,
//! scan, quarantine, compaction) → `estimate` (what `gearsweep plan` reports: shard split,
//! disk and wall-time estimates), with `tables` (columns and schemas), `keypath` (key-path
//! get/set on TOML tables), `index_set` (done and failed runs as intervals), `rng` (counter-based sampling), `progress` (terminal reporting) and `verify` (predicted
//! resonances against simulated speed scans).
//! Uses `model`, `solve`, `post`; nothing below uses it. See `docs/SWEEPS.md`.

pub mod estimate;
pub mod identity;
pub mod index_set;
pub mod keypath;
pub mod plan;
pub mod progress;
pub mod rng;
pub mod runner;
pub mod spec;
pub mod store;
pub mod tables;
pub mod verify;
