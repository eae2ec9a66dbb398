//! Layer 5, reports: what a dataset and the verification checks look like to a reader.

pub mod validation;
