//! Integration tests: the real `gearsweep` binary on real files, a temp dir per test.
//! One test binary (faster to build and link than one per file); each module covers one
//! command.

mod chain;
mod coexist;
mod common;
mod hostile;
mod info;
mod modes;
mod physics;
mod report;
mod resonances;
mod ring;
mod ring_cmd;
mod ring_design;
mod ring_fit;
mod schema;
mod sdof;
mod signals;
mod simulate;
mod start;
mod store;
mod sweep;
