//! The skylane co-simulator as a library: scenario files, the SUMO-stepped control loop
//! and the CSV traces, and the command line ([`cli`]); the `skylane` binary only parses and
//! dispatches.

pub mod cli;
pub mod env;
pub mod eval;
pub mod figures;
pub mod memory_learner;
pub mod network;
pub mod plot;
pub mod policies;
pub mod scenario;
pub mod sim;
pub mod trace;
