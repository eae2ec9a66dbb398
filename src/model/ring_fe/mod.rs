//! The ring gear body as an axisymmetric elastic solid: its r–z cross-section
//! ([`section::Section`], rectangular blocks and clamped faces) and, from it, the ring's modes
//! by finite elements with circumferential Fourier harmonics (`docs/RING.md`).
//!
//! Leaf of the model layer: imports no other model module, so both the system file's ring
//! structure and an FE code's exported geometry can be turned into a [`section::Section`].

pub mod section;
