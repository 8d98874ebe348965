//! The learner: [`Agent`], its act / observe / update cycle and [`UpdateStats`].

use burn::module::Param;
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha12Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::actor_heads::{CodedHeads, actor_dim};
use crate::adam::{Adam, AdamMode};
use crate::config::{CriticReduction, ParamHeads, PasacConfig};
use crate::critic_view::{ExecutedView, critic_action_dim};
use crate::error::{AgentError, DataError, check_finite, check_len};
use crate::nets::{
    LayerTensors, Mlp, NetworkSizes, Networks, ensemble_forward, mlp_forward, mlp_forward_normed,
};
use crate::replay::{Batch, ReplayBuffer, Transition};
use crate::space::{HybridAction, HybridActionSpace};

const LOG_SQRT_2PI: f32 = 0.918_938_5;
/// Added inside `log(1 - tanh(x)^2 + eps)`, as SB3 and CleanRL do.
const SQUASH_EPS: f32 = 1e-6;

/// What one gradient step measured, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UpdateStats {
    /// Gradient steps taken so far, this one included.
    pub update: u64,
    /// `0.5 * (MSE(Q1, y) + MSE(Q2, y))`, `y = r + gamma * (1 - terminal) * V_target(s')`.
    pub q_loss: f32,
    /// `0.5 * MSE(V(s), min(Q1, Q2)(s, a~pi) - alpha * log pi(a|s))` (the minimum over the
    /// first [`PasacConfig::value_critics`](crate::PasacConfig::value_critics) when set).
    pub v_loss: f32,
    /// `mean(alpha * log pi(a|s) - min(Q1, Q2)(s, a~pi))` (the reduction
    /// [`PasacConfig::actor_q`](crate::PasacConfig::actor_q) in place of the minimum), plus the
    /// temporal smoothness term when
    /// [`PasacConfig::temporal_smoothness`](crate::PasacConfig::temporal_smoothness) is set.
    pub actor_loss: f32,
    /// The temperature loss when alpha is learned.
    pub alpha_loss: Option<f32>,
    /// Entropy estimate `-mean(log pi(a|s))` of the squashed policy (in actor-output units,
    /// each dimension in [-1, 1]).
    pub entropy: f32,
    /// Mean of Q1 over the batch's stored actions.
    pub q1_mean: f32,
    /// Mean of Q2 over the batch's stored actions.
    pub q2_mean: f32,
    /// Mean of V over the batch's observations.
    pub v_mean: f32,
    /// The temperature used in this step (of the continuous parameters when
    /// [`PasacConfig::alpha_discrete`](crate::PasacConfig::alpha_discrete) is set).
    pub alpha: f32,
    /// The discrete weights' temperature used in this step (`alpha` without
    /// [`PasacConfig::alpha_discrete`](crate::PasacConfig::alpha_discrete)).
    pub alpha_discrete: f32,
    /// The continuous parameters' part of the entropy estimate, `-mean(log pi)` summed over them.
    pub entropy_continuous: f32,
    /// The discrete weights' part of the entropy estimate (`entropy` is the sum of the two).
    pub entropy_discrete: f32,
    /// Mean over the batch and the continuous parameters of the squashed sample's standard
    /// deviation to first order, `(1 - tanh(mean)^2) * std`, in actor-output units (half the
    /// bound's width is one unit).
    pub continuous_std: f32,
    /// Root mean square of the Bellman error `Q(s, a) - y` over the batch and every critic
    /// (`sqrt(q_loss)`).
    pub td_error_rms: f32,
    /// The factor [`LrSchedule::factor`](crate::LrSchedule::factor) put on the actor's learning
    /// rate in this step (1 under the default constant schedule).
    pub lr_factor: f32,
    /// The factor put on the Q and V networks' learning rate in this step: `lr_factor` unless
    /// [`PasacConfig::critic_lr_schedule`](crate::PasacConfig::critic_lr_schedule) is set.
    pub critic_lr_factor: f32,
}

/// The gradient of every trainable parameter tensor in one update, as
/// [`Agent::update_on_batch`] reports it: per network, one flat row-major vector per tensor in
/// layer order, weight then bias (the critic's tensors are the stacked `[critics, in, out]` and
/// `[critics, 1, out]`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UpdateGradients {
    /// The actor's.
    pub actor: Vec<Vec<f32>>,
    /// The Q ensemble's.
    pub critic: Vec<Vec<f32>>,
    /// The state-value network's.
    pub value: Vec<Vec<f32>>,
}

/// A tensor's values copied to the host (for [`UpdateGradients`]).
trait HostCopy {
    fn host_copy(&self) -> Vec<f32>;
}

impl<const D: usize> HostCopy for Tensor<D> {
    fn host_copy(&self) -> Vec<f32> {
        self.clone()
            .into_data()
            .try_into_vec::<f32>()
            .expect("f32 gradient")
    }
}

/// A hybrid-action SAC-v1 learner (PASAC): state-value network V with a Polyak target, twin
/// soft Q networks (or [`PasacConfig::critics`] of them; the minimum in the V target and the
/// actor loss), and a tanh-squashed Gaussian actor whose outputs are the continuous parameters
/// plus one weight per discrete action; the discrete action is the argmax of the weights.
///
/// One [`update`](Self::update) is the paper's Algorithm 1 gradient step: V, the Qs and the actor
/// all take their gradients from the same batch at the same parameters (one backward pass), then
/// Adam steps each with its learning rate and the target V moves by Polyak averaging.
///
/// All randomness (initial weights, warm-up and exploration noise, replay sampling, the
/// reparameterisation noise of updates) comes from the `seed` given to [`new`](Self::new)
/// through the agent's own generators, never from a backend's global one, so the same seed gives
/// the same run on a deterministic backend.
pub struct Agent {
    pub(crate) config: PasacConfig,
    pub(crate) space: HybridActionSpace,
    pub(crate) obs_dim: usize,
    pub(crate) act_dim: usize,
    /// Width of the action part of the critics' input (`act_dim` unless
    /// `CriticInput::ExecutedCode` narrows it).
    pub(crate) critic_act_dim: usize,
    pub(crate) seed: u64,
    pub(crate) device: Device,
    pub(crate) nets: Networks,
    pub(crate) adam_actor: Adam,
    pub(crate) adam_critic: Adam,
    pub(crate) adam_value: Adam,
    pub(crate) log_alpha: f32,
    pub(crate) alpha_moments: (f32, f32, u64),
    /// log of the discrete weights' temperature and its Adam moments, when they have their own.
    pub(crate) log_alpha_discrete: f32,
    pub(crate) alpha_discrete_moments: (f32, f32, u64),
    pub(crate) env_steps: u64,
    pub(crate) updates: u64,
    /// Host copies of the target V's tensors (host optimiser mode), for a fused Polyak loop.
    target_host: Vec<Vec<f32>>,
    pub(crate) buffer: ReplayBuffer,
    pub(crate) act_rng: ChaCha12Rng,
    pub(crate) update_rng: ChaCha12Rng,
    batch: Batch,
    unit: Vec<f32>,
    head: Vec<f32>,
    host_xq: Vec<f32>,
    host_eps: Vec<f32>,
    host_logp_const: Vec<f32>,
    /// Per row, the noise part of log pi over the continuous parameters and over the weights.
    host_logp_const_heads: Vec<f32>,
    /// Under `n_step > 1`: the episode's last steps not yet stored, `(obs, encoded action,
    /// reward)`, oldest first.
    pub(crate) pending: std::collections::VecDeque<(Vec<f32>, Vec<f32>, f32)>,
    /// The critic's view of actions under `CriticInput::Executed` / `ExecutedCode` (`None`:
    /// the raw output).
    executed_view: Option<ExecutedView>,
    /// The tied parameter outputs under `ParamHeads::Coded` (`None`: one output per parameter).
    coded_heads: Option<CodedHeads>,
}

fn lift2(layers: Vec<LayerTensors<2, 1>>) -> Vec<LayerTensors<2, 1>> {
    layers
        .into_iter()
        .map(|(w, b)| (w.autodiff().require_grad(), b.autodiff().require_grad()))
        .collect()
}

fn lift3(layers: Vec<LayerTensors<3, 3>>) -> Vec<LayerTensors<3, 3>> {
    layers
        .into_iter()
        .map(|(w, b)| (w.autodiff().require_grad(), b.autodiff().require_grad()))
        .collect()
}

impl Agent {
    /// A fresh agent for observations of `obs_dim` values and the given action space, computing
    /// on `device` (any enabled burn backend; its autodiff twin is used for updates).
    ///
    /// # Errors
    /// [`AgentError`] when the configuration or the action space does not validate, `obs_dim`
    /// is zero, or [`ParamHeads::Coded`] does not fit the space.
    pub fn new(
        config: PasacConfig,
        obs_dim: usize,
        action_space: HybridActionSpace,
        device: Device,
        seed: u64,
    ) -> Result<Self, AgentError> {
        config.validate()?;
        action_space.validate()?;
        if obs_dim == 0 {
            return Err(AgentError::ZeroObservationDim);
        }
        let act_dim = action_space.actor_output_dim();
        let device = device.inner();
        crate::perf::single_threaded_blas();
        let mode = match config.optimizer_on_host {
            Some(true) => AdamMode::Host,
            Some(false) => AdamMode::Device,
            None if is_cpu(&device) => AdamMode::Host,
            None => AdamMode::Device,
        };
        // Independent streams for initialisation, acting, replay sampling and update noise.
        let mut init_rng = ChaCha12Rng::seed_from_u64(seed ^ 0x5eed_0000_0000_0001);
        let critic_act_dim = critic_action_dim(config.critic_input, &action_space);
        let coded_heads = match config.param_heads {
            ParamHeads::PerAction => None,
            ParamHeads::Coded => Some(CodedHeads::new(&action_space, &device)?),
        };
        let nets = Networks::new(
            &NetworkSizes {
                obs_dim,
                actor_dim: actor_dim(config.param_heads, &action_space),
                critic_act_dim,
                hidden: &config.hidden,
                critics: config.critics,
                actor_average: config.actor_average_tau.is_some(),
            },
            &mut init_rng,
            &device,
        );
        let (b1, b2, eps) = (config.adam_beta1, config.adam_beta2, config.adam_eps);
        let sizes2 = |m: &Mlp| -> Vec<usize> {
            m.layers
                .iter()
                .flat_map(|l| {
                    [
                        l.weight.shape().num_elements(),
                        l.bias.shape().num_elements(),
                    ]
                })
                .collect()
        };
        let critic_sizes = nets
            .critic
            .layers
            .iter()
            .flat_map(|l| {
                [
                    l.weight.shape().num_elements(),
                    l.bias.shape().num_elements(),
                ]
            })
            .collect();
        let adam_actor = Adam::new(sizes2(&nets.actor), b1, b2, eps, mode);
        let adam_critic = Adam::new(critic_sizes, b1, b2, eps, mode);
        let adam_value = Adam::new(sizes2(&nets.value), b1, b2, eps, mode);
        Ok(Self {
            buffer: ReplayBuffer::new(
                config.buffer_size,
                obs_dim,
                act_dim,
                seed ^ 0x5eed_0000_0000_0003,
            )?,
            act_rng: ChaCha12Rng::seed_from_u64(seed ^ 0x5eed_0000_0000_0002),
            update_rng: ChaCha12Rng::seed_from_u64(seed ^ 0x5eed_0000_0000_0004),
            adam_actor,
            adam_critic,
            adam_value,
            log_alpha: config.alpha.max(f32::MIN_POSITIVE).ln(),
            alpha_moments: (0.0, 0.0, 0),
            log_alpha_discrete: config
                .alpha_discrete
                .unwrap_or(config.alpha)
                .max(f32::MIN_POSITIVE)
                .ln(),
            alpha_discrete_moments: (0.0, 0.0, 0),
            env_steps: 0,
            updates: 0,
            target_host: Vec::new(),
            batch: Batch::default(),
            unit: vec![0.0; act_dim],
            head: vec![0.0; 2 * act_dim],
            host_xq: Vec::new(),
            host_eps: Vec::new(),
            host_logp_const: Vec::new(),
            host_logp_const_heads: Vec::new(),
            pending: std::collections::VecDeque::new(),
            executed_view: ExecutedView::new(
                config.critic_input,
                &action_space,
                config.straight_through_temperature,
                &device,
            ),
            coded_heads,
            config,
            space: action_space,
            obs_dim,
            act_dim,
            critic_act_dim,
            seed,
            device,
            nets,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PasacConfig {
        &self.config
    }

    /// The action space.
    pub fn action_space(&self) -> &HybridActionSpace {
        &self.space
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// The (plain, non-autodiff) device the networks live on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The seed the agent was created with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Environment steps observed so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Gradient steps taken so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The current entropy temperature.
    pub fn alpha(&self) -> f32 {
        if self.config.learn_alpha {
            self.log_alpha.exp()
        } else {
            self.config.alpha
        }
    }

    /// The replay buffer.
    pub fn replay(&self) -> &ReplayBuffer {
        &self.buffer
    }

    /// The networks (actor, the Q ensemble, V, target V, and the averaged actor when configured).
    pub fn networks(&self) -> &Networks {
        &self.nets
    }

    /// Replaces all the networks, e.g. with weights from another implementation, and restarts
    /// the three optimisers (zero moments, step 0); counters, temperature and replay stay.
    ///
    /// # Errors
    /// [`DataError::Length`] when a tensor's shape differs from the agent's (nothing changes
    /// then), [`DataError::NonFinite`] when a weight is not finite.
    pub fn set_networks(&mut self, mut nets: Networks) -> Result<(), DataError> {
        let (want, got) = (self.nets.shapes(), nets.shapes());
        if want != got {
            let i = want.iter().zip(&got).position(|(a, b)| a != b);
            let (expected, given) = match i {
                Some(i) => (want[i].iter().product(), got[i].iter().product()),
                None => (want.len(), got.len()),
            };
            return Err(DataError::Length {
                what: "network parameter tensor",
                expected,
                got: given,
            });
        }
        if let Some(name) = nets.first_non_finite() {
            return Err(DataError::NonFinite {
                what: name,
                index: 0,
                value: f32::NAN,
            });
        }
        nets.renumber();
        self.nets = nets;
        self.adam_actor.reset();
        self.adam_critic.reset();
        self.adam_value.reset();
        self.target_host.clear();
        Ok(())
    }

    /// The discrete weights' temperature: [`alpha`](Self::alpha) unless
    /// [`PasacConfig::alpha_discrete`] gives them their own.
    pub fn alpha_discrete(&self) -> f32 {
        match self.config.alpha_discrete {
            None => self.alpha(),
            Some(_) if self.config.learn_alpha => self.log_alpha_discrete.exp(),
            Some(a) => a,
        }
    }

    fn target_entropy(&self) -> f32 {
        let own = if self.config.alpha_discrete.is_some() {
            self.space.num_continuous()
        } else {
            self.act_dim
        };
        self.config.target_entropy.unwrap_or(-(own as f32))
    }

    fn target_entropy_discrete(&self) -> f32 {
        self.config
            .target_entropy_discrete
            .unwrap_or(-(self.space.num_discrete() as f32))
    }

    /// Checks an observation's width and values.
    fn check_obs(&self, obs: &[f32]) -> Result<(), DataError> {
        check_len("observation", self.obs_dim, obs.len())?;
        check_finite("observation", obs)
    }

    /// Runs the actor on one observation; leaves `[mean | raw log std]` in `self.head`.
    /// The actor's head for `obs` into `self.head`; `greedy` reads the averaged actor when
    /// there is one.
    fn actor_head(&mut self, obs: &[f32], greedy: bool) -> Result<(), DataError> {
        self.check_obs(obs)?;
        let x = Tensor::<2>::from_data(
            TensorData::new(obs.to_vec(), [1, self.obs_dim]),
            &self.device,
        );
        let actor = match &self.nets.actor_average {
            Some(avg) if greedy => avg,
            _ => &self.nets.actor,
        };
        let out = actor.forward(x);
        let out = match &self.coded_heads {
            Some(h) => h.expand(out),
            None => out,
        }
        .into_data();
        let out = out.as_slice::<f32>().expect("f32 actor output");
        self.head.copy_from_slice(out);
        check_finite("actor output", &self.head)
    }

    /// Samples an action from the policy for `obs` (uniformly random during the warm-up, see
    /// [`PasacConfig::random_warmup`]).
    ///
    /// # Errors
    /// [`DataError`] if `obs` is not the observation width or holds a non-finite value, or
    /// the actor's output is not finite (diverged weights).
    pub fn act(&mut self, obs: &[f32]) -> Result<HybridAction, DataError> {
        let mut a = HybridAction::zeros(&self.space);
        self.act_into(obs, &mut a)?;
        Ok(a)
    }

    /// [`act`](Self::act) into an existing action, reusing its buffers.
    ///
    /// # Errors
    /// As [`act`](Self::act).
    pub fn act_into(&mut self, obs: &[f32], action: &mut HybridAction) -> Result<(), DataError> {
        if self.config.random_warmup && self.env_steps < self.config.learning_starts as u64 {
            self.check_obs(obs)?;
            for u in self.unit.iter_mut() {
                *u = self.act_rng.random_range(-1.0..=1.0);
            }
        } else {
            self.actor_head(obs, false)?;
            let d = self.act_dim;
            let (lo, hi) = (self.config.log_std_min, self.config.log_std_max);
            for i in 0..d {
                let log_std = lo + 0.5 * (hi - lo) * (self.head[d + i].tanh() + 1.0);
                let eps: f32 = self.act_rng.sample(StandardNormal);
                self.unit[i] = (self.head[i] + log_std.exp() * eps).tanh();
            }
        }
        self.space.decode_into(&self.unit, action)
    }

    /// The deterministic policy for `obs`: `tanh(mean)`, discrete action the argmax weight; the
    /// mean is the averaged actor's when
    /// [`actor_average_tau`](PasacConfig::actor_average_tau) is set.
    ///
    /// # Errors
    /// As [`act`](Self::act).
    pub fn act_deterministic(&mut self, obs: &[f32]) -> Result<HybridAction, DataError> {
        let mut a = HybridAction::zeros(&self.space);
        self.act_deterministic_into(obs, &mut a)?;
        Ok(a)
    }

    /// [`act_deterministic`](Self::act_deterministic) into an existing action.
    ///
    /// # Errors
    /// As [`act`](Self::act).
    pub fn act_deterministic_into(
        &mut self,
        obs: &[f32],
        action: &mut HybridAction,
    ) -> Result<(), DataError> {
        self.greedy_into(obs, action, true)
    }

    /// The actor's own deterministic action for `obs`, ignoring the averaged actor (the same as
    /// [`act_deterministic_into`](Self::act_deterministic_into) when there is none): what the
    /// greedy policy would be without the average, for paired comparisons on one training run.
    ///
    /// # Errors
    /// As [`act`](Self::act).
    pub fn act_deterministic_online_into(
        &mut self,
        obs: &[f32],
        action: &mut HybridAction,
    ) -> Result<(), DataError> {
        self.greedy_into(obs, action, false)
    }

    /// `tanh(mean)` decoded into `action`, from the averaged actor when `averaged` and there
    /// is one.
    fn greedy_into(
        &mut self,
        obs: &[f32],
        action: &mut HybridAction,
        averaged: bool,
    ) -> Result<(), DataError> {
        self.actor_head(obs, averaged)?;
        for i in 0..self.act_dim {
            self.unit[i] = self.head[i].tanh();
        }
        self.space.decode_into(&self.unit, action)
    }

    /// Every soft Q network's value of `action` in `obs`, into `out` (cleared first, then
    /// [`PasacConfig::critics`] values): the critics' view of the action as an update sees it
    /// once stored (encoded, then under [`PasacConfig::critic_input`] the executed view of its
    /// argmax weight). For diagnostics such as comparing the critics with the returns a policy
    /// actually gets; no gradient, no randomness.
    ///
    /// # Errors
    /// [`DataError`] if `obs` or `action` does not have the agent's dimensions or holds a
    /// non-finite value.
    pub fn q_values_into(
        &mut self,
        obs: &[f32],
        action: &HybridAction,
        out: &mut Vec<f32>,
    ) -> Result<(), DataError> {
        self.check_obs(obs)?;
        let mut unit = std::mem::take(&mut self.unit);
        let encoded = self.space.encode_into(action, &mut unit);
        if encoded.is_ok() {
            self.host_xq.clear();
            self.host_xq.extend_from_slice(obs);
            match &self.executed_view {
                Some(view) => view.apply_host(&unit, &mut self.host_xq),
                None => self.host_xq.extend_from_slice(&unit),
            }
        }
        self.unit = unit;
        encoded?;
        let width = self.host_xq.len();
        let x = Tensor::<2>::from_data(
            TensorData::new(self.host_xq.clone(), [1, width]),
            &self.device,
        );
        let q = self
            .nets
            .critic
            .forward(x, self.config.critic_layer_norm)
            .into_data();
        out.clear();
        out.extend_from_slice(q.as_slice::<f32>().expect("f32 critic output"));
        Ok(())
    }

    /// The state-value network's `V(obs)`.
    ///
    /// # Errors
    /// [`DataError`] if `obs` is not the observation width or holds a non-finite value.
    pub fn state_value(&mut self, obs: &[f32]) -> Result<f32, DataError> {
        self.check_obs(obs)?;
        let x = Tensor::<2>::from_data(
            TensorData::new(obs.to_vec(), [1, self.obs_dim]),
            &self.device,
        );
        let v = self
            .nets
            .value
            .forward_normed(x, self.config.critic_layer_norm)
            .into_data();
        Ok(v.as_slice::<f32>().expect("f32 value output")[0])
    }

    /// Stores one environment step in the replay buffer.
    ///
    /// # Errors
    /// [`DataError`] if a slice or the action has the wrong dimensions, or an observation, the
    /// reward or the action holds a non-finite value; nothing is stored then and the step is
    /// not counted.
    pub fn observe(&mut self, t: Transition<'_, HybridAction>) -> Result<(), DataError> {
        if self.config.n_step > 1 {
            return self.observe_n_step(t);
        }
        let mut unit = std::mem::take(&mut self.unit);
        let stored = self.space.encode_into(t.action, &mut unit).and_then(|()| {
            self.buffer.push(Transition {
                obs: t.obs,
                action: &unit[..],
                reward: t.reward,
                next_obs: t.next_obs,
                terminated: t.terminated,
                truncated: t.truncated,
            })
        });
        self.unit = unit;
        stored?;
        self.env_steps += 1;
        Ok(())
    }

    /// [`observe`](Self::observe) under `n_step > 1`: the step waits in `pending` until `n`
    /// steps (or the episode's end) follow it, then goes to the replay as an n-step return.
    fn observe_n_step(&mut self, t: Transition<'_, HybridAction>) -> Result<(), DataError> {
        let mut unit = vec![0.0; self.act_dim];
        self.space.encode_into(t.action, &mut unit)?;
        check_finite("observation", t.obs)?;
        check_finite("next observation", t.next_obs)?;
        check_finite("reward", &[t.reward])?;
        self.pending.push_back((t.obs.to_vec(), unit, t.reward));
        let (n, gamma) = (self.config.n_step, self.config.gamma);
        let ended = t.terminated || t.truncated;
        while self.pending.len() == n || (ended && !self.pending.is_empty()) {
            let k = self.pending.len();
            let ret = self
                .pending
                .iter()
                .rev()
                .fold(0.0f32, |acc, (_, _, r)| r + gamma * acc);
            let Some((obs, action, _)) = self.pending.pop_front() else {
                break;
            };
            self.buffer.push_n_step(
                Transition {
                    obs: &obs,
                    action: &action[..],
                    reward: ret,
                    next_obs: t.next_obs,
                    terminated: t.terminated,
                    truncated: t.truncated,
                },
                gamma.powi(k as i32 - 1),
            )?;
            if !ended {
                break;
            }
        }
        self.env_steps += 1;
        Ok(())
    }

    /// Whether [`update`](Self::update) would take a gradient step now: at least
    /// `learning_starts` steps observed and a full batch stored.
    pub fn ready(&self) -> bool {
        self.env_steps >= self.config.learning_starts as u64
            && self.buffer.len() >= self.config.batch_size
    }

    /// One gradient step on a uniformly sampled batch (see the type's documentation), or `None`
    /// before [`ready`](Self::ready).
    ///
    /// # Errors
    /// [`DataError::NonFiniteLoss`] when a loss or statistic of this step is not finite; the
    /// networks, optimisers and temperature are then left as they were before the step.
    pub fn update(&mut self) -> Result<Option<UpdateStats>, DataError> {
        if !self.ready() {
            return Ok(None);
        }
        let _flushed = self
            .config
            .flush_denormals
            .then(crate::perf::DenormalsFlushed::new);
        let bsz = self.config.batch_size;
        let mut batch = std::mem::take(&mut self.batch);
        let mut eps = std::mem::take(&mut self.host_eps);
        let out = self.buffer.sample_into(bsz, &mut batch).and_then(|()| {
            eps.clear();
            eps.extend((0..bsz * self.act_dim).map(|_| {
                let e: f32 = self.update_rng.sample(StandardNormal);
                e
            }));
            self.step(&batch, &eps, false)
        });
        self.batch = batch;
        self.host_eps = eps;
        out.map(|(stats, _)| Some(stats))
    }

    /// One gradient step on the given batch and reparameterisation noise (`eps`, row-major
    /// `[batch.size, actor_output_dim]` standard normals) instead of a sampled batch and drawn
    /// noise, reporting the gradient of every parameter tensor as well: for checking the
    /// arithmetic against another implementation (`tests/torch_reference.rs`) and for callers
    /// that keep their own replay. Counts as an update like any other.
    ///
    /// # Errors
    /// [`DataError`] when the batch or the noise has the wrong widths or non-finite values, and
    /// as [`update`](Self::update).
    pub fn update_on_batch(
        &mut self,
        batch: &Batch,
        eps: &[f32],
    ) -> Result<(UpdateStats, UpdateGradients), DataError> {
        let (n, o, d) = (batch.size, self.obs_dim, self.act_dim);
        if n == 0 {
            return Err(DataError::EmptyBuffer);
        }
        check_len("batch observations", n * o, batch.obs.len())?;
        check_len("batch next observations", n * o, batch.next_obs.len())?;
        check_len("batch actions", n * d, batch.actions.len())?;
        check_len("batch rewards", n, batch.rewards.len())?;
        check_len("batch not_done", n, batch.not_done.len())?;
        check_len("noise", n * d, eps.len())?;
        for (what, v) in [
            ("batch observations", &batch.obs),
            ("batch next observations", &batch.next_obs),
            ("batch actions", &batch.actions),
            ("batch rewards", &batch.rewards),
            ("batch not_done", &batch.not_done),
        ] {
            check_finite(what, v)?;
        }
        check_finite("noise", eps)?;
        let _flushed = self
            .config
            .flush_denormals
            .then(crate::perf::DenormalsFlushed::new);
        self.step(batch, eps, true)
            .map(|(stats, grads)| (stats, grads.unwrap_or_default()))
    }

    /// The gradient step of [`update`](Self::update) on `batch` with noise `eps`.
    fn step(
        &mut self,
        batch: &Batch,
        eps: &[f32],
        capture: bool,
    ) -> Result<(UpdateStats, Option<UpdateGradients>), DataError> {
        let bsz = batch.size;
        let (o, d) = (self.obs_dim, self.act_dim);
        let alpha = self.alpha();
        let alpha_d = self.alpha_discrete();
        let nc = self.space.num_continuous();
        let separate = self.config.alpha_discrete.is_some();

        // Host-side inputs: [obs | action] rows, and the part of log pi that does not depend on
        // the parameters: sum(-eps^2 / 2 - log sqrt(2 pi)).
        self.host_xq.clear();
        for r in 0..bsz {
            self.host_xq
                .extend_from_slice(&batch.obs[r * o..(r + 1) * o]);
            let action = &batch.actions[r * d..(r + 1) * d];
            match &self.executed_view {
                Some(view) => view.apply_host(action, &mut self.host_xq),
                None => self.host_xq.extend_from_slice(action),
            }
        }
        self.host_logp_const.clear();
        self.host_logp_const_heads.clear();
        for row in eps.chunks_exact(d) {
            let mut c = 0.0;
            for &e in row {
                c -= 0.5 * e * e + LOG_SQRT_2PI;
            }
            self.host_logp_const.push(c);
            let (mut cc, mut cd) = (0.0, 0.0);
            for (j, &e) in row.iter().enumerate() {
                let t = 0.5 * e * e + LOG_SQRT_2PI;
                if j < nc { cc -= t } else { cd -= t }
            }
            self.host_logp_const_heads.extend([cc, cd]);
        }
        let dev = &self.device;
        let t2 = |v: &[f32], cols: usize| {
            Tensor::<2>::from_data(TensorData::new(v.to_vec(), [bsz, cols]), dev)
        };
        let obs = t2(&batch.obs, o);
        let next_obs = t2(&batch.next_obs, o);
        let xq = t2(&self.host_xq, o + self.critic_act_dim);
        let rew = t2(&batch.rewards, 1);
        let not_done = t2(&batch.not_done, 1);
        let eps = t2(eps, d);
        let logp_const = t2(&self.host_logp_const, 1);
        let logp_const_heads = t2(&self.host_logp_const_heads, 2);

        // Bellman target y = r + gamma * (1 - terminal) * V_target(s'), no gradient.
        let smoothing = self.config.temporal_smoothness > 0.0 && nc > 0;
        let next_obs_ad = smoothing.then(|| next_obs.clone().autodiff());
        let norm = self.config.critic_layer_norm;
        let v_next = self.nets.value_target.forward_normed(next_obs, norm);
        let y = rew + (not_done * v_next).mul_scalar(self.config.gamma);

        // Lift the trainable parameters onto the autodiff device.
        let actor_p = lift2(self.nets.actor.tensors());
        let critic_p = lift3(self.nets.critic.tensors());
        let value_p = lift2(self.nets.value.tensors());
        let obs_ad = obs.autodiff();

        // Actor: reparameterised tanh-Gaussian sample and its log-probability.
        let head = mlp_forward(&actor_p, obs_ad.clone());
        let head = match &self.coded_heads {
            Some(h) => h.expand(head),
            None => head,
        };
        let mean = head.clone().narrow(1, 0, d);
        let mean_host = mean.clone().inner();
        // The temporal term after CAPS: the continuous parameters' squashed means at s and s'
        // kept close (squared, so its pull fades as they meet).
        let smoothness = next_obs_ad.map(|next| {
            let next_head = mlp_forward(&actor_p, next);
            let next_head = match &self.coded_heads {
                Some(h) => h.expand(next_head),
                None => next_head,
            };
            (mean.clone().narrow(1, 0, nc).tanh() - next_head.narrow(1, 0, nc).tanh())
                .square()
                .sum_dim(1)
                .mean()
                .mul_scalar(self.config.temporal_smoothness)
        });
        let (lo, hi) = (self.config.log_std_min, self.config.log_std_max);
        let log_std = head
            .narrow(1, d, d)
            .tanh()
            .mul_scalar(0.5 * (hi - lo))
            .add_scalar(lo + 0.5 * (hi - lo));
        let log_std_host = log_std.clone().inner();
        let u = (mean + log_std.clone().exp() * eps.autodiff()).tanh();
        let log_squash = u.clone().square().neg().add_scalar(1.0 + SQUASH_EPS).log();
        let per_col = log_std.clone() + log_squash;
        let logp = logp_const.autodiff() - per_col.clone().sum_dim(1);
        // Each head's log pi: the continuous parameters (columns 0..nc) and the weights.
        let heads = logp_const_heads.autodiff()
            - Tensor::cat(
                vec![
                    if nc > 0 {
                        per_col.clone().narrow(1, 0, nc).sum_dim(1)
                    } else {
                        per_col.clone().narrow(1, 0, 1).mul_scalar(0.0)
                    },
                    per_col.narrow(1, nc, d - nc).sum_dim(1),
                ],
                1,
            );
        // What the temperature weighs: the whole log pi under one alpha (the paper's), else
        // each head's under its own.
        let alpha_logp = if separate {
            heads.clone().narrow(1, 0, 1).mul_scalar(alpha)
                + heads.clone().narrow(1, 1, 1).mul_scalar(alpha_d)
        } else {
            logp.clone().mul_scalar(alpha)
        };

        // Every Q on the stored actions (trainable) ...
        let q = ensemble_forward(&critic_p, xq.autodiff(), norm);
        // ... and on the fresh actions with the critic frozen (gradient flows only into u).
        let critic_frozen = self.nets.critic.tensors();
        let u = match &self.executed_view {
            Some(view) => view.apply(u),
            None => u,
        };
        let xn = Tensor::cat(vec![obs_ad.clone(), u], 1);
        let q_fresh = ensemble_forward(&critic_frozen, xn, norm);
        let q_pi = q_fresh.clone().min_dim(0).reshape([bsz, 1]);
        // V's target keeps a minimum whatever the actor follows: over all the critics, or the
        // first `value_critics` of them.
        let q_value = match self.config.value_critics {
            Some(n) if n < self.config.critics => {
                q_fresh.clone().narrow(0, 0, n).min_dim(0).reshape([bsz, 1])
            }
            _ => q_pi.clone(),
        };
        let q_actor = match self.config.actor_q {
            CriticReduction::Min => q_pi.clone(),
            CriticReduction::Mean => q_fresh.mean_dim(0).reshape([bsz, 1]),
            CriticReduction::LowerBound { stds } => {
                let mean = q_fresh.clone().mean_dim(0);
                // The small floor keeps sqrt's derivative finite where the critics agree
                // exactly (the deviations' zero then multiplies it).
                let std = (q_fresh - mean.clone())
                    .square()
                    .mean_dim(0)
                    .add_scalar(1e-12)
                    .sqrt();
                (mean - std.mul_scalar(stds)).reshape([bsz, 1])
            }
        };
        let v = mlp_forward_normed(&value_p, obs_ad, norm);

        let q_loss = (q.clone() - y.reshape([1, bsz, 1]).autodiff())
            .square()
            .mean();
        let v_target = q_value.inner() - alpha_logp.clone().inner();
        let v_loss = (v.clone() - v_target.autodiff())
            .square()
            .mean()
            .mul_scalar(0.5);
        let actor_loss = (alpha_logp - q_actor).mean();
        let actor_loss = match smoothness {
            Some(term) => actor_loss + term,
            None => actor_loss,
        };
        let total = q_loss.clone() + v_loss.clone() + actor_loss.clone();
        let mut grads = total.backward();

        // Statistics (plain tensors).
        let q = q.inner();
        let heads = heads.inner();
        let std_c = if nc > 0 {
            (mean_host
                .narrow(1, 0, nc)
                .tanh()
                .square()
                .neg()
                .add_scalar(1.0)
                * log_std_host.narrow(1, 0, nc).exp())
            .mean()
        } else {
            Tensor::<1>::zeros([1], &self.device)
        };
        let stats = Tensor::cat(
            vec![
                q_loss.inner(),
                v_loss.inner(),
                actor_loss.inner(),
                logp.inner().mean(),
                q.clone().narrow(0, 0, 1).mean(),
                q.narrow(0, 1, 1).mean(),
                v.inner().mean(),
                heads.clone().narrow(1, 0, 1).mean(),
                heads.narrow(1, 1, 1).mean(),
                std_c,
            ],
            0,
        )
        .into_data();
        let s = stats.as_slice::<f32>().expect("f32 stats").to_vec();
        const NAMES: [&str; 10] = [
            "q_loss",
            "v_loss",
            "actor_loss",
            "mean log pi",
            "q1_mean",
            "q2_mean",
            "v_mean",
            "mean log pi (continuous)",
            "mean log pi (discrete)",
            "continuous std",
        ];
        if let Some(i) = s.iter().position(|v| !v.is_finite()) {
            return Err(DataError::NonFiniteLoss {
                update: self.updates + 1,
                which: NAMES[i],
                value: s[i],
            });
        }

        // Adam steps.
        let mut captured = capture.then(UpdateGradients::default);
        let mut keep = |net: fn(&mut UpdateGradients) -> &mut Vec<Vec<f32>>,
                        g: &[&dyn HostCopy]| {
            if let Some(c) = captured.as_mut() {
                net(c).extend(g.iter().map(|t| t.host_copy()));
            }
        };
        let f = self.config.lr_schedule.factor(self.updates);
        let cf = self
            .config
            .critic_lr_schedule
            .map_or(f, |s| s.factor(self.updates));
        let (alr, clr) = (self.config.actor_lr * f, self.config.critic_lr * cf);
        self.adam_actor.begin_step();
        for (i, (l, (w, b))) in self.nets.actor.layers.iter_mut().zip(&actor_p).enumerate() {
            let gw = w.grad_remove(&mut grads).expect("actor weight grad");
            let gb = b.grad_remove(&mut grads).expect("actor bias grad");
            keep(|c| &mut c.actor, &[&gw, &gb]);
            let nw = self.adam_actor.update(2 * i, alr, l.weight.val(), gw);
            let nb = self.adam_actor.update(2 * i + 1, alr, l.bias.val(), gb);
            l.weight = Param::initialized(l.weight.id, nw);
            l.bias = Param::initialized(l.bias.id, nb);
        }
        self.adam_critic.begin_step();
        for (i, (l, (w, b))) in self
            .nets
            .critic
            .layers
            .iter_mut()
            .zip(&critic_p)
            .enumerate()
        {
            let gw = w.grad_remove(&mut grads).expect("critic weight grad");
            let gb = b.grad_remove(&mut grads).expect("critic bias grad");
            keep(|c| &mut c.critic, &[&gw, &gb]);
            let nw = self.adam_critic.update(2 * i, clr, l.weight.val(), gw);
            let nb = self.adam_critic.update(2 * i + 1, clr, l.bias.val(), gb);
            l.weight = Param::initialized(l.weight.id, nw);
            l.bias = Param::initialized(l.bias.id, nb);
        }
        self.adam_value.begin_step();
        for (i, (l, (w, b))) in self.nets.value.layers.iter_mut().zip(&value_p).enumerate() {
            let gw = w.grad_remove(&mut grads).expect("value weight grad");
            let gb = b.grad_remove(&mut grads).expect("value bias grad");
            keep(|c| &mut c.value, &[&gw, &gb]);
            let nw = self.adam_value.update(2 * i, clr, l.weight.val(), gw);
            let nb = self.adam_value.update(2 * i + 1, clr, l.bias.val(), gb);
            l.weight = Param::initialized(l.weight.id, nw);
            l.bias = Param::initialized(l.bias.id, nb);
        }
        self.polyak();
        if let (Some(avg), Some(tau)) = (
            self.nets.actor_average.as_mut(),
            self.config.actor_average_tau,
        ) {
            avg.polyak_towards(&self.nets.actor, tau);
        }

        // Temperature (scalar Adam on the host).
        let mean_logp = s[3];
        let alpha_loss = if self.config.learn_alpha {
            let (b1, b2, lr, e) = (
                self.config.adam_beta1,
                self.config.adam_beta2,
                self.config.alpha_lr,
                self.config.adam_eps,
            );
            let own = if separate { s[7] } else { mean_logp };
            let h = self.target_entropy();
            let mut loss = -self.log_alpha * (own + h);
            scalar_adam(
                &mut self.log_alpha,
                &mut self.alpha_moments,
                -(own + h),
                (b1, b2, lr, e),
            );
            if separate {
                let hd = self.target_entropy_discrete();
                loss += -self.log_alpha_discrete * (s[8] + hd);
                scalar_adam(
                    &mut self.log_alpha_discrete,
                    &mut self.alpha_discrete_moments,
                    -(s[8] + hd),
                    (b1, b2, lr, e),
                );
            }
            Some(loss)
        } else {
            None
        };
        self.updates += 1;
        let stats = UpdateStats {
            update: self.updates,
            q_loss: s[0],
            v_loss: s[1],
            actor_loss: s[2],
            alpha_loss,
            entropy: -mean_logp,
            q1_mean: s[4],
            q2_mean: s[5],
            v_mean: s[6],
            alpha,
            alpha_discrete: alpha_d,
            entropy_continuous: -s[7],
            entropy_discrete: -s[8],
            continuous_std: s[9],
            td_error_rms: s[0].max(0.0).sqrt(),
            lr_factor: f,
            critic_lr_factor: cf,
        };
        Ok((stats, captured))
    }
}

/// One Adam step on a scalar parameter (the temperatures), on the host: `g` is the gradient,
/// `(beta1, beta2, lr, eps)` the optimiser's settings.
fn scalar_adam(
    x: &mut f32,
    moments: &mut (f32, f32, u64),
    g: f32,
    (b1, b2, lr, e): (f32, f32, f32, f32),
) {
    let (m, v, t) = moments;
    *t += 1;
    *m = b1 * *m + (1.0 - b1) * g;
    *v = b2 * *v + (1.0 - b2) * g * g;
    let mh = *m / (1.0 - b1.powi(*t as i32));
    let vh = *v / (1.0 - b2.powi(*t as i32));
    *x -= lr * mh / (vh.sqrt() + e);
}

/// Whether `device` is one of burn's CPU backends (ndarray, flex), whose tensors live in host
/// memory.
fn is_cpu(device: &Device) -> bool {
    let name = format!("{device:?}");
    name.contains("NdArray") || name.contains("Flex")
}

impl Agent {
    /// Puts back what a checkpoint stores besides the networks.
    pub(crate) fn restore_training_state(
        &mut self,
        moments: &[f32],
        adam_steps: [u64; 3],
        env_steps: u64,
        updates: u64,
        log_alpha: f32,
        alpha_moments: (f32, f32, u64),
    ) -> Result<(), crate::error::CheckpointError> {
        let need = self.adam_actor.moments_len()
            + self.adam_critic.moments_len()
            + self.adam_value.moments_len();
        if moments.len() != need {
            return Err(crate::error::CheckpointError::Mismatch(format!(
                "optimiser section holds {} values, the networks need {need}",
                moments.len()
            )));
        }
        let dev = self.device.clone();
        let rest = self.adam_actor.import_moments(moments, adam_steps[0], &dev);
        let rest = self.adam_critic.import_moments(rest, adam_steps[1], &dev);
        self.adam_value.import_moments(rest, adam_steps[2], &dev);
        self.env_steps = env_steps;
        self.updates = updates;
        self.log_alpha = log_alpha;
        self.alpha_moments = alpha_moments;
        self.target_host.clear(); // re-read from the loaded target V
        // Fresh random streams that do not replay the ones before the save.
        let mix = self.seed ^ env_steps.rotate_left(17) ^ updates.rotate_left(41);
        self.act_rng = ChaCha12Rng::seed_from_u64(mix ^ 0x5eed_0000_0000_0012);
        self.update_rng = ChaCha12Rng::seed_from_u64(mix ^ 0x5eed_0000_0000_0014);
        Ok(())
    }
}

impl Agent {
    /// `V_target <- tau * V + (1 - tau) * V_target`, parameter by parameter: one fused host
    /// loop per tensor when the optimiser runs on the host (V's new values are there already),
    /// tensor ops otherwise.
    fn polyak(&mut self) {
        let tau = self.config.tau;
        let host = (0..2 * self.nets.value.layers.len())
            .all(|slot| self.adam_value.host_param(slot).is_some());
        if !host {
            let (target, source) = (&mut self.nets.value_target, &self.nets.value);
            target.polyak_towards(source, tau);
            return;
        }
        if self.target_host.is_empty() {
            for l in &self.nets.value_target.layers {
                for t in [l.weight.val().into_data(), l.bias.val().into_data()] {
                    self.target_host
                        .push(t.try_into_vec::<f32>().expect("f32 target"));
                }
            }
        }
        for (i, l) in self.nets.value_target.layers.iter_mut().enumerate() {
            for (k, slot) in [2 * i, 2 * i + 1].into_iter().enumerate() {
                let src = self.adam_value.host_param(slot).expect("host parameter");
                let dst = &mut self.target_host[slot];
                for (t, &s) in dst.iter_mut().zip(src) {
                    *t += tau * (s - *t);
                }
                let data = TensorData::new(
                    dst.clone(),
                    if k == 0 {
                        l.weight.shape()
                    } else {
                        l.bias.shape()
                    },
                );
                if k == 0 {
                    let w = Tensor::from_data(data, &self.device);
                    l.weight = Param::initialized(l.weight.id, w);
                } else {
                    let b = Tensor::from_data(data, &self.device);
                    l.bias = Param::initialized(l.bias.id, b);
                }
            }
        }
    }
}
