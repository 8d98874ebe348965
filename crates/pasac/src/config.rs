//! Hyperparameters: [`PasacConfig`], with the paper's Table 2 as defaults.

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Every hyperparameter of the learner.
///
/// The defaults are the paper's Table 2 (gamma 0.99, tau 0.005, alpha 0.05, learning starts 500,
/// actor learning rate 1e-4, critic learning rate 1e-3 for both Q and V, mini-batch 128, buffer
/// 10,000, Adam, one gradient step per environment step) plus the choices the paper leaves open,
/// each documented on its field. Deserialising fills missing fields with their defaults and
/// rejects unknown ones; call [`validate`](Self::validate) (as [`Agent::new`](crate::Agent::new)
/// does) to check ranges.
///
/// ```
/// let config = pasac::PasacConfig { hidden: vec![64, 64], ..Default::default() };
/// config.validate().unwrap();
/// let json = serde_json::to_string(&config).unwrap();
/// let back: pasac::PasacConfig = serde_json::from_str(&json).unwrap();
/// assert_eq!(back, config);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PasacConfig {
    /// Discount factor gamma (Table 2: 0.99).
    pub gamma: f32,
    /// Polyak coefficient of the target value network, `target <- tau * V + (1 - tau) * target`
    /// (Table 2: 0.005).
    pub tau: f32,
    /// Entropy temperature alpha (Table 2: 0.05). With [`learn_alpha`](Self::learn_alpha) it is
    /// the initial value.
    pub alpha: f32,
    /// Learn alpha by gradient descent on `-log(alpha) * (log_pi + target_entropy)` (SAC v2
    /// style) instead of keeping it fixed. Default `false` (the paper keeps it fixed).
    pub learn_alpha: bool,
    /// Target entropy for learned alpha; `None` means minus the number of actor outputs
    /// (continuous parameters plus discrete weights), the usual SAC heuristic.
    pub target_entropy: Option<f32>,
    /// Learning rate of log(alpha) when learned. Default 1e-3 (the critic rate).
    pub alpha_lr: f32,
    /// Environment steps collected before the first gradient step (Table 2: 500). Also the
    /// number of initial steps whose actions are uniform random when
    /// [`random_warmup`](Self::random_warmup) is on.
    pub learning_starts: usize,
    /// Act uniformly at random (continuous parameters uniform in their bounds, weights uniform in
    /// [0, 1]) during the first [`learning_starts`](Self::learning_starts) steps, as SB3 and
    /// CleanRL do. Default `true`.
    pub random_warmup: bool,
    /// Learning rate of the actor (Table 2: 1e-4).
    pub actor_lr: f32,
    /// Learning rate of the twin Q networks and of the value network V (Table 2: 1e-3).
    pub critic_lr: f32,
    /// Mini-batch size (Table 2: 128).
    pub batch_size: usize,
    /// Replay buffer capacity in transitions (Table 2: 10,000).
    pub buffer_size: usize,
    /// Gradient steps per environment step in [`train`](crate::train) (Table 2: one).
    pub gradient_steps: usize,
    /// Hidden layer widths, the same for the actor, both Q networks and V (ReLU after each).
    /// The paper does not give them. Default `[64, 64]`: see the crate documentation's
    /// "Default network" section for why.
    pub hidden: Vec<usize>,
    /// Adam first-moment decay (default 0.9, as PyTorch and burn).
    pub adam_beta1: f32,
    /// Adam second-moment decay (default 0.999, as PyTorch and burn).
    pub adam_beta2: f32,
    /// Adam epsilon. Default 1e-8, PyTorch's value (burn's own Adam defaults to 1e-5): the
    /// paper's learner is a PyTorch SAC, and keeping its epsilon keeps its effective step sizes
    /// for parameters with small gradients.
    pub adam_eps: f32,
    /// Lower clamp of the actor's log standard deviation (default -5, CleanRL's). The raw head
    /// output is mapped smoothly into [`log_std_min`, `log_std_max`] with a tanh.
    pub log_std_min: f32,
    /// Upper clamp of the actor's log standard deviation (default 2).
    pub log_std_max: f32,
    /// Set the FTZ/DAZ bits (flush subnormal floats to zero) while
    /// [`update`](crate::Agent::update) runs, restoring them after (x86 only; see
    /// [`perf::DenormalsFlushed`](crate::perf::DenormalsFlushed)). Default `true`: without it Adam
    /// slows several-fold once moments of dead units decay into subnormals.
    pub flush_denormals: bool,
    /// Run Adam in fused host loops (`Some(true)`) or in burn tensor ops on the device
    /// (`Some(false)`); `None` (default) picks host loops for burn's CPU backends (ndarray,
    /// flex) and tensor ops otherwise. Both compute the same update.
    pub optimizer_on_host: Option<bool>,
    /// What the twin Q networks see of an action. Default [`CriticInput::Weights`], the paper's
    /// PASAC. Omitted from serialised configs while it is the default, so files written before
    /// the field existed read and write back unchanged.
    #[serde(skip_serializing_if = "CriticInput::is_default")]
    pub critic_input: CriticInput,
    /// Temperature of the softmax whose gradient stands in for the argmax's under
    /// [`CriticInput::Executed`] and [`CriticInput::ExecutedCode`] (the straight-through
    /// estimator's backward pass), on the weights in actor-output units ([-1, 1]). Default 1: the
    /// weights' whole range then spans odds of e^2, so every discrete action gets a share of the
    /// gradient, not only the ones tied with the argmax. Unused under [`CriticInput::Weights`].
    #[serde(skip_serializing_if = "is_one")]
    pub straight_through_temperature: f32,
    /// How the actor's last layer yields the per-action parameters. Default
    /// [`ParamHeads::PerAction`], the paper's; omitted from serialised configs while it is the
    /// default.
    #[serde(skip_serializing_if = "ParamHeads::is_default")]
    pub param_heads: ParamHeads,
    /// How the actor's learning rate, and unless
    /// [`critic_lr_schedule`](Self::critic_lr_schedule) says otherwise the Q and V networks'
    /// rate, change over the updates. Default [`LrSchedule::Constant`] (the paper's); omitted
    /// from serialised configs while it is the default. The temperature's rate
    /// [`alpha_lr`](Self::alpha_lr) is never scheduled.
    #[serde(skip_serializing_if = "LrSchedule::is_default")]
    pub lr_schedule: LrSchedule,
    /// A schedule of the Q and V networks' rate of their own. `None` (default): they follow
    /// [`lr_schedule`](Self::lr_schedule) with the actor. `Some(LrSchedule::Constant)` under a
    /// linear `lr_schedule` anneals the actor only (which keeps the critics learning late; on
    /// Hard Move with 256 actions that made late collapses more common, not less). Omitted from
    /// serialised configs while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critic_lr_schedule: Option<LrSchedule>,
    /// Keep a Polyak average of the actor, `average <- tau * actor + (1 - tau) * average` after
    /// every update (starting from the initial actor), and act greedily
    /// ([`act_deterministic`](crate::Agent::act_deterministic), the policy evaluated and tested)
    /// with it; exploration and the updates use the actor itself. `None` (default): the greedy
    /// policy is the actor's. The average smooths the update-to-update swings of the argmax
    /// over many discrete actions, as averaging iterates (Polyak and Juditsky 1992) smooths SGD.
    /// Omitted from serialised configs while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actor_average_tau: Option<f32>,
    /// The number of soft Q networks, at least 2. Default 2, the paper's twin. The actor's
    /// objective and V's target take the minimum over all of them, so more critics make the
    /// value of actions the data hardly covers more pessimistic (SAC-N, An et al., NeurIPS 2021,
    /// "Uncertainty-Based Offline Reinforcement Learning with Diversified Q-Ensemble"), which
    /// damps an actor that climbs the critics' errors. Each costs one more Q network's
    /// arithmetic per update (in one fused pass). Omitted from serialised configs while 2.
    #[serde(skip_serializing_if = "is_twin")]
    pub critics: usize,
    /// How the actor's objective reduces the critics' values of its fresh actions to one.
    /// Default [`CriticReduction::Min`] (the paper's `min(Q1, Q2)`). [`CriticReduction::Mean`]
    /// averages them, as REDQ's actor does (Chen et al., ICLR 2021, "Randomized Ensembled Double
    /// Q-Learning"): the actor then follows their average ranking of actions rather than the
    /// lowest critic's, without the minimum's pessimism, while V's target keeps the minimum over
    /// all of them (REDQ's takes it over a random pair).
    /// [`CriticReduction::LowerBound`] sets the pessimism between the two. Omitted from
    /// serialised configs while `Min`.
    #[serde(skip_serializing_if = "CriticReduction::is_default")]
    pub actor_q: CriticReduction,
    /// How many of the critics V's target takes its minimum over: the first `n` (1 to
    /// [`critics`](Self::critics)). `None` (default): all of them. With a larger ensemble,
    /// `Some(2)` keeps the twin's pessimism in the value the Bellman targets bootstrap from and
    /// leaves the other critics to the actor's objective (REDQ takes a random pair each update;
    /// the critics are exchangeable, each initialised from its own draw, so the first two serve).
    /// Omitted from serialised configs while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value_critics: Option<usize>,
    /// A temperature of its own for the discrete weights' log-probability. `None` (default): one
    /// temperature, [`alpha`](Self::alpha), on the whole output's log-probability (the paper's).
    /// `Some(a)`: `alpha` weighs the continuous parameters' log-probability and `a` the
    /// weights', so the acceleration's exploration noise and the keep/change randomness can be
    /// set (or, with [`learn_alpha`](Self::learn_alpha), learned toward their own target
    /// entropies) apart; `a` is the initial value when learned. Omitted from serialised configs
    /// while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_discrete: Option<f32>,
    /// With [`alpha_discrete`](Self::alpha_discrete) and [`learn_alpha`](Self::learn_alpha): the
    /// discrete weights' target entropy (in actor-output units, as the entropy logged); `None`:
    /// minus the number of weights. [`target_entropy`](Self::target_entropy) is then the
    /// continuous parameters' alone (default minus their number). Omitted while `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_entropy_discrete: Option<f32>,
    /// Steps per stored transition: the replay holds `n`-step returns, `sum_{k<n} gamma^k
    /// r_{t+k}` bootstrapped with `gamma^n V(s_{t+n})` (shorter at an episode's end). Default 1, the paper's one-step SAC target. Larger `n` carries a step's effect
    /// further back per update, at the price of the bias of the actions the buffer's older
    /// policies took. Omitted from serialised configs while 1.
    #[serde(skip_serializing_if = "is_one_step")]
    pub n_step: usize,
    /// Weight `lambda_T` of a temporal smoothness term on the actor after CAPS (Mysore et al.,
    /// ICRA 2021, "Regularizing Action Policies for Smooth Control with Reinforcement Learning",
    /// whose term is the distance itself; here it is squared):
    /// `lambda_T * mean ||tanh(mu(s)) - tanh(mu(s'))||^2` over each sampled transition's state and
    /// stored next state (`n_step` steps later, or one decision of the environment's), on the
    /// continuous parameters' squashed means, added to the actor's loss (and to
    /// [`UpdateStats::actor_loss`](crate::UpdateStats::actor_loss)). A policy whose critics barely
    /// rank nearby actions can otherwise flip its output between consecutive states (bang-bang
    /// control). Default 0: none (the paper's actor), and no extra forward pass. Omitted from
    /// serialised configs while 0.
    #[serde(skip_serializing_if = "is_zero_f32")]
    pub temporal_smoothness: f32,
    /// Layer normalisation in the value networks (the soft Q networks, V and V's target): every
    /// hidden layer's pre-activations normalised to mean 0 and variance 1 across its units before
    /// the ReLU (Ba et al. 2016; without a learned gain or shift, so the parameters and the
    /// checkpoint's shapes are unchanged). It bounds what a critic can extrapolate to actions the
    /// data hardly covers and keeps its fit stable under several gradient steps a transition
    /// (Ball et al., ICML 2023, "Efficient Online Reinforcement Learning with Offline Data";
    /// with [`gradient_steps`](Self::gradient_steps) > 1). The actor is left as it is. Default
    /// `false`: the paper's networks. Omitted from serialised configs while `false`.
    #[serde(skip_serializing_if = "is_false")]
    pub critic_layer_norm: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero_f32(v: &f32) -> bool {
    *v == 0.0
}

fn is_one_step(n: &usize) -> bool {
    *n == 1
}

fn is_twin(n: &usize) -> bool {
    *n == 2
}

/// How the learning rates [`actor_lr`](PasacConfig::actor_lr) and
/// [`critic_lr`](PasacConfig::critic_lr) change over the gradient updates. In TOML:
/// `lr_schedule = { linear = { updates = 99000, final_fraction = 0.0 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LrSchedule {
    /// The configured rates at every update.
    #[default]
    Constant,
    /// Linear annealing, as CleanRL's PPO anneals its rate: update `i` (counted from 0) uses the
    /// configured rate times `1 - (1 - final_fraction) * min(i, updates) / updates`, so the
    /// first update has the full rate, update `updates` and every later one `final_fraction`
    /// of it. A policy that has learned then stops drifting on the critics' late errors.
    Linear {
        /// Updates over which the rate falls (at least 1); set it to the run's number of
        /// updates (environment steps minus `learning_starts`, times `gradient_steps`).
        updates: u64,
        /// The fraction of the configured rate left at the end, in [0, 1].
        final_fraction: f32,
    },
}

impl LrSchedule {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    fn validate(&self, field: &'static str) -> Result<(), ConfigError> {
        if let Self::Linear {
            updates,
            final_fraction,
        } = *self
        {
            if updates == 0 {
                return Err(err(field, "linear: updates must be at least 1"));
            }
            if !(0.0..=1.0).contains(&final_fraction) {
                return Err(err(
                    field,
                    format!("linear: final_fraction must be in [0, 1], got {final_fraction}"),
                ));
            }
        }
        Ok(())
    }

    /// The factor on the configured rates at update `update` (counted from 0).
    ///
    /// ```
    /// use pasac::LrSchedule;
    /// let s = LrSchedule::Linear { updates: 100, final_fraction: 0.2 };
    /// assert_eq!(s.factor(0), 1.0);
    /// assert!((s.factor(50) - 0.6).abs() < 1e-6);
    /// assert!((s.factor(100) - 0.2).abs() < 1e-6);
    /// assert!((s.factor(1000) - 0.2).abs() < 1e-6);
    /// assert_eq!(LrSchedule::Constant.factor(1000), 1.0);
    /// ```
    pub fn factor(&self, update: u64) -> f32 {
        match *self {
            Self::Constant => 1.0,
            Self::Linear {
                updates,
                final_fraction,
            } => {
                let done = update.min(updates) as f64 / updates.max(1) as f64;
                (1.0 - (1.0 - final_fraction as f64) * done) as f32
            }
        }
    }
}

/// How an ensemble of critics' values of one action become one value
/// ([`PasacConfig::actor_q`]). In TOML: `actor_q = "mean"`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CriticReduction {
    /// The smallest: pessimistic where the critics disagree (clipped double Q, Fujimoto et al.
    /// 2018, and SAC's twin).
    #[default]
    Min,
    /// The mean: the critics' errors average out rather than the lowest one deciding.
    Mean,
    /// The mean minus `stds` times the critics' standard deviation (over the critics, divided
    /// by their number): a lower confidence bound whose pessimism is set apart from the
    /// ensemble's size, as Tactical Optimism and Pessimism's actor (Moskovitz et al., NeurIPS
    /// 2021) sets it on the twin. With two critics `stds = 1` is their minimum, since
    /// `mean - |Q1 - Q2| / 2 = min(Q1, Q2)`. In TOML: `actor_q = { lower-bound = { stds = 0.6 } }`.
    LowerBound {
        /// Standard deviations below the mean, finite and >= 0 (0 is the mean).
        stds: f32,
    },
}

impl CriticReduction {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }

    fn validate(&self, field: &'static str) -> Result<(), ConfigError> {
        match *self {
            Self::LowerBound { stds } if !(stds.is_finite() && stds >= 0.0) => Err(err(
                field,
                format!("lower-bound: stds must be finite and >= 0, got {stds}"),
            )),
            _ => Ok(()),
        }
    }
}

/// How the actor's last layer yields the per-action parameters (its weights and the shared
/// parameters always have one output each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParamHeads {
    /// One output (mean and log std) per parameter of every action: action `k`'s parameter
    /// gets a Q gradient only from the Q values it reaches, which under
    /// [`CriticInput::Executed`] / [`CriticInput::ExecutedCode`] are those of the steps that
    /// executed `k` (the entropy term reaches every output on every step).
    #[default]
    PerAction,
    /// Tied through the action codes
    /// ([`HybridActionSpace::with_action_codes`](crate::HybridActionSpace::with_action_codes)):
    /// the last layer emits, per parameter slot, one value per code entry and an intercept, and
    /// action `k`'s parameter (mean and log std alike) is their dot product with `[code_k, 1]`.
    /// Every step's Q gradient then trains every action's parameter, as HyAR's decoder shares one
    /// network across discrete actions (Li et al. 2022). Needs codes and the same number of
    /// parameters for every action.
    Coded,
}

impl ParamHeads {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// What the twin Q networks take as the action part of their input. The networks' shapes are the
/// same under [`Weights`](Self::Weights) and [`Executed`](Self::Executed) (one input per actor
/// output); [`ExecutedCode`](Self::ExecutedCode) narrows the critics' input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CriticInput {
    /// Everything the actor emits: every discrete weight and every action's parameters, as the
    /// paper's PASAC (and PADDPG) feed them. The critic has to learn for itself which weight is
    /// the largest, and every action's parameters enter every Q value.
    #[default]
    Weights,
    /// The executed action only: the weights become the one-hot of their argmax (lowest index
    /// on ties, as [`HybridActionSpace::decode_into`](crate::HybridActionSpace::decode_into)
    /// chooses), and each action's own parameters are multiplied by its entry of that one-hot,
    /// so only the chosen action's parameters reach Q (shared parameters pass as they are): the
    /// separation MP-DQN (Bester et al. 2019) makes with one pass per action, here in one pass.
    /// The actor's gradient reaches the weights through a straight-through estimator (Bengio et
    /// al. 2013): forward the one-hot, backward the gradient of
    /// `softmax(weights / straight_through_temperature)`.
    Executed,
    /// The executed action, compactly: the shared parameters, then the executed action's own
    /// parameters in slots shared by all actions (zero-padded to the most any action owns), then
    /// the executed action's code (the space's
    /// [`action_codes`](crate::HybridActionSpace::action_codes), or its one-hot when the space
    /// has none). The critic's action input is then `shared + max own + code width` wide
    /// instead of the actor's output width, and one set of first-layer weights reads every
    /// action's parameters, so what it learns from one action carries over to actions with
    /// similar codes, the role of HyAR's learned action representation (Li et al. 2022). The
    /// weights get their gradient through the same straight-through estimator as
    /// [`Executed`](Self::Executed).
    ExecutedCode,
}

impl CriticInput {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

fn is_one(v: &f32) -> bool {
    *v == 1.0
}

impl Default for PasacConfig {
    fn default() -> Self {
        Self {
            gamma: 0.99,
            tau: 0.005,
            alpha: 0.05,
            learn_alpha: false,
            target_entropy: None,
            alpha_lr: 1e-3,
            learning_starts: 500,
            random_warmup: true,
            actor_lr: 1e-4,
            critic_lr: 1e-3,
            batch_size: 128,
            buffer_size: 10_000,
            gradient_steps: 1,
            hidden: vec![64, 64],
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            log_std_min: -5.0,
            log_std_max: 2.0,
            flush_denormals: true,
            optimizer_on_host: None,
            critic_input: CriticInput::Weights,
            straight_through_temperature: 1.0,
            param_heads: ParamHeads::PerAction,
            lr_schedule: LrSchedule::Constant,
            critic_lr_schedule: None,
            actor_average_tau: None,
            critics: 2,
            actor_q: CriticReduction::Min,
            value_critics: None,
            alpha_discrete: None,
            target_entropy_discrete: None,
            n_step: 1,
            temporal_smoothness: 0.0,
            critic_layer_norm: false,
        }
    }
}

fn err(field: &'static str, reason: impl Into<String>) -> ConfigError {
    ConfigError {
        field,
        reason: reason.into(),
    }
}

fn finite(field: &'static str, v: f32) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(field, format!("must be finite, got {v}")))
    }
}

fn positive(field: &'static str, v: f32) -> Result<(), ConfigError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(err(field, format!("must be > 0, got {v}")))
    }
}

fn unit_open(field: &'static str, v: f32) -> Result<(), ConfigError> {
    finite(field, v)?;
    if (0.0..1.0).contains(&v) {
        Ok(())
    } else {
        Err(err(field, format!("must be in [0, 1), got {v}")))
    }
}

impl PasacConfig {
    /// Checks every field's range; the first offending field is reported.
    ///
    /// ```
    /// let bad = pasac::PasacConfig { gamma: 1.5, ..Default::default() };
    /// assert_eq!(bad.validate().unwrap_err().field, "gamma");
    /// ```
    pub fn validate(&self) -> Result<(), ConfigError> {
        finite("gamma", self.gamma)?;
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(err(
                "gamma",
                format!("must be in [0, 1], got {}", self.gamma),
            ));
        }
        finite("tau", self.tau)?;
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(err("tau", format!("must be in (0, 1], got {}", self.tau)));
        }
        finite("alpha", self.alpha)?;
        if self.alpha < 0.0 || (self.learn_alpha && self.alpha == 0.0) {
            return Err(err(
                "alpha",
                format!("must be >= 0 (> 0 when learned), got {}", self.alpha),
            ));
        }
        if let Some(h) = self.target_entropy {
            finite("target_entropy", h)?;
        }
        if let Some(a) = self.alpha_discrete {
            finite("alpha_discrete", a)?;
            if a < 0.0 || (self.learn_alpha && a == 0.0) {
                return Err(err(
                    "alpha_discrete",
                    format!("must be >= 0 (> 0 when learned), got {a}"),
                ));
            }
        }
        if let Some(h) = self.target_entropy_discrete {
            finite("target_entropy_discrete", h)?;
            if self.alpha_discrete.is_none() {
                return Err(err(
                    "target_entropy_discrete",
                    "needs alpha_discrete (the discrete weights' own temperature)",
                ));
            }
        }
        positive("alpha_lr", self.alpha_lr)?;
        positive("actor_lr", self.actor_lr)?;
        positive("critic_lr", self.critic_lr)?;
        if self.batch_size == 0 {
            return Err(err("batch_size", "must be at least 1"));
        }
        if self.buffer_size < self.batch_size {
            return Err(err(
                "buffer_size",
                format!(
                    "must be at least batch_size ({}), got {}",
                    self.batch_size, self.buffer_size
                ),
            ));
        }
        if self.n_step == 0 {
            return Err(err("n_step", "must be at least 1"));
        }
        if self.gradient_steps == 0 {
            return Err(err("gradient_steps", "must be at least 1"));
        }
        if self.hidden.is_empty() {
            return Err(err("hidden", "needs at least one hidden layer"));
        }
        if let Some(i) = self.hidden.iter().position(|&h| h == 0) {
            return Err(err("hidden", format!("layer {i} has width 0")));
        }
        unit_open("adam_beta1", self.adam_beta1)?;
        unit_open("adam_beta2", self.adam_beta2)?;
        positive("adam_eps", self.adam_eps)?;
        positive(
            "straight_through_temperature",
            self.straight_through_temperature,
        )?;
        self.lr_schedule.validate("lr_schedule")?;
        if let Some(s) = self.critic_lr_schedule {
            s.validate("critic_lr_schedule")?;
        }
        finite("temporal_smoothness", self.temporal_smoothness)?;
        if self.temporal_smoothness < 0.0 {
            return Err(err(
                "temporal_smoothness",
                format!("must be >= 0, got {}", self.temporal_smoothness),
            ));
        }
        self.actor_q.validate("actor_q")?;
        if self.critics < 2 {
            return Err(err(
                "critics",
                format!("must be at least 2, got {}", self.critics),
            ));
        }
        if let Some(n) = self.value_critics
            && !(1..=self.critics).contains(&n)
        {
            return Err(err(
                "value_critics",
                format!("must be in 1..={} (the critics), got {n}", self.critics),
            ));
        }
        if let Some(tau) = self.actor_average_tau {
            finite("actor_average_tau", tau)?;
            if !(tau > 0.0 && tau <= 1.0) {
                return Err(err(
                    "actor_average_tau",
                    format!("must be in (0, 1], got {tau}"),
                ));
            }
        }
        finite("log_std_min", self.log_std_min)?;
        finite("log_std_max", self.log_std_max)?;
        if self.log_std_min >= self.log_std_max {
            return Err(err(
                "log_std_min",
                format!(
                    "must be below log_std_max ({}), got {}",
                    self.log_std_max, self.log_std_min
                ),
            ));
        }
        Ok(())
    }
}
