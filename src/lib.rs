//! The skylane co-simulator as a library, in floors:
//!
//! - [`inputs`] reads SUMO's files and [`scenario`] holds the `scenario.toml` schema;
//!   [`traffic`] turns them into each episode's demand;
//! - [`sim`] is the step pipeline, recording its rows through a [`sim::TraceSink`] that
//!   [`trace`] implements per file format, and [`policies`] is the registry it runs;
//! - [`session`] resolves a scenario with a driver's overrides, opens a run and trains;
//!   [`env`] drives the same pipeline one step at a time for the Python envs, [`eval`]
//!   runs grids of runs, [`figures`] and [`plot`] draw their results;
//! - [`cli`] is the command line over all of it; the `skylane` binary only parses and
//!   dispatches, and nothing below the CLI names it.

pub mod cli;
pub mod env;
pub mod eval;
pub mod figures;
pub mod inputs;
pub mod plot;
pub mod policies;
pub mod scenario;
pub mod session;
pub mod sim;
pub mod trace;
pub mod traffic;

/// An error and its causes on one line, as every driver reports a user error.
pub fn one_line(err: &anyhow::Error) -> String {
    format!("{err:#}").replace('\n', " ")
}
