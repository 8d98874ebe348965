//! Fixed-capacity replay buffer on flat `f32` storage with seeded uniform sampling.

use rand::{Rng, SeedableRng, rngs::StdRng};

/// One environment step, borrowed from the caller, as [`Agent::observe`](crate::Agent::observe)
/// and [`ReplayBuffer::push`] take it.
///
/// `terminated` and `truncated` are kept apart: a terminal transition (the episode really ended,
/// e.g. a collision) is not bootstrapped, a truncated one (a time limit) is, through `next_obs`.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a, A: ?Sized = [f32]> {
    /// Observation before the action.
    pub obs: &'a [f32],
    /// The action taken.
    pub action: &'a A,
    /// Reward received.
    pub reward: f32,
    /// Observation after the action (for a terminal step it is stored but not used).
    pub next_obs: &'a [f32],
    /// The episode ended in a terminal state: no bootstrap from `next_obs`.
    pub terminated: bool,
    /// The episode was cut off (time limit) without reaching a terminal state.
    pub truncated: bool,
}

/// A sampled mini-batch, row-major flat arrays reused between samples.
#[derive(Debug, Clone, Default)]
pub struct Batch {
    /// Rows sampled.
    pub size: usize,
    /// `[size, obs_dim]` observations.
    pub obs: Vec<f32>,
    /// `[size, act_dim]` actions in actor-output form (each in [-1, 1]).
    pub actions: Vec<f32>,
    /// `[size]` rewards.
    pub rewards: Vec<f32>,
    /// `[size, obs_dim]` next observations.
    pub next_obs: Vec<f32>,
    /// `[size]` 0 for terminal transitions, 1 otherwise (truncated ones included).
    pub not_done: Vec<f32>,
}

/// A ring buffer of transitions: once `capacity` is reached the oldest is overwritten.
///
/// ```
/// use pasac::{ReplayBuffer, Transition, replay::Batch};
/// let mut buf = ReplayBuffer::new(100, 2, 1, 7);
/// for i in 0..150 {
///     let o = [i as f32, 0.0];
///     buf.push(Transition { obs: &o, action: &[0.5][..], reward: 1.0, next_obs: &o,
///                           terminated: i % 10 == 9, truncated: false });
/// }
/// assert_eq!(buf.len(), 100);
/// let mut batch = Batch::default();
/// buf.sample_into(32, &mut batch);
/// assert_eq!(batch.obs.len(), 64);
/// assert!(batch.obs.iter().step_by(2).all(|&x| x >= 50.0));
/// ```
#[derive(Debug, Clone)]
pub struct ReplayBuffer {
    capacity: usize,
    obs_dim: usize,
    act_dim: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    len: usize,
    next: usize,
    rng: StdRng,
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` transitions with the given widths; `seed` seeds sampling.
    ///
    /// # Panics
    /// If `capacity`, `obs_dim` or `act_dim` is zero.
    pub fn new(capacity: usize, obs_dim: usize, act_dim: usize, seed: u64) -> Self {
        assert!(
            capacity > 0 && obs_dim > 0 && act_dim > 0,
            "zero-sized replay buffer"
        );
        Self {
            capacity,
            obs_dim,
            act_dim,
            obs: vec![0.0; capacity * obs_dim],
            next_obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * act_dim],
            rewards: vec![0.0; capacity],
            terminated: vec![false; capacity],
            truncated: vec![false; capacity],
            len: 0,
            next: 0,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// Transitions stored (at most the capacity).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Maximum number of transitions kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width (actor-output form).
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Stores one transition whose action is already in actor-output form, overwriting the
    /// oldest when full.
    ///
    /// # Panics
    /// If a slice has the wrong length.
    pub fn push(&mut self, t: Transition<'_, [f32]>) {
        assert_eq!(t.obs.len(), self.obs_dim, "obs length");
        assert_eq!(t.next_obs.len(), self.obs_dim, "next_obs length");
        assert_eq!(t.action.len(), self.act_dim, "action length");
        let i = self.next;
        let (o, a) = (self.obs_dim, self.act_dim);
        self.obs[i * o..(i + 1) * o].copy_from_slice(t.obs);
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(t.next_obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(t.action);
        self.rewards[i] = t.reward;
        self.terminated[i] = t.terminated;
        self.truncated[i] = t.truncated;
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Whether stored transition `i` (0 = oldest) was terminal and whether it was truncated.
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn flags(&self, i: usize) -> (bool, bool) {
        assert!(i < self.len);
        let j = (self.next + self.capacity - self.len + i) % self.capacity;
        (self.terminated[j], self.truncated[j])
    }

    /// Samples `size` transitions uniformly with replacement into `batch` (its vectors are
    /// resized, and reused across calls).
    ///
    /// # Panics
    /// If the buffer is empty.
    pub fn sample_into(&mut self, size: usize, batch: &mut Batch) {
        assert!(self.len > 0, "sampling from an empty replay buffer");
        let (o, a) = (self.obs_dim, self.act_dim);
        batch.size = size;
        batch.obs.resize(size * o, 0.0);
        batch.next_obs.resize(size * o, 0.0);
        batch.actions.resize(size * a, 0.0);
        batch.rewards.resize(size, 0.0);
        batch.not_done.resize(size, 0.0);
        for r in 0..size {
            let i = self.rng.random_range(0..self.len);
            batch.obs[r * o..(r + 1) * o].copy_from_slice(&self.obs[i * o..(i + 1) * o]);
            batch.next_obs[r * o..(r + 1) * o].copy_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            batch.actions[r * a..(r + 1) * a].copy_from_slice(&self.actions[i * a..(i + 1) * a]);
            batch.rewards[r] = self.rewards[i];
            batch.not_done[r] = if self.terminated[i] { 0.0 } else { 1.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn push(buf: &mut ReplayBuffer, i: usize, terminated: bool, truncated: bool) {
        let o = [i as f32];
        buf.push(Transition {
            obs: &o,
            action: &[0.0][..],
            reward: i as f32,
            next_obs: &o,
            terminated,
            truncated,
        });
    }

    #[test]
    fn ring_overwrites_oldest_and_keeps_flags_apart() {
        let mut buf = ReplayBuffer::new(4, 1, 1, 0);
        for i in 0..6 {
            push(&mut buf, i, i == 4, i == 5);
        }
        assert_eq!(buf.len(), 4);
        assert_eq!(buf.flags(0), (false, false)); // transition 2
        assert_eq!(buf.flags(2), (true, false)); // transition 4: terminal
        assert_eq!(buf.flags(3), (false, true)); // transition 5: truncated
        let mut b = Batch::default();
        buf.sample_into(200, &mut b);
        for r in 0..200 {
            let i = b.obs[r] as usize;
            assert!((2..6).contains(&i));
            assert_eq!(b.rewards[r], i as f32);
            // only the terminal transition stops the bootstrap
            assert_eq!(b.not_done[r], if i == 4 { 0.0 } else { 1.0 });
        }
    }

    #[test]
    fn sampling_is_seeded() {
        let mut a = ReplayBuffer::new(50, 1, 1, 9);
        let mut b = ReplayBuffer::new(50, 1, 1, 9);
        for i in 0..50 {
            push(&mut a, i, false, false);
            push(&mut b, i, false, false);
        }
        let (mut x, mut y) = (Batch::default(), Batch::default());
        a.sample_into(16, &mut x);
        b.sample_into(16, &mut y);
        assert_eq!(x.obs, y.obs);
    }
}
