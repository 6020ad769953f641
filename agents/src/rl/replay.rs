//! Uniform experience replay: a ring buffer of (s, a, r, s', done) with a 2-vector reward,
//! and the actions the safety shield allowed in s' (all without a shield), so the target
//! maximises over those only.
//!
//! Both objectives (transport, telecom) are always stored, so the scalar DDQN (which
//! weights them), the telecom-only head and Envelope MOQ-learning share one format.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Reward components per transition: (transport, telecom).
pub(crate) const OBJECTIVES: usize = 2;

/// A successor mask that allows every action.
pub(crate) const ALL_ACTIONS: u32 = u32::MAX;

/// Fixed-capacity ring buffer, stored column-wise so a checkpoint is a few flat tensors.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Replay {
    pub capacity: usize,
    pub state_len: usize,
    pub states: Vec<f32>,
    pub next_states: Vec<f32>,
    pub actions: Vec<u32>,
    pub rewards: Vec<f32>,
    pub dones: Vec<u8>,
    /// Bit a set when action a was allowed in the successor state.
    pub next_masks: Vec<u32>,
    /// Slot the next push overwrites once the buffer is full.
    pub head: usize,
}

/// A sampled mini-batch, row-major.
pub(crate) struct Batch {
    pub states: Vec<f32>,
    pub next_states: Vec<f32>,
    pub actions: Vec<u32>,
    pub rewards: Vec<[f32; OBJECTIVES]>,
    pub dones: Vec<bool>,
    pub next_masks: Vec<u32>,
}

impl Replay {
    /// An empty buffer; memory grows with use up to `capacity` rows.
    pub fn new(capacity: usize, state_len: usize) -> Replay {
        Replay {
            capacity,
            state_len,
            states: Vec::new(),
            next_states: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            dones: Vec::new(),
            next_masks: Vec::new(),
            head: 0,
        }
    }

    /// Stored transitions.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Adds one transition, evicting the oldest when full. A terminal transition has no
    /// successor; zeros stand in for it (the target masks it out).
    pub fn push(
        &mut self,
        state: &[f32],
        action: u32,
        reward: [f32; OBJECTIVES],
        next: Option<(&[f32], u32)>,
    ) {
        let s = self.state_len;
        let next_mask = next.map_or(ALL_ACTIONS, |(_, mask)| mask);
        let next = next.map(|(state, _)| state);
        debug_assert_eq!(state.len(), s);
        let zeros;
        let next_state = match next {
            Some(n) => n,
            None => {
                zeros = vec![0.0; s];
                &zeros
            }
        };
        if self.len() < self.capacity {
            self.states.extend_from_slice(state);
            self.next_states.extend_from_slice(next_state);
            self.actions.push(action);
            self.rewards.extend_from_slice(&reward);
            self.dones.push(u8::from(next.is_none()));
            self.next_masks.push(next_mask);
            self.head = self.len() % self.capacity;
        } else {
            let i = self.head;
            self.states[i * s..(i + 1) * s].copy_from_slice(state);
            self.next_states[i * s..(i + 1) * s].copy_from_slice(next_state);
            self.actions[i] = action;
            self.rewards[i * OBJECTIVES..(i + 1) * OBJECTIVES].copy_from_slice(&reward);
            self.dones[i] = u8::from(next.is_none());
            self.next_masks[i] = next_mask;
            self.head = (i + 1) % self.capacity;
        }
    }

    /// `batch` transitions drawn uniformly with replacement.
    pub fn sample(&self, rng: &mut ChaCha8Rng, batch: usize) -> Batch {
        let indices: Vec<usize> = (0..batch)
            .map(|_| rng.random_range(0..self.len()))
            .collect();
        self.gather(&indices)
    }

    /// The transitions at storage `indices`, in that order.
    pub fn gather(&self, indices: &[usize]) -> Batch {
        let s = self.state_len;
        let mut out = Batch {
            states: Vec::with_capacity(indices.len() * s),
            next_states: Vec::with_capacity(indices.len() * s),
            actions: Vec::with_capacity(indices.len()),
            rewards: Vec::with_capacity(indices.len()),
            dones: Vec::with_capacity(indices.len()),
            next_masks: Vec::with_capacity(indices.len()),
        };
        for &i in indices {
            out.states
                .extend_from_slice(&self.states[i * s..(i + 1) * s]);
            out.next_states
                .extend_from_slice(&self.next_states[i * s..(i + 1) * s]);
            out.actions.push(self.actions[i]);
            out.rewards.push([
                self.rewards[i * OBJECTIVES],
                self.rewards[i * OBJECTIVES + 1],
            ]);
            out.dones.push(self.dones[i] != 0);
            out.next_masks.push(self.next_masks[i]);
        }
        out
    }

    /// The same transitions in another capacity, keeping the newest ones. Used when a
    /// checkpoint is loaded into a policy configured with a different buffer size.
    pub fn resized(&self, capacity: usize) -> Replay {
        let mut out = Replay::new(capacity, self.state_len);
        let n = self.len();
        // Oldest first: a full ring starts at `head`, a filling one at 0.
        let start = if n == self.capacity { self.head } else { 0 };
        let s = self.state_len;
        for k in n.saturating_sub(capacity)..n {
            let i = (start + k) % n;
            let next = &self.next_states[i * s..(i + 1) * s];
            let done = self.dones[i] != 0;
            out.push(
                &self.states[i * s..(i + 1) * s],
                self.actions[i],
                [
                    self.rewards[i * OBJECTIVES],
                    self.rewards[i * OBJECTIVES + 1],
                ],
                (!done).then_some((next, self.next_masks[i])),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filled(capacity: usize, pushes: u32) -> Replay {
        let mut r = Replay::new(capacity, 1);
        for a in 0..pushes {
            r.push(
                &[a as f32],
                a,
                [a as f32, 0.0],
                Some((&[a as f32 + 1.0], ALL_ACTIONS)),
            );
        }
        r
    }

    #[test]
    fn ring_overwrites_oldest() {
        let r = filled(3, 5);
        assert_eq!(r.len(), 3);
        // Pushes 0..5 into 3 slots: slots hold 3, 4, 2 and the next write goes to slot 2.
        assert_eq!(r.actions, vec![3, 4, 2]);
        assert_eq!(r.head, 2);
    }

    #[test]
    fn resize_keeps_newest_in_order() {
        let r = filled(4, 6).resized(3);
        assert_eq!(r.actions, vec![3, 4, 5]);
        let r = filled(4, 2).resized(8);
        assert_eq!(r.actions, vec![0, 1]);
    }

    #[test]
    fn terminal_has_zero_successor() {
        let mut r = Replay::new(2, 2);
        r.push(&[1.0, 2.0], 0, [1.0, 1.0], None);
        assert_eq!(r.next_states, vec![0.0, 0.0]);
        assert_eq!(r.dones, vec![1]);
    }
}
