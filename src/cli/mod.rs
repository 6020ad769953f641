//! The `skylane` command line, the top floor: argument types, the environment's
//! stand-ins for scenario keys, and one module per command over the library
//! ([`crate::session`], [`crate::eval`], ...). `main` only parses and calls [`dispatch`].
//! Nothing outside this module and `main.rs` names it.

#![warn(missing_docs)]

pub mod args;
pub mod config;
pub mod demand;
pub mod eval;
pub mod probe;
pub mod progress;
pub mod run;
pub mod slurm;
pub mod summary;
pub mod summary_cmd;
pub mod train;

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};

/// Co-simulator for joint motion and radio control of UAV swarms on a 3D aerial highway.
///
/// SUMO moves the UAVs along a multi-lane aerial corridor (each lane is an altitude);
/// a policy picks each UAV's motion and base-station policy every decision step; a 3GPP
/// TR 36.777 radio model associates every UAV with a terrestrial base station or the HAPS.
#[derive(Parser, Debug)]
#[command(name = "skylane", version, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run episodes of a scenario with one policy and write CSV traces.
    ///
    /// Example: skylane run --scenario sumo-scenarios/aerial-highway --policy rule --episodes 3
    Run(run::RunArgs),
    /// Link-budget probe: every given UAV position against every station.
    ///
    /// Reads a CSV with columns uav,x,y,z and prints, per UAV x station, distance,
    /// elevation, antenna gain, LoS probability, path loss, received power, SINR and rate.
    /// HAPS rows use the whole HAPS bandwidth (b = 1) and full power (p = 1).
    ///
    /// Example: skylane channel --positions uavs.csv --no-fading --format csv
    Channel(probe::ChannelArgs),
    /// Coverage map over the network at one altitude: best terrestrial SINR and HAPS SNR.
    ///
    /// Writes coverage.png (the terrestrial layer, stations marked) and coverage.csv with
    /// one row per grid cell: x, y, z (m), best_tbs_sinr_db (the best terrestrial station's
    /// SINR), haps_snr_db (the HAPS link's SNR) and best_sinr_db (the better of the two).
    ///
    /// Example: skylane coverage --altitude 100 --out runs/coverage
    Coverage(probe::CoverageArgs),
    /// Write the demand an episode draws, as a SUMO route file: every vehicle's departure,
    /// lane, speed and desired speed (the controlled UAVs and any uncontrolled background
    /// vehicles of demand.background), drawn from the episode's seed as `run` draws it.
    ///
    /// Example: skylane demand --uavs 40 --seed 42 --out uavs-40-seed42.rou.xml
    Demand(demand::DemandArgs),
    /// Run a grid of policies x UAV counts x station counts x seeds and summarise it.
    ///
    /// Every cell is a separate `skylane run` process; --jobs of them run in parallel, on
    /// this machine or (--executor slurm) as one Slurm job array. Cells already done are
    /// skipped, so an interrupted grid resumes. Writes eval.csv (one row per cell x
    /// episode) and summary.csv (means with 95% confidence intervals).
    ///
    /// On Slurm, --out (and the skylane binary, its .venv and any model) must be on a
    /// filesystem every node shares; /tmp is refused.
    ///
    /// Example: skylane eval --policies sumo,rule --uavs 5,20 --stations 5,10 --jobs 2
    Eval(eval::EvalArgs),
    /// Summarise a CSV table: per group of --by columns, each metric's mean and the
    /// half-width of its 95% Student-t interval, as eval's summary.csv holds them.
    ///
    /// Example: skylane summary runs/eval/eval.csv --by policy,uavs_grid --out by-density.csv
    Summary(summary_cmd::SummaryArgs),
    /// Train a learning policy (see --policy) and write its learning curve, train.csv.
    ///
    /// Checkpoints (weights, optimiser state, replay buffer, RNG state, episode counter)
    /// go to --checkpoint every --checkpoint-every episodes; --resume continues a killed or
    /// finished run from its last checkpoint up to --episodes in total, on the same curve.
    ///
    /// Example: skylane train --policy ddqn --episodes 200 --out runs/ddqn
    Train(train::TrainArgs),
    /// Copy a trained checkpoint without its replay buffer, for a results directory.
    ///
    /// The copy holds the networks, optimiser state and counters: `run` and `eval` load it
    /// as they load the full checkpoint, and it takes about 125 KB (the default networks)
    /// where the full one takes tens of MB once the replay buffer fills. Training refuses
    /// to resume from it, and it never replaces a full checkpoint.
    ///
    /// Example: skylane export-policy runs/ddqn/checkpoint results/ddqn-policy
    ExportPolicy {
        /// A checkpoint directory written by `skylane train --policy ddqn|envelope`.
        from: PathBuf,
        /// Where the copy goes (created, or replaced when it holds an earlier copy).
        to: PathBuf,
    },
    /// Draw the seed paper's figures as PNGs from a directory of results.
    ///
    /// Learning curves (total, transport, telecom reward, steps) from DIR/train.csv and
    /// DIR/*/train.csv, one line per policy: a moving average with a ±1 sd band, or, when
    /// several files (seeds) hold one policy, their mean with a 95% CI over the runs; and, from
    /// DIR/eval.csv, total reward, telecom reward, collision rate and steps against UAV
    /// density and against station count (mean with 95% CI).
    ///
    /// Example: skylane plot runs/eval
    Plot {
        /// Directory with train.csv files and/or eval.csv.
        dir: PathBuf,
    },
}

/// Runs one parsed command.
pub fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Channel(args) => probe::channel(args),
        Command::Coverage(args) => probe::coverage(args),
        Command::Demand(args) => demand::demand(args),
        Command::Eval(args) => eval::eval(args),
        Command::Summary(args) => summary_cmd::summary(args),
        Command::Train(args) => train::train(args),
        Command::ExportPolicy { from, to } => export_policy(&from, &to),
        Command::Plot { dir } => crate::figures::plot_dir(&dir).map(|files| {
            for file in files {
                println!("wrote {}", file.display());
            }
        }),
    }
}

/// `skylane export-policy`: the copy, and one line saying what it holds. It replaces only
/// an earlier copy: over a full checkpoint (the source itself, say) it would destroy the
/// replay buffer that resuming that run needs.
fn export_policy(from: &std::path::Path, to: &std::path::Path) -> anyhow::Result<()> {
    if agents::rl::checkpoint_info(to).is_ok_and(|info| !info.replay_dropped) {
        anyhow::bail!(
            "'{}' holds a full checkpoint, which the copy would replace; export into another directory",
            to.display()
        );
    }
    let info = agents::rl::export_for_evaluation(from, to)
        .with_context(|| format!("cannot export the checkpoint in '{}'", from.display()))?;
    println!(
        "wrote {}: {} after {} episodes, without its replay buffer",
        to.display(),
        info.policy,
        info.episodes_done
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn policy_help_lists_every_policy() {
        let help = Cli::command()
            .find_subcommand_mut("run")
            .unwrap()
            .render_long_help()
            .to_string();
        for name in crate::policies::all_names() {
            assert!(help.contains(name), "run --help lacks {name}: {help}");
        }
        let help = Cli::command()
            .find_subcommand_mut("train")
            .unwrap()
            .render_long_help()
            .to_string();
        for name in crate::policies::trainable_names() {
            assert!(help.contains(name), "train --help lacks {name}: {help}");
        }
    }
}
