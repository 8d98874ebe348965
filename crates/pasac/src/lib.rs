//! # pasac: Parameterized Soft Actor-Critic for hybrid action spaces, on burn
//!
//! A reusable learner for parameterised (hybrid discrete-continuous) action spaces: `K`
//! discrete actions whose continuous parameters are shared by all of them and/or owned by each
//! one, every continuous dimension with its own bounds. It is the PASAC of Lin, Liu and Zheng (2024,
//! *Machines*, "Discretionary Lane-Change Decision and Control via Parameterized Soft
//! Actor-Critic for Hybrid Action Space"), section 2 and Algorithm 1:
//!
//! - SAC-v1: a state-value network V with a Polyak-averaged target, twin soft Q networks
//!   (their minimum in the V target and in the actor loss), and a tanh-squashed Gaussian actor.
//! - The actor's outputs are the continuous parameters plus one weight per discrete action,
//!   normalised to [0, 1]; the discrete action is the argmax of the weights; the critics see
//!   the state and all actor outputs (the paper's), or, with [`CriticInput::Executed`], only
//!   the executed action: the argmax as a one-hot and its own parameters, with a
//!   straight-through gradient into the weights; [`CriticInput::ExecutedCode`] packs those
//!   parameters into shared slots and describes the action by a code the space supplies
//!   ([`HybridActionSpace::with_action_codes`]), and [`ParamHeads::Coded`] ties every action's
//!   parameter output to that code, so that large discrete sets (Hard Move's 256 actions)
//!   generalise across actions described alike.
//! - Fixed temperature alpha (0.05) by default, learned alpha with a target entropy as an
//!   option; constant learning rates by default, linearly annealed ones as an option
//!   ([`LrSchedule`], for the critics on a schedule of their own if wanted:
//!   [`PasacConfig::critic_lr_schedule`]); optionally a Polyak average of the actor as the
//!   greedy policy ([`PasacConfig::actor_average_tau`]) and CAPS' temporal smoothness on the
//!   actor ([`PasacConfig::temporal_smoothness`]); layer norm in the value networks
//!   ([`PasacConfig::critic_layer_norm`]); every other default from the paper's Table 2
//!   ([`PasacConfig`]).
//! - Replay: a fixed-capacity ring buffer on flat `f32` storage (growing as it fills) with
//!   seeded uniform sampling; terminal and truncated transitions are kept apart (truncation is
//!   bootstrapped).
//! - Bad data is a [`DataError`], never a panic or a silent NaN: a slice of the wrong width, a
//!   non-finite observation, reward or action, a non-finite actor output or loss (the step is
//!   then not applied). One update's arithmetic is checked against PyTorch on a committed
//!   fixture (`tests/torch_reference.rs`, through [`Agent::update_on_batch`]).
//!
//! The crate is environment-agnostic (observation slice in, [`HybridAction`] out) and
//! backend-agnostic: burn 0.22 model code has no backend type parameter, the [`Device`] given to
//! [`Agent::new`] selects any enabled burn backend. Cargo features: `ndarray` (default,
//! burn-ndarray), `flex` (burn's newer CPU backend, faster here), `wgpu`, `cuda`, `rayon`
//! (multi-threaded CPU kernels; off, so tensor ops run on the calling thread),
//! `openblas-system` (BLAS products for burn-ndarray; needs Debian's libopenblas-dev),
//! `mimalloc` (re-exports the allocator for binaries: [`perf`]).
//!
//! ## Example
//!
//! Learn the two-step reach task of [`toy`] for a few hundred steps with a tiny network, then
//! act; the [`train`] loop drives an [`Environment`] ([`train_shared`]: several agents on one
//! stream of experience, taking turns by episode), and the lower-level `act` / `observe` /
//! `update` steps work for any loop:
//!
//! ```
//! use std::ops::ControlFlow;
//! use pasac::{Agent, PasacConfig, TrainEvent, Transition, toy::TwoStepReach, train};
//!
//! # #[allow(deprecated)]
//! let device = burn::tensor::Device::ndarray();
//! let config = PasacConfig {
//!     hidden: vec![16, 16], learning_starts: 100, batch_size: 32, ..Default::default()
//! };
//! let mut agent = Agent::new(config, 2, TwoStepReach::action_space(), device, 42)?;
//!
//! let mut env = TwoStepReach::new(42);
//! let mut last = None;
//! // Episode k starts from the environment's own stream (`None`); `Some(seed)` names it.
//! let outcome = train(&mut agent, &mut env, 300, |_k| None, |_agent, event| {
//!     if let TrainEvent::Update(stats) = event {
//!         last = Some(stats.q_loss); // also v_loss, actor_loss, entropy, q1_mean, alpha, ...
//!     }
//!     ControlFlow::<()>::Continue(())
//! })?;
//! assert_eq!(outcome.summary.updates, 201);
//! assert!(last.unwrap().is_finite());
//!
//! // The same cycle by hand.
//! let obs = [0.8, 0.0];
//! let action = agent.act(&obs)?; // stochastic; `act_deterministic` for evaluation
//! assert!(action.discrete < 2 && (0.0..=1.0).contains(&action.continuous[0]));
//! agent.observe(Transition {
//!     obs: &obs, action: &action, reward: 0.0, next_obs: &[0.3, 1.0],
//!     terminated: false, truncated: false,
//! })?; // a wrong width or a NaN is a `DataError`, never a panic
//! let stats = agent.update()?.expect("past learning_starts");
//! assert_eq!(stats.update, 202);
//!
//! // One call saves everything (atomically); one call loads it.
//! let path = std::env::temp_dir().join(format!("pasac-doc-{}.pasac", std::process::id()));
//! agent.save(&path)?;
//! # #[allow(deprecated)]
//! let mut back = Agent::load(&path, burn::tensor::Device::ndarray())?;
//! assert_eq!(back.act_deterministic(&obs)?, agent.act_deterministic(&obs)?);
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## One update
//!
//! [`Agent::update`] samples a batch and takes the gradients of all four losses at the same
//! parameters in one backward pass (as the original SAC-v1 does), then steps Adam on each
//! network with its own learning rate and moves the target V:
//!
//! - Q: `0.5 * (MSE(Q1(s, a), y) + MSE(Q2(s, a), y))`, `y = r + gamma * (1 - terminal) * V_target(s')`;
//! - V: `0.5 * MSE(V(s), min(Q1, Q2)(s, a~) - alpha * log pi(a~|s))`, target detached;
//! - actor: `mean(alpha * log pi(a~|s) - min(Q1, Q2)(s, a~))`, `a~` reparameterised, with the
//!   critic frozen in this term (its gradient flows into `a~` only);
//! - `V_target <- tau * V + (1 - tau) * V_target`.
//!
//! The critics are fused: each layer holds every Q network's weights as one `[critics, in, out]`
//! tensor and runs as one batched product (`critics = 2`, the twin, unless
//! [`PasacConfig::critics`] asks for a larger ensemble, whose minimum then replaces `min(Q1,
//! Q2)` above; [`PasacConfig::actor_q`] gives the actor their mean instead, REDQ's actor,
//! or a lower bound between the two; [`PasacConfig::value_critics`] narrows V's target to the
//! minimum of the first few). The V target and all acting run without autodiff.
//! Adam is `torch.optim.Adam`'s arithmetic; on CPU backends it runs as one fused host loop per
//! tensor ([`adam`]).
//!
//! ## Default network
//!
//! The paper does not give its layer sizes. The default is two hidden layers of 64
//! ([`PasacConfig::hidden`]), chosen for speed at no visible cost in learning quality
//! (measurements in `BENCHMARKS-pasac.md`):
//!
//! - Speed: the paper's run is 300,000 environment steps with one update each, to fit in 15
//!   minutes on 2 cores (about 333 updates per second plus the environment). On burn-ndarray,
//!   one thread, an update takes about 1.3 ms at 64 (300,000 steps: about 7 minutes), about
//!   2.6 ms at 128 (about 13 minutes: too close to the budget on a shared machine) and about
//!   7 ms at 256 (35 minutes). One thread per run also leaves the second core for the
//!   environment or a second seed.
//! - Quality: the observation is 10 numbers and the action 3; 2 x 64 ReLU layers (about 5,000
//!   weights per network) are ample for such inputs. At 64 the two-step reach task is learned to
//!   at least 90% of its optimum by 2 of 3 seeds (`tests/learning.rs`, which asserts it); the
//!   lane-change results (RESULTS.md) are all trained at 64.
//!
//! With the `flex` backend 128 fits the budget too (about 1.2 ms per update).
//!
//! ## Determinism
//!
//! All randomness comes from the agent's own generators seeded by [`Agent::new`]'s `seed`;
//! none from a backend's global generator. On the CPU backends (one thread) the same seed gives
//! the same run, update statistics and checkpoint bytes.
#![warn(missing_docs)]

mod actor_heads;
pub mod adam;
pub mod agent;
pub mod backend;
pub mod checkpoint;
pub mod config;
mod critic_view;
pub mod env;
pub mod error;
pub mod nets;
pub mod perf;
pub mod replay;
pub mod space;
pub mod state;
pub mod toy;

pub use agent::{Agent, UpdateGradients, UpdateStats};
pub use burn::tensor::Device;
pub use config::{CriticInput, CriticReduction, LrSchedule, ParamHeads, PasacConfig};
pub use env::{
    Environment, StepOutcome, TrainError, TrainEvent, TrainOutcome, TrainSummary, evaluate, train,
    train_shared,
};
pub use error::{AgentError, CheckpointError, ConfigError, DataError, SpaceError};
pub use replay::{ReplayBuffer, Transition};
pub use space::{Bound, HybridAction, HybridActionSpace};
