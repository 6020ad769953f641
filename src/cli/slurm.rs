//! `skylane eval --executor slurm`: its flags, and following the job array with a
//! progress bar. The script and the queue are `crate::eval::slurm`'s.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressStyle};

use crate::eval::Grid;
use crate::eval::slurm::{self, PerTaskLlm, Progress, Resources, SlurmJob, Submitted};

/// Where the cells of a grid run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Executor {
    /// Processes on this machine, --jobs at a time.
    #[default]
    Local,
    /// One Slurm job array, a task per cell, --jobs tasks at a time.
    Slurm,
}

/// Where the LLM cells of a Slurm grid find their server.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LlmServer {
    /// Every task uses the one server of --llm-base-url (or the scenario's).
    #[default]
    Shared,
    /// Every task starts its own llama-server (scripts/llm-server.sh) on a free port of
    /// its node and stops it when the task ends, whatever ends it.
    PerTask,
}

/// The Slurm executor's flags.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct SlurmArgs {
    /// Partition of the job array.
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// Time limit per task, in any sbatch format (e.g. 02:00:00).
    #[arg(long)]
    pub slurm_time: Option<String>,
    /// CPUs per task (also the per-task LLM server's threads).
    #[arg(long)]
    pub slurm_cpus_per_task: Option<u32>,
    /// Memory per task, in any sbatch format (e.g. 8G).
    #[arg(long)]
    pub slurm_mem: Option<String>,
    /// GPUs per task.
    #[arg(long)]
    pub slurm_gpus_per_task: Option<u32>,
    /// A site-specific sbatch option line, repeatable (e.g. "--account=abc --qos=short").
    #[arg(long, allow_hyphen_values = true)]
    pub slurm_extra: Vec<String>,
    /// Write OUT/slurm/eval.sbatch and print it, without submitting.
    #[arg(long)]
    pub slurm_dry_run: bool,
    /// Where the LLM cells' server comes from.
    #[arg(long, value_enum, default_value_t = LlmServer::Shared)]
    pub llm_server: LlmServer,
    /// GGUF model of --llm-server per-task, on a filesystem every node shares.
    #[arg(long)]
    pub llm_model_path: Option<PathBuf>,
    /// llama-server binary of --llm-server per-task, for the nodes (default: the one
    /// scripts/setup-llm.sh installs).
    #[arg(long)]
    pub llama_server: Option<PathBuf>,
}

impl SlurmArgs {
    /// Refuses Slurm flags without `--executor slurm`, and a per-task server without its
    /// model on a shared filesystem.
    pub fn check(&self, executor: Executor, out: &Path) -> anyhow::Result<()> {
        if executor == Executor::Local {
            if let Some(flag) = self.first_flag() {
                bail!("{flag} needs --executor slurm");
            }
            return Ok(());
        }
        slurm::check_shared(out)?;
        match (self.llm_server, &self.llm_model_path) {
            (LlmServer::PerTask, None) => {
                bail!(
                    "--llm-server per-task needs --llm-model-path FILE on a filesystem every node shares"
                )
            }
            (LlmServer::PerTask, Some(model)) => {
                check_model(model)?;
                match &self.llama_server {
                    Some(server) if !server.is_file() => {
                        bail!("--llama-server '{}' does not exist", server.display())
                    }
                    _ => Ok(()),
                }
            }
            (LlmServer::Shared, _) => Ok(()),
        }
    }

    /// The first Slurm-only flag given, by its name.
    fn first_flag(&self) -> Option<&'static str> {
        [
            ("--slurm-partition", self.slurm_partition.is_some()),
            ("--slurm-time", self.slurm_time.is_some()),
            ("--slurm-cpus-per-task", self.slurm_cpus_per_task.is_some()),
            ("--slurm-mem", self.slurm_mem.is_some()),
            ("--slurm-gpus-per-task", self.slurm_gpus_per_task.is_some()),
            ("--slurm-extra", !self.slurm_extra.is_empty()),
            ("--slurm-dry-run", self.slurm_dry_run),
            ("--llm-server", self.llm_server != LlmServer::Shared),
            ("--llm-model-path", self.llm_model_path.is_some()),
            ("--llama-server", self.llama_server.is_some()),
        ]
        .into_iter()
        .find(|(_, given)| *given)
        .map(|(flag, _)| flag)
    }

    /// The job the grid becomes, with `jobs` tasks at a time.
    pub fn job(&self, jobs: usize) -> anyhow::Result<SlurmJob> {
        let exe = std::env::current_exe().context("cannot locate the skylane executable")?;
        let workdir = std::env::current_dir().context("cannot read the working directory")?;
        Ok(SlurmJob {
            exe,
            workdir,
            throttle: jobs,
            resources: Resources {
                partition: self.slurm_partition.clone(),
                time: self.slurm_time.clone(),
                cpus_per_task: self.slurm_cpus_per_task,
                mem: self.slurm_mem.clone(),
                gpus_per_task: self.slurm_gpus_per_task,
                extra: self.slurm_extra.clone(),
            },
            llm: self.per_task_llm(),
        })
    }

    fn per_task_llm(&self) -> Option<PerTaskLlm> {
        let model = self.llm_model_path.as_ref()?;
        (self.llm_server == LlmServer::PerTask).then(|| PerTaskLlm {
            model: absolute(model),
            server: self.llama_server.as_deref().map(absolute),
            script: Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/llm-server.sh"),
        })
    }
}

/// The model must exist here and not sit in a node-local directory.
fn check_model(model: &Path) -> anyhow::Result<()> {
    if !model.is_file() {
        bail!("--llm-model-path '{}' does not exist", model.display());
    }
    slurm::check_shared(model).map_err(|_| {
        anyhow::anyhow!(
            "--llm-model-path '{}' is in a node-local directory; the model must be on a filesystem every node shares",
            model.display()
        )
    })
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Writes the script for the cells still to run and prints it, submitting nothing.
pub fn dry_run(grid: &Grid, out: &Path, job: &SlurmJob) -> anyhow::Result<()> {
    let tasks = slurm::pending_tasks(grid, out)?;
    if tasks.is_empty() {
        println!("every cell is done; nothing to submit");
        return Ok(());
    }
    let path = slurm::write_script(grid, out, job, &tasks)?;
    print!("{}", std::fs::read_to_string(&path)?);
    println!(
        "# dry run: wrote {} ({} cells); submit it with sbatch, or run without --slurm-dry-run to submit and follow it",
        path.display(),
        tasks.len()
    );
    Ok(())
}

/// Submits the missing cells (or takes the grid's job still queued), follows the job
/// with a progress bar, and fails naming every cell that did not finish; returns how
/// many cells the job ran.
pub fn run(grid: &Grid, out: &Path, job: &SlurmJob) -> anyhow::Result<usize> {
    let Some(submitted) = slurm::start(grid, out, job)? else {
        return Ok(0);
    };
    announce(&submitted, out);
    let bar = ProgressBar::new(submitted.tasks.len() as u64).with_style(
        ProgressStyle::with_template(
            "{spinner} slurm job {prefix}: {pos}/{len} cells done [{elapsed_precise}] {msg}",
        )
        .expect("static template"),
    );
    bar.set_prefix(submitted.id.clone());
    slurm::follow(&submitted.id, out, &submitted.tasks, |p| show(&bar, p))?;
    bar.finish_and_clear();
    slurm::check_finished(&submitted.id, out, &submitted.tasks)?;
    Ok(submitted.tasks.len())
}

/// Says which job runs the cells and how to stop it (leaving `eval` does not).
fn announce(submitted: &Submitted, out: &Path) {
    let what = if submitted.earlier {
        "following the grid's earlier job"
    } else {
        "submitted job"
    };
    println!(
        "{what} {} ({} cells; logs in {}); stopping this command leaves it running, scancel {} cancels it, and a rerun collects it",
        submitted.id,
        submitted.tasks.len(),
        out.join(slurm::SLURM_DIR).display(),
        submitted.id
    );
}

fn show(bar: &ProgressBar, progress: &Progress) {
    bar.set_position(progress.done as u64);
    bar.set_message(format!(
        "running {}, pending {}, failed {}",
        progress.queue.running, progress.queue.pending, progress.failed
    ));
}
