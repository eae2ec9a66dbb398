//! Layer 2, solvers: modal analysis, the equations of motion of a run and their time
//! integration.

pub mod assemble;
pub mod balance;
pub mod coupled;
pub mod dynamics;
pub mod handover;
pub mod impact;
pub mod inputs;
pub mod integrate;
pub mod mean_modes;
pub mod modal;
pub mod modal_forces;
pub mod run;
pub mod sdof;
pub mod start;

#[cfg(test)]
mod tests;
