//! The training loop: a learning policy's episodes over one session, its learning curve
//! (`train.csv`) and its checkpoints, resumable after a kill.

use std::path::{Path, PathBuf};

use agents::rl::Trainable;
use anyhow::Context;
use serde::Serialize;

use super::{Resolved, Session, SessionOptions};
use crate::sim::{EpisodeRow, EpisodeRunner, NullSink};

/// One training episode (`train.csv`): the learning curve.
#[derive(Clone, Debug, Serialize)]
pub struct TrainRow {
    /// Policy name.
    pub policy: String,
    /// Episode index, counting from the first episode the policy ever trained.
    pub episode: u64,
    /// Seed of the episode.
    pub seed: u64,
    /// Sum over steps of the mean over UAVs of r_tran + r_tele.
    pub total_reward: f64,
    /// Transport part of the total.
    pub transport_reward: f64,
    /// Telecom part of the total.
    pub telecom_reward: f64,
    /// Sum of r_meta over steps.
    pub meta_reward: f64,
    /// Decision steps run.
    pub steps: u32,
    /// Collision events.
    pub collisions: usize,
    /// collided UAVs / UAVs.
    pub collision_rate: f64,
    /// Whether any UAV collided.
    pub collision_episode: bool,
    /// Exploration rate after the episode.
    pub epsilon: f64,
    /// Gradient updates so far.
    pub updates: u64,
    /// Experiences collected so far: replay transitions, or memory entries for `llm-llm`.
    pub transitions: u64,
    /// Wall time of the episode, learning included (s).
    pub wall_s: f64,
}

/// How a training run goes: how far, on which seeds, where its curve and checkpoints go.
#[derive(Clone, Debug)]
pub struct TrainPlan {
    /// Episodes to train in total (a resumed run continues up to this count).
    pub episodes: u64,
    /// Cycle through this many seeds (episode e runs with seed + e mod N); 0 never repeats.
    pub seed_cycle: u64,
    /// The checkpoint directory.
    pub checkpoint: PathBuf,
    /// Save a checkpoint every this many episodes (and always after the last).
    pub checkpoint_every: u64,
    /// Output directory: train.csv plus the usual traces.
    pub out: PathBuf,
    /// Also write every raw LLM request and reply to OUT/llm.jsonl.
    pub llm_log: bool,
    /// Play the greedy policy every this many training episodes (0: never), for
    /// `greedy.csv`: the curve a convergence test reads, free of exploration.
    pub greedy_every: u64,
    /// Greedy episodes per evaluation, on the seeds `greedy_seed`, `greedy_seed` + 1, ...
    /// (the same held-out episodes every time).
    pub greedy_episodes: u64,
    /// Seed of the first greedy episode.
    pub greedy_seed: u64,
    /// Keep the policy of the best greedy evaluation so far here (`--keep-best`).
    pub keep_best: Option<PathBuf>,
}

impl TrainPlan {
    /// The seed of `episode`, cycling through `seed_cycle` seeds when set.
    pub fn seed(&self, base: u64, episode: u64) -> u64 {
        base + match self.seed_cycle {
            0 => episode,
            cycle => episode % cycle,
        }
    }
}

/// One trained episode, as a progress display shows it.
#[derive(Clone, Copy, Debug)]
pub struct EpisodeDone {
    /// Episode index.
    pub episode: u64,
    /// Its total reward.
    pub total_reward: f64,
    /// The exploration rate after it.
    pub epsilon: f64,
}

/// One greedy evaluation episode (`greedy.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct GreedyRow {
    /// Policy name.
    pub policy: String,
    /// Training episodes done when it was played.
    pub after_episodes: u64,
    /// Its index among the evaluation's episodes.
    pub greedy_episode: u64,
    /// Its seed.
    pub seed: u64,
    /// Sum over steps of the mean over UAVs of r_tran + r_tele.
    pub total_reward: f64,
    /// Transport part of the total.
    pub transport_reward: f64,
    /// Telecom part of the total.
    pub telecom_reward: f64,
    /// Decision steps run.
    pub steps: u32,
    /// Whether any UAV collided.
    pub collision_episode: bool,
}

/// The files a training run appends to: the curve, and the greedy curve when asked for.
struct Curves {
    train: csv::Writer<std::fs::File>,
    greedy: Option<csv::Writer<std::fs::File>>,
}

impl Curves {
    /// Opens `train.csv` (and `greedy.csv`), cut back to `first` episodes when resumed.
    fn open(plan: &TrainPlan, first: u64) -> anyhow::Result<Curves> {
        let resumed = first > 0;
        let train = plan.out.join("train.csv");
        let greedy = plan.out.join("greedy.csv");
        if resumed {
            truncate_curve(&train, "episode", first)?;
            // An evaluation after `first` episodes belongs to the checkpoint resumed.
            truncate_curve(&greedy, "after_episodes", first + 1)?;
        }
        Ok(Curves {
            train: crate::trace::open_csv(&train, resumed)?,
            greedy: match plan.greedy_every {
                0 => None,
                _ => Some(crate::trace::open_csv(&greedy, resumed)?),
            },
        })
    }
}

/// Trains episodes `first..plan.episodes`, appending to the traces and the curve of a
/// resumed run; `on_episode` hears of each episode once its row and checkpoint are
/// written.
pub fn train_from(
    plan: &TrainPlan,
    resolved: &Resolved,
    policy: &mut dyn Trainable,
    first: u64,
    on_episode: &mut dyn FnMut(EpisodeDone),
) -> anyhow::Result<()> {
    let options = SessionOptions {
        out: &plan.out,
        gui: false,
        append: first > 0,
        llm_log: plan.llm_log,
    };
    let mut session = Session::open(resolved, policy.name(), options)?;
    let mut curves = Curves::open(plan, first)?;
    let mut best = plan
        .keep_best
        .as_deref()
        .map(|dir| BestPolicy::resume(dir, first));
    for episode in first..plan.episodes {
        let seed = plan.seed(resolved.scenario.episode.seed, episode);
        let row = session.runner(resolved).run(&mut *policy, episode, seed)?;
        let point = curve_row(policy, episode, seed, &row);
        let epsilon = point.epsilon;
        curves.train.serialize(point)?;
        curves.train.flush()?;
        let done = episode + 1;
        if let Some(greedy) = curves.greedy.as_mut()
            && done.is_multiple_of(plan.greedy_every)
        {
            let reward = evaluate_greedily(plan, resolved, &mut session, policy, done, greedy)?;
            if let Some(best) = best.as_mut() {
                best.offer(&*policy, done, reward)?;
            }
        }
        if done.is_multiple_of(plan.checkpoint_every) || done == plan.episodes {
            policy.save_checkpoint(&plan.checkpoint).with_context(|| {
                format!("cannot save checkpoint '{}'", plan.checkpoint.display())
            })?;
        }
        on_episode(EpisodeDone {
            episode,
            total_reward: row.total_reward,
            epsilon,
        });
    }
    Ok(())
}

/// What `--keep-best` keeps: the learner as it was at the greedy evaluation with the
/// highest mean total reward so far, saved as a checkpoint in `dir`, and in `dir`'s
/// `best.json` when that was and what it scored. The last checkpoint of a run at 40 UAVs
/// may sit in one of the greedy curve's dips (results/state-room), as SB3's
/// `EvalCallback(best_model_save_path=...)` guards against.
struct BestPolicy {
    dir: PathBuf,
    reward: f64,
}

/// `best.json`: which evaluation the kept policy won.
#[derive(Serialize, serde::Deserialize)]
struct BestRecord {
    after_episodes: u64,
    mean_greedy_reward: f64,
}

impl BestPolicy {
    /// The best kept in `dir` by the run resumed after `first` episodes; one from past
    /// `first` (an evaluation the resumed run plays again) is forgotten.
    fn resume(dir: &Path, first: u64) -> BestPolicy {
        let record = std::fs::read_to_string(dir.join("best.json"))
            .ok()
            .and_then(|text| serde_json::from_str::<BestRecord>(&text).ok())
            .filter(|r| r.after_episodes <= first);
        BestPolicy {
            dir: dir.to_path_buf(),
            reward: record.map_or(f64::NEG_INFINITY, |r| r.mean_greedy_reward),
        }
    }

    /// Keeps `policy` if `reward`, its evaluation after `after_episodes`, beats the best.
    fn offer(
        &mut self,
        policy: &dyn Trainable,
        after_episodes: u64,
        reward: f64,
    ) -> anyhow::Result<()> {
        if reward <= self.reward {
            return Ok(());
        }
        policy
            .save_checkpoint(&self.dir)
            .with_context(|| format!("cannot keep the best policy in '{}'", self.dir.display()))?;
        let record = BestRecord {
            after_episodes,
            mean_greedy_reward: reward,
        };
        std::fs::write(
            self.dir.join("best.json"),
            serde_json::to_string_pretty(&record)?,
        )
        .with_context(|| format!("cannot write '{}'", self.dir.join("best.json").display()))?;
        self.reward = reward;
        Ok(())
    }
}

/// Plays the greedy policy on the plan's held-out seeds, writing nothing but its rows of
/// `greedy.csv`: no traces, no transitions, no draws from the learner's RNG, so the
/// training that goes on is the one that would have gone on without it. Returns the
/// evaluation's mean total reward.
fn evaluate_greedily(
    plan: &TrainPlan,
    resolved: &Resolved,
    session: &mut Session,
    policy: &mut dyn Trainable,
    after_episodes: u64,
    out: &mut csv::Writer<std::fs::File>,
) -> anyhow::Result<f64> {
    policy.set_training(false);
    let mut sum = 0.0;
    for k in 0..plan.greedy_episodes {
        let seed = plan.greedy_seed + k;
        let row = EpisodeRunner::new(
            &resolved.scenario,
            &resolved.traffic,
            &mut *session.sim,
            &mut session.radio,
            &mut NullSink,
        )
        .run(&mut *policy, k, seed)?;
        sum += row.total_reward;
        out.serialize(GreedyRow {
            policy: policy.name().to_string(),
            after_episodes,
            greedy_episode: k,
            seed,
            total_reward: row.total_reward,
            transport_reward: row.transport_reward,
            telecom_reward: row.telecom_reward,
            steps: row.steps,
            collision_episode: row.collision_episode,
        })?;
    }
    out.flush()?;
    policy.set_training(true);
    Ok(sum / plan.greedy_episodes.max(1) as f64)
}

/// The learning-curve row of one episode.
fn curve_row(policy: &dyn Trainable, episode: u64, seed: u64, row: &EpisodeRow) -> TrainRow {
    let stats = policy.stats();
    TrainRow {
        policy: policy.name().to_string(),
        episode,
        seed,
        total_reward: row.total_reward,
        transport_reward: row.transport_reward,
        telecom_reward: row.telecom_reward,
        meta_reward: row.meta_return,
        steps: row.steps,
        collisions: row.collisions,
        collision_rate: row.collision_rate,
        collision_episode: row.collision_episode,
        epsilon: stats.epsilon,
        updates: stats.updates,
        transitions: stats.transitions,
        wall_s: row.wall_s,
    }
}

/// Keeps the rows of a curve whose `column` is below `below`, so a resumed run continues
/// the curve exactly where its checkpoint left it.
fn truncate_curve(path: &Path, column: &str, below: u64) -> anyhow::Result<()> {
    if !path.is_file() {
        return Ok(());
    }
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("cannot read '{}'", path.display()))?;
    let header = reader.headers()?.clone();
    let at = header
        .iter()
        .position(|h| h == column)
        .with_context(|| format!("'{}' has no {column} column", path.display()))?;
    let mut kept = Vec::new();
    for record in reader.records() {
        // A row cut by a kill is dropped with everything after it.
        let Ok(record) = record else { break };
        match record[at].parse::<u64>() {
            Ok(value) if value < below => kept.push(record),
            _ => break,
        }
    }
    let mut writer = csv::Writer::from_path(path)?;
    writer.write_record(&header)?;
    for record in &kept {
        writer.write_record(record)?;
    }
    writer.flush()?;
    Ok(())
}
