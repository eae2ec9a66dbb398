//! Layer 2, solvers: modal analysis, the equations of motion of a run and their time
//! integration.

pub mod coupled;
pub mod dynamics;
pub mod impact;
pub mod integrate;
pub mod modal;
pub mod start;
