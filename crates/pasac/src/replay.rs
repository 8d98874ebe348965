//! Fixed-capacity replay buffer on flat `f32` storage with seeded uniform sampling.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;

use crate::error::{DataError, check_finite, check_len};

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
/// let mut buf = ReplayBuffer::new(100, 2, 1, 7)?;
/// for i in 0..150 {
///     let o = [i as f32, 0.0];
///     buf.push(Transition { obs: &o, action: &[0.5][..], reward: 1.0, next_obs: &o,
///                           terminated: i % 10 == 9, truncated: false })?;
/// }
/// assert_eq!(buf.len(), 100);
/// let mut batch = Batch::default();
/// buf.sample_into(32, &mut batch)?;
/// assert_eq!(batch.obs.len(), 64);
/// assert!(batch.obs.iter().step_by(2).all(|&x| x >= 50.0));
/// # Ok::<(), pasac::DataError>(())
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
    /// Per transition, the factor on `gamma * V(next_obs)` besides termination: 1 for a
    /// one-step transition, `gamma^(n-1)` for an n-step one ([`ReplayBuffer::push_n_step`]).
    bootstrap: Vec<f32>,
    len: usize,
    next: usize,
    rng: ChaCha12Rng,
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` transitions with the given widths; `seed` seeds sampling.
    ///
    /// # Errors
    /// [`DataError::ZeroSizedBuffer`] if `capacity`, `obs_dim` or `act_dim` is zero,
    /// [`DataError::BufferTooLarge`] if the storage overflows `usize` or cannot be allocated.
    pub fn new(
        capacity: usize,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
    ) -> Result<Self, DataError> {
        if capacity == 0 || obs_dim == 0 || act_dim == 0 {
            return Err(DataError::ZeroSizedBuffer {
                capacity,
                obs_dim,
                act_dim,
            });
        }
        for width in [obs_dim, act_dim] {
            let bytes = capacity
                .checked_mul(width)
                .and_then(|n| n.checked_mul(std::mem::size_of::<f32>()));
            if bytes.is_none_or(|b| b > isize::MAX as usize) {
                return Err(DataError::BufferTooLarge { capacity, width });
            }
        }
        // Storage grows with the transitions pushed, up to the capacity: an agent loaded for
        // inference, or a run shorter than its buffer, never holds memory it does not fill.
        Ok(Self {
            capacity,
            obs_dim,
            act_dim,
            obs: Vec::new(),
            next_obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            terminated: Vec::new(),
            truncated: Vec::new(),
            bootstrap: Vec::new(),
            len: 0,
            next: 0,
            rng: ChaCha12Rng::seed_from_u64(seed),
        })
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
    /// # Errors
    /// [`DataError`] if a slice has the wrong length or a value is not finite; nothing is
    /// stored then.
    pub fn push(&mut self, t: Transition<'_, [f32]>) -> Result<(), DataError> {
        self.push_n_step(t, 1.0)
    }

    /// [`push`](Self::push) for a transition that spans several steps: `t.reward` is their
    /// discounted sum and `next_obs` the observation after the last, whose value enters the
    /// target with the extra factor `bootstrap` (`gamma^(n-1)` after `n` steps; sampled batches
    /// carry it in [`Batch::not_done`]).
    ///
    /// # Errors
    /// As [`push`](Self::push), and for a `bootstrap` outside [0, 1].
    pub fn push_n_step(
        &mut self,
        t: Transition<'_, [f32]>,
        bootstrap: f32,
    ) -> Result<(), DataError> {
        if !(0.0..=1.0).contains(&bootstrap) {
            return Err(DataError::NonFinite {
                what: "bootstrap factor (must be in [0, 1])",
                index: 0,
                value: bootstrap,
            });
        }
        check_len("observation", self.obs_dim, t.obs.len())?;
        check_len("next observation", self.obs_dim, t.next_obs.len())?;
        check_len("action", self.act_dim, t.action.len())?;
        check_finite("observation", t.obs)?;
        check_finite("next observation", t.next_obs)?;
        check_finite("action", t.action)?;
        check_finite("reward", &[t.reward])?;
        let i = self.next;
        let (o, a, cap) = (self.obs_dim, self.act_dim, self.capacity);
        if i == self.rewards.len() {
            // Still filling: append.
            grow(&mut self.obs, t.obs, cap * o);
            grow(&mut self.next_obs, t.next_obs, cap * o);
            grow(&mut self.actions, t.action, cap * a);
            grow(&mut self.rewards, &[t.reward], cap);
            grow(&mut self.terminated, &[t.terminated], cap);
            grow(&mut self.truncated, &[t.truncated], cap);
            grow(&mut self.bootstrap, &[bootstrap], cap);
        } else {
            self.obs[i * o..(i + 1) * o].copy_from_slice(t.obs);
            self.next_obs[i * o..(i + 1) * o].copy_from_slice(t.next_obs);
            self.actions[i * a..(i + 1) * a].copy_from_slice(t.action);
            self.rewards[i] = t.reward;
            self.terminated[i] = t.terminated;
            self.truncated[i] = t.truncated;
            self.bootstrap[i] = bootstrap;
        }
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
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

    /// Stored transition `i`'s reward (0 = oldest) and the factor its bootstrap carries
    /// besides `gamma` (1 for one-step transitions; see [`push_n_step`](Self::push_n_step)).
    ///
    /// # Panics
    /// If `i >= len()`.
    pub fn reward_and_bootstrap(&self, i: usize) -> (f32, f32) {
        assert!(i < self.len);
        let j = (self.next + self.capacity - self.len + i) % self.capacity;
        (self.rewards[j], self.bootstrap[j])
    }

    /// Samples `size` transitions uniformly with replacement into `batch` (its vectors are
    /// resized, and reused across calls).
    ///
    /// # Errors
    /// [`DataError::EmptyBuffer`] if nothing is stored yet.
    pub fn sample_into(&mut self, size: usize, batch: &mut Batch) -> Result<(), DataError> {
        if self.len == 0 {
            return Err(DataError::EmptyBuffer);
        }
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
            batch.not_done[r] = if self.terminated[i] {
                0.0
            } else {
                self.bootstrap[i]
            };
        }
        Ok(())
    }
}

/// Appends `values` to `v`, growing its allocation by doubling but never past `full` values.
fn grow<T: Copy>(v: &mut Vec<T>, values: &[T], full: usize) {
    if v.len() + values.len() > v.capacity() {
        let want = v.capacity().max(1024 * values.len());
        v.reserve_exact(want.min(full - v.len()));
    }
    v.extend_from_slice(values);
}

/// A replay buffer's shape, cursor and sampling stream: what a training state stores beside its
/// contents ([`crate::state`]).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(crate) struct ReplayShape {
    pub(crate) capacity: usize,
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    pub(crate) len: usize,
    pub(crate) next: usize,
    pub(crate) rng: ChaCha12Rng,
}

impl ReplayBuffer {
    pub(crate) fn shape(&self) -> ReplayShape {
        ReplayShape {
            capacity: self.capacity,
            obs_dim: self.obs_dim,
            act_dim: self.act_dim,
            len: self.len,
            next: self.next,
            rng: self.rng.clone(),
        }
    }

    /// Bytes [`write_contents`](Self::write_contents) appends.
    pub(crate) fn contents_len(&self) -> usize {
        let n = self.rewards.len();
        4 * (2 * self.obs.len() + self.actions.len() + 2 * n) + 2 * n
    }

    /// Appends the stored transitions: observations, next observations, actions, rewards and
    /// bootstrap factors as little-endian `f32`, then the terminal and truncation flags as bytes.
    pub(crate) fn write_contents(&self, out: &mut Vec<u8>) {
        for v in [
            &self.obs,
            &self.next_obs,
            &self.actions,
            &self.rewards,
            &self.bootstrap,
        ] {
            out.extend(v.iter().flat_map(|x| x.to_le_bytes()));
        }
        out.extend(self.terminated.iter().map(|&b| u8::from(b)));
        out.extend(self.truncated.iter().map(|&b| u8::from(b)));
    }

    /// The buffer [`shape`](Self::shape) and [`write_contents`](Self::write_contents) describe.
    pub(crate) fn from_contents(
        shape: ReplayShape,
        bytes: &[u8],
    ) -> Result<Self, crate::error::CheckpointError> {
        let bad =
            |what: String| crate::error::CheckpointError::Corrupt(format!("replay buffer: {what}"));
        let mut buf = Self::new(shape.capacity, shape.obs_dim, shape.act_dim, 0)
            .map_err(|e| bad(e.to_string()))?;
        let (o, a) = (shape.obs_dim, shape.act_dim);
        // Storage holds min(pushed, capacity) transitions; `len` counts the same.
        let n = shape.len;
        if n > shape.capacity
            || shape.next >= shape.capacity
            || (n < shape.capacity && shape.next != n)
        {
            return Err(bad(format!(
                "cursor {} and length {n} do not fit a capacity of {}",
                shape.next, shape.capacity
            )));
        }
        let want = n
            .checked_mul(8 * o + 4 * a + 10)
            .ok_or_else(|| bad("length overflows".into()))?;
        if bytes.len() != want {
            return Err(bad(format!(
                "{} bytes for {n} transitions that need {want}",
                bytes.len()
            )));
        }
        let mut at = 0;
        let mut floats = |count: usize| -> Vec<f32> {
            let v = bytes[at..at + 4 * count]
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            at += 4 * count;
            v
        };
        buf.obs = floats(n * o);
        buf.next_obs = floats(n * o);
        buf.actions = floats(n * a);
        buf.rewards = floats(n);
        buf.bootstrap = floats(n);
        let flags = &bytes[bytes.len() - 2 * n..];
        buf.terminated = flags[..n].iter().map(|&b| b != 0).collect();
        buf.truncated = flags[n..].iter().map(|&b| b != 0).collect();
        buf.len = n;
        buf.next = shape.next;
        buf.rng = shape.rng;
        Ok(buf)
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
        })
        .unwrap();
    }

    #[test]
    fn ring_overwrites_oldest_and_keeps_flags_apart() {
        let mut buf = ReplayBuffer::new(4, 1, 1, 0).unwrap();
        for i in 0..6 {
            push(&mut buf, i, i == 4, i == 5);
        }
        assert_eq!(buf.len(), 4);
        assert_eq!(buf.flags(0), (false, false)); // transition 2
        assert_eq!(buf.flags(2), (true, false)); // transition 4: terminal
        assert_eq!(buf.flags(3), (false, true)); // transition 5: truncated
        let mut b = Batch::default();
        buf.sample_into(200, &mut b).unwrap();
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
        let mut a = ReplayBuffer::new(50, 1, 1, 9).unwrap();
        let mut b = ReplayBuffer::new(50, 1, 1, 9).unwrap();
        for i in 0..50 {
            push(&mut a, i, false, false);
            push(&mut b, i, false, false);
        }
        let (mut x, mut y) = (Batch::default(), Batch::default());
        a.sample_into(16, &mut x).unwrap();
        b.sample_into(16, &mut y).unwrap();
        assert_eq!(x.obs, y.obs);
    }

    #[test]
    fn rejects_bad_transitions_and_stores_nothing() {
        let mut buf = ReplayBuffer::new(4, 2, 1, 0).unwrap();
        let t = |obs: &'static [f32], next: &'static [f32], action: &'static [f32], reward| {
            Transition {
                obs,
                action,
                reward,
                next_obs: next,
                terminated: false,
                truncated: false,
            }
        };
        assert_eq!(
            buf.push(t(&[0.0], &[0.0, 1.0], &[0.0], 1.0)),
            Err(DataError::Length {
                what: "observation",
                expected: 2,
                got: 1
            })
        );
        assert_eq!(
            buf.push(t(&[0.0, 1.0], &[0.0, 1.0], &[0.0, 0.0], 1.0)),
            Err(DataError::Length {
                what: "action",
                expected: 1,
                got: 2
            })
        );
        assert!(matches!(
            buf.push(t(&[0.0, 1.0], &[0.0, f32::INFINITY], &[0.0], 1.0)),
            Err(DataError::NonFinite {
                what: "next observation",
                index: 1,
                ..
            })
        ));
        assert!(matches!(
            buf.push(t(&[0.0, 1.0], &[0.0, 1.0], &[0.0], f32::NAN)),
            Err(DataError::NonFinite { what: "reward", .. })
        ));
        assert!(buf.is_empty());
        let mut b = Batch::default();
        assert_eq!(buf.sample_into(1, &mut b), Err(DataError::EmptyBuffer));
    }

    #[test]
    fn regression_impossible_sizes_are_errors_and_large_ones_allocate_lazily() {
        assert!(matches!(
            ReplayBuffer::new(0, 1, 1, 0),
            Err(DataError::ZeroSizedBuffer { .. })
        ));
        // capacity * obs_dim overflows usize: an error, where it was an unchecked product.
        assert!(matches!(
            ReplayBuffer::new(usize::MAX / 2, 3, 1, 0),
            Err(DataError::BufferTooLarge { width: 3, .. })
        ));
        // 2^40 transitions (4 TiB) would have aborted the process when allocated up front;
        // storage now follows what is pushed.
        let mut buf = ReplayBuffer::new(1 << 40, 1, 1, 0).unwrap();
        push(&mut buf, 1, false, false);
        assert_eq!(buf.len(), 1);
        assert!(buf.obs.capacity() <= 1024);
    }

    #[test]
    fn growth_stops_at_the_capacity() {
        let mut buf = ReplayBuffer::new(1500, 1, 1, 0).unwrap();
        for i in 0..4000 {
            push(&mut buf, i, false, false);
        }
        assert_eq!(buf.len(), 1500);
        assert_eq!(buf.obs.len(), 1500);
        assert_eq!(buf.obs.capacity(), 1500);
        assert_eq!(buf.flags(0), (false, false));
        let mut b = Batch::default();
        buf.sample_into(100, &mut b).unwrap();
        assert!(b.obs.iter().all(|&x| (2500.0..4000.0).contains(&x)));
    }
}
