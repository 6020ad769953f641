//! Training for a policy that learns in context: `llm-llm` has no weights, its learning is
//! the growth of its experience memories, which it appends to as it goes. This wrapper
//! gives it what `skylane train` expects of a learner: an episode counter that a killed
//! run resumes from, kept beside the memories in the checkpoint directory.

use std::path::{Path, PathBuf};

use agents::rl::{RlError, TrainStats, Trainable};
use agents::{DecisionLog, HapsCommand, JointAction, Observation, Policy, StepFeedback};
use serde::{Deserialize, Serialize};

const PROGRESS: &str = "memory-progress.json";

/// What `memory-progress.json` records after each checkpointed episode.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Progress {
    policy: String,
    episodes: u64,
    decisions: u64,
    experiences: u64,
}

/// An in-context learner with a resumable episode counter; see the module docs.
pub struct MemoryLearner {
    inner: Box<dyn Policy>,
    progress: Progress,
    training: bool,
}

impl MemoryLearner {
    /// The UAV and meta memory files inside a checkpoint directory. They follow `--memory`'s
    /// naming, so `skylane run --memory DIR/memory.jsonl` reuses what training learned.
    pub fn memory_paths(dir: &Path) -> (PathBuf, PathBuf) {
        (dir.join("memory.jsonl"), dir.join("memory-meta.jsonl"))
    }

    /// Whether `dir` holds a memory learner's progress file.
    pub fn exists(dir: &Path) -> bool {
        dir.join(PROGRESS).is_file()
    }

    /// Wraps `inner`, resuming the counters saved in `dir` when there are any.
    pub fn open(inner: Box<dyn Policy>, dir: &Path) -> anyhow::Result<MemoryLearner> {
        let mut learner = MemoryLearner {
            progress: Progress {
                policy: inner.name().to_string(),
                ..Progress::default()
            },
            inner,
            training: true,
        };
        if Self::exists(dir) {
            learner.load_checkpoint(dir)?;
        }
        Ok(learner)
    }
}

impl Policy for MemoryLearner {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn begin_episode(&mut self, episode: u64, seed: u64) {
        self.inner.begin_episode(episode, seed);
    }

    fn decide(&mut self, observation: &Observation) -> anyhow::Result<Vec<JointAction>> {
        self.progress.decisions += 1;
        self.inner.decide(observation)
    }

    fn meta_decide(&mut self, observation: &Observation) -> anyhow::Result<HapsCommand> {
        self.inner.meta_decide(observation)
    }

    fn feedback(
        &mut self,
        observation: &Observation,
        feedback: &StepFeedback,
    ) -> anyhow::Result<()> {
        self.progress.experiences += observation.uavs.len() as u64;
        self.inner.feedback(observation, feedback)?;
        if feedback.done && self.training {
            self.progress.episodes += 1;
        }
        Ok(())
    }

    fn decision_log(&mut self) -> Option<&mut dyn DecisionLog> {
        self.inner.decision_log()
    }
}

impl Trainable for MemoryLearner {
    fn set_training(&mut self, training: bool) {
        self.training = training;
    }

    fn is_training(&self) -> bool {
        self.training
    }

    fn episodes_done(&self) -> u64 {
        self.progress.episodes
    }

    fn stats(&self) -> TrainStats {
        TrainStats {
            episodes: self.progress.episodes,
            decisions: self.progress.decisions,
            transitions: self.progress.experiences,
            ..TrainStats::default()
        }
    }

    /// The memories are already on disk (appended per step); this records the counter.
    fn save_checkpoint(&self, dir: &Path) -> Result<(), RlError> {
        let io = |source| RlError::Io {
            path: dir.join(PROGRESS),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let json = serde_json::to_vec_pretty(&self.progress)
            .map_err(|e| RlError::InvalidConfig(format!("progress does not serialise: {e}")))?;
        let temporary = dir.join(format!("{PROGRESS}.tmp"));
        std::fs::write(&temporary, json).map_err(io)?;
        std::fs::rename(&temporary, dir.join(PROGRESS)).map_err(io)
    }

    fn load_checkpoint(&mut self, dir: &Path) -> Result<(), RlError> {
        let path = dir.join(PROGRESS);
        let text = std::fs::read_to_string(&path).map_err(|source| RlError::Io {
            path: path.clone(),
            source,
        })?;
        let progress: Progress = serde_json::from_str(&text).map_err(|e| RlError::Corrupt {
            path: dir.to_path_buf(),
            reason: format!("{PROGRESS}: {e}"),
        })?;
        if progress.policy != self.inner.name() {
            return Err(RlError::Mismatch {
                path: dir.to_path_buf(),
                what: "policy",
                expected: self.inner.name().to_string(),
                found: progress.policy,
            });
        }
        self.progress = progress;
        Ok(())
    }
}
