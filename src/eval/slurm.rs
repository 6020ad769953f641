//! The Slurm executor of the evaluation grid: one sbatch job array with a task per cell
//! not yet done, followed with `squeue` until it leaves the queue. Slurm schedules; this
//! module only writes the script, submits it and reads the cells' markers.
//!
//! No accounting database is assumed (no `sacct`): a task's own trap writes `DONE` after
//! a good run or `FAILED` (exit code and Slurm log) otherwise, in the cell's directory,
//! which every node must see. A task killed outright leaves neither, and a rerun submits
//! it again.

use std::ffi::OsStr;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};

use super::{Cell, DONE, Grid};

/// The marker a task leaves in its cell's directory when it ends badly: its exit code
/// and its Slurm log.
pub const FAILED: &str = "FAILED";

/// Directory under the grid's output directory for the script, the job id and the logs.
pub const SLURM_DIR: &str = "slurm";

/// File name of the generated job-array script under [`SLURM_DIR`].
pub const SCRIPT: &str = "eval.sbatch";

/// File under [`SLURM_DIR`] holding the id of the last job submitted for the grid.
const JOB_FILE: &str = "job";

/// The job's own `#SBATCH` resources and site lines.
#[derive(Clone, Debug, Default)]
pub struct Resources {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time`, in any format sbatch takes.
    pub time: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: Option<u32>,
    /// `--mem`, in any format sbatch takes.
    pub mem: Option<String>,
    /// `--gpus-per-task`.
    pub gpus_per_task: Option<u32>,
    /// Further sbatch options, one `#SBATCH` line each.
    pub extra: Vec<String>,
}

/// An LLM server started by every task on its own node.
#[derive(Clone, Debug)]
pub struct PerTaskLlm {
    /// The GGUF model, on a filesystem the nodes share.
    pub model: PathBuf,
    /// The llama-server binary; `scripts/llm-server.sh`'s default when unset.
    pub server: Option<PathBuf>,
    /// `scripts/llm-server.sh` of this checkout.
    pub script: PathBuf,
}

/// How the grid is handed to Slurm.
#[derive(Clone, Debug)]
pub struct SlurmJob {
    /// The skylane binary the tasks run (it must be reachable from every node).
    pub exe: PathBuf,
    /// Working directory of the tasks.
    pub workdir: PathBuf,
    /// Tasks running at once (`--array=...%P`).
    pub throttle: usize,
    /// Resources and site lines.
    pub resources: Resources,
    /// A per-task LLM server, if the cells start their own.
    pub llm: Option<PerTaskLlm>,
}

/// A cell to run with its task id, which is its index in the whole grid, so a cell keeps
/// its id across resubmissions.
pub type Task = (usize, Cell);

/// The cells still to run, each with its task id.
pub fn pending_tasks(grid: &Grid, out: &Path) -> anyhow::Result<Vec<Task>> {
    Ok(grid
        .cells()?
        .into_iter()
        .enumerate()
        .filter(|(_, cell)| !cell.dir(out).join(DONE).is_file())
        .collect())
}

/// Refuses an output directory under a node-local temporary directory: the tasks on
/// other nodes would write their cells where this machine never sees them.
pub fn check_shared(out: &Path) -> anyhow::Result<()> {
    let resolved = resolved_path(out);
    for local in ["/tmp", "/var/tmp", "/dev/shm"] {
        if resolved.starts_with(local) {
            bail!(
                "--out '{}' is under {local}, which is local to each node; the Slurm executor needs an output directory on a filesystem every node shares",
                out.display()
            );
        }
    }
    Ok(())
}

/// `path` made absolute with its longest existing prefix's symlinks resolved.
fn resolved_path(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut head = absolute.as_path();
    loop {
        if let Ok(real) = head.canonicalize() {
            return rest.iter().rev().fold(real, |acc, part| acc.join(part));
        }
        match (head.parent(), head.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                head = parent;
            }
            _ => return absolute,
        }
    }
}

/// Writes the job-array script for `tasks` to OUT/slurm/eval.sbatch; returns its path.
pub fn write_script(
    grid: &Grid,
    out: &Path,
    job: &SlurmJob,
    tasks: &[Task],
) -> anyhow::Result<PathBuf> {
    let dir = out.join(SLURM_DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create '{}'", dir.display()))?;
    let path = dir.join(SCRIPT);
    let text = script(grid, out, job, tasks)?;
    std::fs::write(&path, text).with_context(|| format!("cannot write '{}'", path.display()))?;
    Ok(path)
}

/// The whole job-array script.
pub fn script(grid: &Grid, out: &Path, job: &SlurmJob, tasks: &[Task]) -> anyhow::Result<String> {
    let mut text = header(grid, out, job, tasks)?;
    text.push_str(&body_start(grid, out, job)?);
    text.push_str(&cell_table(grid, tasks)?);
    text.push_str(MARKERS);
    if let Some(llm) = &job.llm {
        text.push_str(&llm_section(llm)?);
    }
    text.push_str(RUN);
    Ok(text)
}

/// The comment block and the `#SBATCH` lines.
fn header(grid: &Grid, out: &Path, job: &SlurmJob, tasks: &[Task]) -> anyhow::Result<String> {
    let total = grid.cells()?.len();
    let mut text = String::from("#!/bin/bash\n");
    let _ = writeln!(
        text,
        "# skylane evaluation grid as a Slurm job array: {} of its {total} cells still to run,\n\
         # one task each, at most {} at once. Written by `skylane eval --executor slurm`; rerun\n\
         # that command to submit only the cells that have no DONE marker yet.",
        tasks.len(),
        job.throttle
    );
    let lines = [
        "--job-name=skylane-eval".to_string(),
        format!("--array={}", array_spec(tasks, job.throttle)),
        format!(
            "--output={}",
            quote_path(&out.join(SLURM_DIR).join("%A_%a.log"))?
        ),
        format!("--chdir={}", quote_path(&job.workdir)?),
        "--export=ALL".into(),
    ];
    for line in lines.iter().chain(&resource_lines(&job.resources)) {
        let _ = writeln!(text, "#SBATCH {line}");
    }
    Ok(text)
}

/// The resource options that were given, and the site's extra lines.
fn resource_lines(resources: &Resources) -> Vec<String> {
    let mut lines = Vec::new();
    let mut option = |name: &str, value: Option<String>| {
        if let Some(value) = value {
            lines.push(format!("--{name}={value}"));
        }
    };
    option("partition", resources.partition.clone());
    option("time", resources.time.clone());
    option(
        "cpus-per-task",
        resources.cpus_per_task.map(|n| n.to_string()),
    );
    option("mem", resources.mem.clone());
    option(
        "gpus-per-task",
        resources.gpus_per_task.map(|n| n.to_string()),
    );
    lines.extend(resources.extra.iter().cloned());
    lines
}

/// `0-3,5,7-9%2`: the task ids as ranges, with the throttle.
fn array_spec(tasks: &[Task], throttle: usize) -> String {
    let mut ranges: Vec<(usize, usize)> = Vec::new();
    for &(id, _) in tasks {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == id => *end = id,
            _ => ranges.push((id, id)),
        }
    }
    let parts: Vec<String> = ranges
        .iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    format!("{}%{throttle}", parts.join(","))
}

/// The variables every task shares.
fn body_start(grid: &Grid, out: &Path, job: &SlurmJob) -> anyhow::Result<String> {
    let common: Vec<String> = grid
        .common_args()
        .iter()
        .map(quote)
        .collect::<anyhow::Result<_>>()?;
    Ok(format!(
        "set -euo pipefail\n\n\
         skylane={}\n\
         out={}\n\
         common=({})\n\n",
        quote_path(&job.exe)?,
        quote_path(out)?,
        common.join(" ")
    ))
}

/// The `case` that gives each task its cell: directory name and own run arguments.
fn cell_table(grid: &Grid, tasks: &[Task]) -> anyhow::Result<String> {
    let mut text = String::from(
        "# The cell of this task: its directory under $out/cells and its own run arguments.\n\
         case \"$SLURM_ARRAY_TASK_ID\" in\n",
    );
    for (id, cell) in tasks {
        let args: Vec<String> = grid
            .cell_args(cell)?
            .iter()
            .map(quote)
            .collect::<anyhow::Result<_>>()?;
        let name = cell.dir(Path::new("")).file_name().map(quote).transpose()?;
        let _ = writeln!(
            text,
            "    {id}) cell={}; args=({}) ;;",
            name.unwrap_or_default(),
            args.join(" ")
        );
    }
    text.push_str(
        "    *) echo \"task $SLURM_ARRAY_TASK_ID is not a cell of this grid\" >&2; exit 2 ;;\nesac\n\n",
    );
    Ok(text)
}

/// The markers, written by a trap whatever ends the task short of SIGKILL.
const MARKERS: &str = r#"dir="$out/cells/$cell"
log="$out/slurm/${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}.log"
mkdir -p "$dir"
rm -f "$dir/DONE" "$dir/FAILED"

# skylane eval knows what finished from these markers alone (no accounting database): DONE
# after a good run, FAILED with the exit code and this log otherwise. scancel and the time
# limit send SIGTERM first, so the trap runs for them too.
finish() {
    local code=$?
    if [[ -n "${llm_started:-}" ]]; then "$llm_server" stop || true; fi
    if ((code == 0)); then
        touch "$dir/DONE"
    else
        printf 'exit %d, log %s\n' "$code" "$log" > "$dir/FAILED"
    fi
}
trap finish EXIT
trap 'exit 143' TERM
trap 'exit 130' INT

"#;

/// The per-task LLM server: started on a free port of the node, stopped by `finish`.
fn llm_section(llm: &PerTaskLlm) -> anyhow::Result<String> {
    let server = match &llm.server {
        Some(server) => format!("export SKYLANE_LLAMA_SERVER={}\n", quote_path(server)?),
        None => String::new(),
    };
    Ok(format!(
        r#"# This task's own LLM server, on a free port of its node; finish() stops it whatever
# ends the task. The model is read from a filesystem every node shares.
llm_server={script}
export SKYLANE_LLM_MODEL_PATH={model}
{server}export SKYLANE_LLM_RUN_DIR="$out/slurm/llm-${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}"
export SKYLANE_LLM_THREADS="${{SLURM_CPUS_PER_TASK:-${{SKYLANE_LLM_THREADS:-2}}}}"
for attempt in 1 2 3 4 5; do
    # A port another process took first makes llm-server.sh refuse; try another.
    export SKYLANE_LLM_PORT=$((20000 + RANDOM % 30000))
    llm_started=1 # from here on finish() stops it, also if the task ends during start-up
    "$llm_server" start && break
    ((attempt < 5)) || exit 1
done
args+=(--llm-base-url "http://127.0.0.1:$SKYLANE_LLM_PORT/v1")

"#,
        script = quote_path(&llm.script)?,
        model = quote_path(&llm.model)?,
    ))
}

/// The cell's run, its output both in the cell's run.log and in the Slurm log.
const RUN: &str = r#"echo "cell $cell on $(hostname -s), task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
"$skylane" "${common[@]}" "${args[@]}" --out "$dir" 2>&1 | tee "$dir/run.log"
"#;

/// `arg` as one shell word: bare when it has only safe characters, else single-quoted.
fn quote(arg: impl AsRef<OsStr>) -> anyhow::Result<String> {
    let arg = arg.as_ref();
    let Some(text) = arg.to_str() else {
        bail!(
            "'{}' is not valid UTF-8 and cannot go into the Slurm script",
            arg.display()
        );
    };
    let safe = |c: char| c.is_ascii_alphanumeric() || "_-./:=,+@%".contains(c);
    if !text.is_empty() && text.chars().all(safe) {
        Ok(text.to_string())
    } else {
        Ok(format!("'{}'", text.replace('\'', r"'\''")))
    }
}

fn quote_path(path: &Path) -> anyhow::Result<String> {
    quote(path.as_os_str())
}

/// A job array handed to Slurm for the grid.
#[derive(Clone, Debug)]
pub struct Submitted {
    /// The job id.
    pub id: String,
    /// The cells it runs.
    pub tasks: Vec<Task>,
    /// Whether it is the grid's earlier job, still in the queue, rather than a new one.
    pub earlier: bool,
}

/// Submits the grid's missing cells as one job array, or takes the grid's job that is
/// still in the queue; `None` when every cell is done.
pub fn start(grid: &Grid, out: &Path, job: &SlurmJob) -> anyhow::Result<Option<Submitted>> {
    let tasks = pending_tasks(grid, out)?;
    if tasks.is_empty() {
        return Ok(None);
    }
    if let Some(id) = queued_job(out)? {
        return Ok(Some(Submitted {
            id,
            tasks,
            earlier: true,
        }));
    }
    let script = write_script(grid, out, job, &tasks)?;
    let id = submit(&script, out, grid.api_key.0.as_deref())?;
    Ok(Some(Submitted {
        id,
        tasks,
        earlier: false,
    }))
}

/// The id of the grid's last job, if it is still in the queue (a rerun while it runs
/// follows it instead of submitting the same cells twice).
fn queued_job(out: &Path) -> anyhow::Result<Option<String>> {
    let Ok(id) = std::fs::read_to_string(out.join(SLURM_DIR).join(JOB_FILE)) else {
        return Ok(None);
    };
    let id = id.trim().to_string();
    Ok(queue(&id)?.is_some().then_some(id))
}

/// Submits the script with sbatch (the API key, if any, in its environment only) and
/// records the job id; returns it.
fn submit(script: &Path, out: &Path, api_key: Option<&str>) -> anyhow::Result<String> {
    let mut command = Command::new("sbatch");
    command.arg("--parsable").arg(script);
    if let Some(key) = api_key {
        command.env(crate::session::API_KEY_VAR, key);
    }
    let output = command
        .output()
        .map_err(|err| missing_slurm("sbatch", err))?;
    if !output.status.success() {
        bail!(
            "sbatch refused '{}': {}",
            script.display(),
            first_line(&output.stderr)
        );
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!(
            "sbatch printed no job id for '{}': {stdout}",
            script.display()
        );
    }
    let file = out.join(SLURM_DIR).join(JOB_FILE);
    std::fs::write(&file, format!("{id}\n"))
        .with_context(|| format!("cannot write '{}'", file.display()))?;
    Ok(id)
}

fn missing_slurm(program: &str, err: std::io::Error) -> anyhow::Error {
    anyhow::anyhow!(
        "cannot run {program} ({err}): the Slurm executor needs Slurm's commands here (scripts/slurm-local.sh start brings up a local cluster)"
    )
}

fn first_line(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    text.lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim()
        .to_string()
}

/// What squeue shows of a job's tasks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Queue {
    /// Tasks running (or starting, or completing).
    pub running: usize,
    /// Tasks waiting.
    pub pending: usize,
}

/// The job's tasks in the queue, or `None` once it has left it.
fn queue(job: &str) -> anyhow::Result<Option<Queue>> {
    let output = Command::new("squeue")
        .args(["--noheader", "--array", "--jobs", job, "--format=%t"])
        .output()
        .map_err(|err| missing_slurm("squeue", err))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        // A job purged from slurmctld's memory is unknown, which means it is over.
        if stderr.contains("Invalid job id") {
            return Ok(None);
        }
        bail!(
            "squeue failed for job {job}: {}",
            first_line(&output.stderr)
        );
    }
    let mut state = Queue::default();
    for line in String::from_utf8_lossy(&output.stdout).lines() {
        match line.trim() {
            "" => {}
            "R" | "CG" | "CF" => state.running += 1,
            _ => state.pending += 1,
        }
    }
    Ok((state != Queue::default()).then_some(state))
}

/// Where the submitted cells stand.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Progress {
    /// Cells with a DONE marker.
    pub done: usize,
    /// Cells with a FAILED marker.
    pub failed: usize,
    /// The queue, while the job is in it.
    pub queue: Queue,
}

/// Polls the job until it leaves the queue (or squeue keeps failing for a minute),
/// reporting the markers and the queue on every poll.
pub fn follow(
    job: &str,
    out: &Path,
    tasks: &[Task],
    mut report: impl FnMut(&Progress),
) -> anyhow::Result<()> {
    let mut last_ok = Instant::now();
    loop {
        let queue = match queue(job) {
            Ok(queue) => {
                last_ok = Instant::now();
                queue
            }
            // slurmctld may be busy or restarting; only a long silence is an error.
            Err(err) if last_ok.elapsed() < Duration::from_secs(60) => {
                tracing::warn!("{err:#}");
                Some(Queue::default())
            }
            Err(err) => return Err(err),
        };
        report(&Progress {
            queue: queue.unwrap_or_default(),
            ..markers(out, tasks)
        });
        if queue.is_none() {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// Counts the DONE and FAILED markers of `tasks`.
fn markers(out: &Path, tasks: &[Task]) -> Progress {
    let mut progress = Progress::default();
    for (_, cell) in tasks {
        let dir = cell.dir(out);
        if dir.join(DONE).is_file() {
            progress.done += 1;
        } else if dir.join(FAILED).is_file() {
            progress.failed += 1;
        }
    }
    progress
}

/// After the job: an error naming every submitted cell that is not done, with its exit
/// code and Slurm log (or that it never finished), so no failure passes for a result.
pub fn check_finished(job: &str, out: &Path, tasks: &[Task]) -> anyhow::Result<()> {
    let unfinished: Vec<String> = tasks
        .iter()
        .filter(|(_, cell)| !cell.dir(out).join(DONE).is_file())
        .map(|(id, cell)| unfinished_cell(job, out, *id, cell))
        .collect();
    if unfinished.is_empty() {
        return Ok(());
    }
    bail!(
        "{} of {} submitted cells did not finish: {}; every finished cell is kept, and a rerun of the same command submits only the missing ones",
        unfinished.len(),
        tasks.len(),
        unfinished.join("; ")
    )
}

/// One unfinished cell: its FAILED marker and last log line, or its expected log.
fn unfinished_cell(job: &str, out: &Path, id: usize, cell: &Cell) -> String {
    let dir = cell.dir(out);
    let name = dir.file_name().unwrap_or_default().display().to_string();
    match std::fs::read_to_string(dir.join(FAILED)) {
        Ok(marker) => match super::last_log_line(&dir) {
            last if last.is_empty() => format!("cell {name} failed ({})", marker.trim()),
            last => format!("cell {name} failed ({}): {last}", marker.trim()),
        },
        Err(_) => format!(
            "cell {name} ended without a marker (cancelled before it started, or killed with its node); log {}",
            out.join(SLURM_DIR)
                .join(format!("{job}_{id}.log"))
                .display()
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(seed: u64) -> Cell {
        Cell {
            policy: "rule".into(),
            uavs: 5,
            stations: 5,
            seed,
        }
    }

    #[test]
    fn array_spec_compresses_runs_of_ids() {
        let tasks: Vec<Task> = [0, 1, 2, 3, 5, 7, 8, 9]
            .into_iter()
            .map(|id| (id, cell(id as u64)))
            .collect();
        assert_eq!(array_spec(&tasks, 2), "0-3,5,7-9%2");
        assert_eq!(array_spec(&tasks[4..5], 1), "5%1");
    }

    #[test]
    fn quoting_keeps_one_word() {
        assert_eq!(quote("/a/b-c.toml").unwrap(), "/a/b-c.toml");
        assert_eq!(quote("a b").unwrap(), "'a b'");
        assert_eq!(quote("it's").unwrap(), r"'it'\''s'");
        assert_eq!(quote("").unwrap(), "''");
        assert_eq!(quote("$HOME").unwrap(), "'$HOME'");
    }

    #[test]
    fn node_local_directories_are_refused() {
        for bad in ["/tmp", "/tmp/grid", "/var/tmp/x/y", "/dev/shm/g"] {
            let err = check_shared(Path::new(bad)).unwrap_err().to_string();
            assert!(err.contains("every node shares"), "{bad}: {err}");
        }
        // Not the checkout itself: a clone under /tmp is a fine place to run the tests.
        for good in ["/shared/skylane/grid", "/home/user/runs/grid"] {
            check_shared(Path::new(good)).unwrap();
        }
    }
}
