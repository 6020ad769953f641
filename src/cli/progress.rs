//! Per-step progress of `skylane run`: an LLM episode takes minutes, so the bar moves with
//! every decision step, not only with every episode. It wraps the trace sink, which sees
//! each step end and each LLM decision, so the pipeline needs no hook of its own. On a
//! terminal it is an indicatif bar; otherwise (a log file, a Slurm job) it writes one line
//! to stderr at most every [`LOG_EVERY`].

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

use crate::sim::{EpisodeRow, HapsRow, StepRow, TraceSink};

/// How often the progress line is written when stderr is not a terminal.
const LOG_EVERY: Duration = Duration::from_secs(10);

/// Where the run stands, shown on the bar or in the log.
pub struct RunProgress {
    bar: Option<ProgressBar>,
    episodes: u64,
    steps_per_episode: u32,
    episode: u64,
    step: u32,
    decisions: u64,
    started: Instant,
    last_line: Instant,
}

impl RunProgress {
    /// Progress over `episodes` episodes of `steps_per_episode` decision steps each.
    pub fn new(episodes: u64, steps_per_episode: u32) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            ProgressBar::new(episodes * u64::from(steps_per_episode)).with_style(
                ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_msg}")
                    .expect("static template"),
            )
        });
        let now = Instant::now();
        Self {
            bar,
            episodes,
            steps_per_episode,
            episode: 0,
            step: 0,
            decisions: 0,
            started: now,
            last_line: now,
        }
    }

    /// The sink to give the runner: `inner` with this progress counting its rows.
    pub fn around<'a>(&'a mut self, inner: &'a mut dyn TraceSink) -> CountingSink<'a> {
        CountingSink {
            inner,
            progress: self,
        }
    }

    /// Notes the end of an episode and its reward.
    pub fn episode_done(&mut self, total_reward: f64) {
        self.episode += 1;
        if let Some(bar) = &self.bar {
            bar.set_position(self.episode * u64::from(self.steps_per_episode));
        }
        self.show(Some(total_reward));
        self.step = 0;
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    fn step_done(&mut self) {
        self.step += 1;
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
        self.show(None);
    }

    fn show(&mut self, reward: Option<f64>) {
        let line = self.line(reward);
        match &self.bar {
            Some(bar) => bar.set_message(line),
            None if reward.is_some() || self.last_line.elapsed() >= LOG_EVERY => {
                eprintln!("progress: {line}");
                self.last_line = Instant::now();
            }
            None => {}
        }
    }

    fn line(&self, reward: Option<f64>) -> String {
        let mut line = match reward {
            Some(_) => format!(
                "episode {}/{} done after {} of {} steps",
                self.episode, self.episodes, self.step, self.steps_per_episode
            ),
            None => format!(
                "episode {}/{} step {}/{}",
                self.episode + 1,
                self.episodes,
                self.step,
                self.steps_per_episode
            ),
        };
        if self.decisions > 0 {
            let rate = self.decisions as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            line.push_str(&format!(
                ", {} LLM decisions, {rate:.2} decisions/s",
                self.decisions
            ));
        }
        if let Some(reward) = reward {
            line.push_str(&format!(", reward {reward:.2}"));
        }
        line
    }
}

/// A trace sink that passes every row on and counts steps and decisions for the progress.
pub struct CountingSink<'a> {
    inner: &'a mut dyn TraceSink,
    progress: &'a mut RunProgress,
}

impl TraceSink for CountingSink<'_> {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.inner.step(row)
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.inner.haps(row)
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.progress.decisions += 1;
        self.inner.decision(episode, step, record)
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        self.inner.episode(row)
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        self.inner.end_step()?;
        self.progress.step_done();
        Ok(())
    }
}
