//! Tests of model modules that need the canonical systems ([`crate::model::samples`], the
//! top of the layer): kept here so that no module imports one above it, not even in tests.

mod lumped;
mod operating;
mod ring;
mod ring_structure;
