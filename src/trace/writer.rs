//! A trace sink on a thread of its own: the control loop hands each step's rows over in
//! one message and goes on, while the writer thread formats and writes them on the
//! machine's other core. Formatting a 40-UAV step's rows took 0.07-0.085 ms of a
//! 1.0 ms decision step (docs/performance.md), the largest cost of the loop after SUMO
//! and its reads.
//!
//! What a run keeps is what the wrapped sink keeps, in the same order: the rows of a
//! step reach the files whole, an episode's row is durable when `episode` returns (the
//! loop waits for it, so a resumed run's count of episodes is never ahead of its rows),
//! and an error, a run that ends early included, first writes every row handed over. A
//! killed process loses the few steps still queued (at most [`QUEUED_STEPS`]), never half
//! a step.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, anyhow};

use crate::sim::TraceSink;
use crate::sim::rows::{EpisodeRow, HapsRow, StepRow};

/// Steps handed over but not yet written, at most; the loop waits beyond that, so a
/// writer slower than the loop bounds the memory and what a kill can lose.
pub const QUEUED_STEPS: usize = 4;

/// One row handed over, owned so that it can cross to the writer thread.
enum Row {
    Step(StepRow<'static>),
    Haps(HapsRow<'static>),
    Decision(u64, u32, agents::DecisionRecord),
}

/// What the writer thread is told.
enum Message {
    /// A finished step's rows.
    Step(Vec<Row>),
    /// The rows of a step that will not finish (the run stopped): written as the wrapped
    /// sink would have written them had it been dropped holding them.
    Unfinished(Vec<Row>),
    /// An episode's row; the writer answers once it is durable.
    Episode(Vec<Row>, Box<EpisodeRow>, SyncSender<anyhow::Result<()>>),
}

/// A [`TraceSink`] that writes through `S` on a thread of its own.
pub struct BackgroundWriter {
    pending: Vec<Row>,
    queue: Option<SyncSender<Message>>,
    worker: Option<JoinHandle<anyhow::Result<()>>>,
}

impl BackgroundWriter {
    /// Starts the writer thread, which owns `sink` from now on.
    pub fn spawn<S: TraceSink + Send + 'static>(sink: S) -> anyhow::Result<BackgroundWriter> {
        let (queue, inbox) = sync_channel(QUEUED_STEPS);
        let worker = std::thread::Builder::new()
            .name("skylane-traces".into())
            .spawn(move || write_all(sink, inbox))
            .context("cannot start the trace writer thread")?;
        Ok(BackgroundWriter {
            pending: Vec::new(),
            queue: Some(queue),
            worker: Some(worker),
        })
    }

    /// Hands `message` to the writer; if it has stopped, returns the error that stopped it.
    fn send(&mut self, message: Message) -> anyhow::Result<()> {
        let sent = match &self.queue {
            Some(queue) => queue.send(message).is_ok(),
            None => false,
        };
        if sent { Ok(()) } else { Err(self.failure()) }
    }

    /// Why the writer stopped before its queue closed.
    fn failure(&mut self) -> anyhow::Error {
        self.stop()
            .unwrap_or_else(|| anyhow!("the trace writer stopped after an earlier error"))
    }

    /// Closes the queue and waits for the writer; returns the error it stopped on, if any.
    fn stop(&mut self) -> Option<anyhow::Error> {
        self.queue = None;
        match self.worker.take()?.join() {
            Ok(written) => written.err(),
            Err(_) => Some(anyhow!("the trace writer thread panicked")),
        }
    }
}

impl TraceSink for BackgroundWriter {
    fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
        self.pending.push(Row::Step(row.to_owned_row()));
        Ok(())
    }

    fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
        self.pending.push(Row::Haps(row.to_owned_row()));
        Ok(())
    }

    fn decision(
        &mut self,
        episode: u64,
        step: u32,
        record: &agents::DecisionRecord,
    ) -> anyhow::Result<()> {
        self.pending
            .push(Row::Decision(episode, step, record.clone()));
        Ok(())
    }

    fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
        let (answer, answered) = sync_channel(1);
        let rows = std::mem::take(&mut self.pending);
        self.send(Message::Episode(rows, Box::new(row.clone()), answer))?;
        match answered.recv() {
            Ok(written) => written,
            Err(_) => Err(self.failure()),
        }
    }

    fn end_step(&mut self) -> anyhow::Result<()> {
        let rows = std::mem::take(&mut self.pending);
        self.send(Message::Step(rows))
    }
}

impl Drop for BackgroundWriter {
    /// Writes what was handed over (a run that stopped on an error keeps its rows) and
    /// reports an error no call was left to return.
    fn drop(&mut self) {
        let rows = std::mem::take(&mut self.pending);
        let sent = match rows.is_empty() {
            true => Ok(()),
            false => self.send(Message::Unfinished(rows)),
        };
        if let Some(err) = sent.err().or_else(|| self.stop()) {
            tracing::error!("{err:#}");
        }
    }
}

/// The writer thread: every message's rows through `sink`, in order, until the queue
/// closes or a write fails.
fn write_all<S: TraceSink>(mut sink: S, inbox: Receiver<Message>) -> anyhow::Result<()> {
    for message in inbox {
        match message {
            Message::Step(rows) => {
                write_rows(&mut sink, rows)?;
                sink.end_step()?;
            }
            Message::Unfinished(rows) => write_rows(&mut sink, rows)?,
            Message::Episode(rows, row, answer) => {
                let written = write_rows(&mut sink, rows).and_then(|()| sink.episode(&row));
                let failure = written.as_ref().err().map(|err| anyhow!("{err:#}"));
                let _ = answer.send(written);
                if let Some(err) = failure {
                    return Err(err);
                }
            }
        }
    }
    Ok(())
}

fn write_rows<S: TraceSink>(sink: &mut S, rows: Vec<Row>) -> anyhow::Result<()> {
    for row in rows {
        match row {
            Row::Step(row) => sink.step(&row)?,
            Row::Haps(row) => sink.haps(&row)?,
            Row::Decision(episode, step, record) => sink.decision(episode, step, &record)?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;
    use std::sync::{Arc, Mutex};

    use agents::{ActionMask, HapsCommand, TelecomAction, TransportAction};
    use channel::HandoverKind;

    use super::*;
    use crate::scenario::ShieldMode;
    use crate::sim::shield::Override;
    use crate::sim::stats::EpisodeStats;
    use crate::sim::swarm::Swarm;

    /// What the wrapped sink saw, in order, shared with the test.
    type Seen = Arc<Mutex<Vec<String>>>;

    /// A sink that notes every call and fails the step whose number is `fail_at`.
    struct Noting {
        seen: Seen,
        fail_at: Option<u32>,
    }

    impl TraceSink for Noting {
        fn step(&mut self, row: &StepRow<'_>) -> anyhow::Result<()> {
            if self.fail_at == Some(row.step) {
                anyhow::bail!("cannot write steps.csv: disk full");
            }
            self.note(format!("step {} {}", row.step, row.uav))
        }
        fn haps(&mut self, row: &HapsRow<'_>) -> anyhow::Result<()> {
            self.note(format!("haps {}", row.step))
        }
        fn decision(
            &mut self,
            _: u64,
            step: u32,
            _: &agents::DecisionRecord,
        ) -> anyhow::Result<()> {
            self.note(format!("decision {step}"))
        }
        fn episode(&mut self, row: &EpisodeRow) -> anyhow::Result<()> {
            self.note(format!("episode {}", row.episode))
        }
        fn end_step(&mut self) -> anyhow::Result<()> {
            self.note("end".into())
        }
    }

    impl Noting {
        fn note(&mut self, what: String) -> anyhow::Result<()> {
            self.seen.lock().unwrap().push(what);
            Ok(())
        }
    }

    fn writer(fail_at: Option<u32>) -> (BackgroundWriter, Seen) {
        let seen = Seen::default();
        let sink = Noting {
            seen: seen.clone(),
            fail_at,
        };
        (BackgroundWriter::spawn(sink).unwrap(), seen)
    }

    fn step_row(step: u32, uav: &str) -> StepRow<'_> {
        StepRow {
            episode: 0,
            step,
            sim_time: f64::from(step),
            uav: Cow::Borrowed(uav),
            x: 1.0,
            y: 2.0,
            z: 3.0,
            lane: 1,
            speed: 20.0,
            target_speed: 20.0,
            action: TransportAction::Idle,
            telecom: TelecomAction::T1,
            invalid: false,
            collided: false,
            serving: Some(4),
            serving_kind: None,
            sinr_db: 5.0,
            rate_mbps: 1.0,
            wr_mbps: 1.0,
            handover: HandoverKind::None,
            r_tran: 0.5,
            r_tele: 0.5,
            shield_mask: ActionMask::ALL,
            shield_chosen: TransportAction::Idle,
            shield_override: Override::None,
            shield_unavoidable: false,
        }
    }

    fn haps_row(step: u32) -> HapsRow<'static> {
        HapsRow {
            episode: 0,
            step,
            sim_time: f64::from(step),
            load_mbps: 1.0,
            capacity_mbps: 2.0,
            saturated: false,
            attached: 1,
            meta_action: Cow::Owned(HapsCommand::default()),
            enforced_handovers: 0,
            r_meta: 0.1,
        }
    }

    fn episode_row(episode: u64) -> EpisodeRow {
        EpisodeStats::new(episode, 1, "rule", ShieldMode::None, 0.0).finish(&Swarm::default(), 0.0)
    }

    /// Plays step `step` of two UAVs into `sink`.
    fn play_step(sink: &mut BackgroundWriter, step: u32) -> anyhow::Result<()> {
        sink.step(&step_row(step, "uav0"))?;
        sink.step(&step_row(step, "uav1"))?;
        sink.haps(&haps_row(step))?;
        sink.end_step()
    }

    #[test]
    fn rows_reach_the_sink_in_order_and_an_episode_is_written_when_it_returns() {
        let (mut sink, seen) = writer(None);
        for step in 0..3 {
            play_step(&mut sink, step).unwrap();
        }
        sink.episode(&episode_row(7)).unwrap();
        let seen = seen.lock().unwrap().clone();
        let mut expected = Vec::new();
        for step in 0..3 {
            expected.extend([
                format!("step {step} uav0"),
                format!("step {step} uav1"),
                format!("haps {step}"),
                "end".to_string(),
            ]);
        }
        expected.push("episode 7".into());
        assert_eq!(seen, expected, "all of it before episode() returned");
    }

    #[test]
    fn a_failed_write_is_returned_by_a_later_call_with_its_cause() {
        let (mut sink, _) = writer(Some(1));
        play_step(&mut sink, 0).unwrap();
        // The failing step's own hand-over cannot know yet; the episode's must.
        let _ = play_step(&mut sink, 1);
        let err = sink.episode(&episode_row(0)).unwrap_err();
        assert_eq!(format!("{err:#}"), "cannot write steps.csv: disk full");
        assert!(sink.end_step().is_err(), "a stopped writer stays stopped");
    }

    #[test]
    fn dropping_the_writer_writes_what_was_handed_over() {
        let (mut sink, seen) = writer(None);
        play_step(&mut sink, 0).unwrap();
        sink.step(&step_row(1, "uav0")).unwrap();
        drop(sink);
        let seen = seen.lock().unwrap().clone();
        assert_eq!(seen.len(), 5, "{seen:?}");
        assert_eq!(
            seen.last().unwrap(),
            "step 1 uav0",
            "an unfinished step's rows, unended"
        );
    }
}
