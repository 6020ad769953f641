//! `skylane`: co-simulation of UAV swarms on a 3D aerial highway, with SUMO for traffic
//! and a 3GPP radio model for terrestrial base stations and a HAPS. The commands live in
//! `skylane::cli`; this binary only prepares the process, parses and dispatches.

use std::process::ExitCode;

use clap::Parser;

use skylane::cli::{Cli, dispatch};
use skylane::one_line;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, which turns `skylane ... | head` into a panic on the next
    // print; the default action ends the process quietly, as for any Unix tool.
    // SAFETY: first statement of main, before any thread or I/O.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // candle parallelises small matmuls badly: one thread is 2-3x faster for these MLPs,
    // and candle reads the variable on every call. Set before any thread exists.
    let (variable, value) = agents::rl::single_thread_env();
    if std::env::var_os(variable).is_none() {
        // SAFETY: first statement of main, no other thread is running yet.
        unsafe { std::env::set_var(variable, value) };
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    match dispatch(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", one_line(&err));
            ExitCode::FAILURE
        }
    }
}
