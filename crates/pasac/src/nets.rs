//! The networks: the tanh-Gaussian actor, the soft Q networks (two by default, the paper's twin;
//! however many, fused into one batched pass) and the state-value network V (and its target).
//!
//! Parameters live as burn [`Module`]s on the agent's plain (non-autodiff) device; an update
//! lifts them onto the autodiff device for one backward pass (see [`Agent`](crate::Agent)).
//! Weights are stored `[in, out]` (burn's convention; PyTorch's is `[out, in]`) and initialised
//! as PyTorch's `nn.Linear`: weights and biases uniform in `±1/sqrt(fan_in)`.

use burn::module::{Module, Param, ParamId};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData, module::linear};
use rand::Rng;
use rand_chacha::ChaCha12Rng;

fn uniform(rng: &mut ChaCha12Rng, n: usize, bound: f32) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-bound..bound)).collect()
}

/// One fully connected layer, `y = x W + b`, `W` of shape `[in, out]`.
#[derive(Module, Debug)]
pub struct Dense {
    /// `[in, out]` weights.
    pub weight: Param<Tensor<2>>,
    /// `[out]` bias.
    pub bias: Param<Tensor<1>>,
}

impl Dense {
    /// A layer initialised like PyTorch's `nn.Linear` from `rng`.
    pub fn new(d_in: usize, d_out: usize, rng: &mut ChaCha12Rng, device: &Device) -> Self {
        let k = 1.0 / (d_in as f32).sqrt();
        let w = uniform(rng, d_in * d_out, k);
        let b = uniform(rng, d_out, k);
        Self {
            weight: Param::from_tensor(Tensor::from_data(
                TensorData::new(w, [d_in, d_out]),
                device,
            )),
            bias: Param::from_tensor(Tensor::from_data(TensorData::new(b, [d_out]), device)),
        }
    }
}

/// A multilayer perceptron: ReLU after every layer but the last.
#[derive(Module, Debug)]
pub struct Mlp {
    /// The layers, input first.
    pub layers: Vec<Dense>,
}

/// The tensors of one layer: weight and bias (on whichever device the pass runs).
pub type LayerTensors<const W: usize, const B: usize> = (Tensor<W>, Tensor<B>);

impl Mlp {
    /// An MLP `d_in -> hidden... -> d_out`.
    pub fn new(
        d_in: usize,
        hidden: &[usize],
        d_out: usize,
        rng: &mut ChaCha12Rng,
        device: &Device,
    ) -> Self {
        let mut dims = vec![d_in];
        dims.extend_from_slice(hidden);
        dims.push(d_out);
        let layers = dims
            .windows(2)
            .map(|w| Dense::new(w[0], w[1], rng, device))
            .collect();
        Self { layers }
    }

    /// A copy with fresh parameter ids (a target or an average starts as one).
    pub fn copy(&self) -> Self {
        Self {
            layers: self
                .layers
                .iter()
                .map(|l| Dense {
                    weight: Param::from_tensor(l.weight.val()),
                    bias: Param::from_tensor(l.bias.val()),
                })
                .collect(),
        }
    }

    /// `self <- tau * source + (1 - tau) * self`, parameter by parameter (ids kept).
    pub fn polyak_towards(&mut self, source: &Mlp, tau: f32) {
        for (t, s) in self.layers.iter_mut().zip(&source.layers) {
            let w = t.weight.val().mul_scalar(1.0 - tau) + s.weight.val().mul_scalar(tau);
            let b = t.bias.val().mul_scalar(1.0 - tau) + s.bias.val().mul_scalar(tau);
            t.weight = Param::initialized(t.weight.id, w);
            t.bias = Param::initialized(t.bias.id, b);
        }
    }

    /// The layer tensors as they are (plain device, no gradient).
    pub fn tensors(&self) -> Vec<LayerTensors<2, 1>> {
        self.layers
            .iter()
            .map(|l| (l.weight.val(), l.bias.val()))
            .collect()
    }

    /// Output width.
    pub fn d_out(&self) -> usize {
        self.layers.last().map_or(0, |l| l.bias.dims()[0])
    }

    /// Forward pass with the module's own parameters.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.forward_normed(x, false)
    }

    /// [`forward`](Self::forward), with every hidden layer [`layer_norm`]ed when `norm`.
    pub fn forward_normed(&self, x: Tensor<2>, norm: bool) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut x = x;
        for (i, l) in self.layers.iter().enumerate() {
            x = linear(x, l.weight.val(), Some(l.bias.val()));
            if i < last {
                x = relu(if norm { layer_norm(x) } else { x });
            }
        }
        x
    }
}

/// Forward pass of an MLP given its layer tensors (e.g. lifted onto the autodiff device).
pub fn mlp_forward(layers: &[LayerTensors<2, 1>], x: Tensor<2>) -> Tensor<2> {
    mlp_forward_normed(layers, x, false)
}

/// [`mlp_forward`], with every hidden layer [`layer_norm`]ed before its ReLU when `norm`.
pub fn mlp_forward_normed(layers: &[LayerTensors<2, 1>], x: Tensor<2>, norm: bool) -> Tensor<2> {
    let last = layers.len() - 1;
    let mut x = x;
    for (i, (w, b)) in layers.iter().enumerate() {
        x = linear(x, w.clone(), Some(b.clone()));
        if i < last {
            x = relu(if norm { layer_norm(x) } else { x });
        }
    }
    x
}

/// The variance floor of [`layer_norm`] (PyTorch's `nn.LayerNorm` default).
pub const LAYER_NORM_EPS: f32 = 1e-5;

/// Layer normalisation without a gain or shift: each row of the last axis less its mean, over
/// `sqrt(variance + 1e-5)` (the biased variance, as PyTorch's `nn.LayerNorm`).
pub fn layer_norm<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let mean = x.clone().mean_dim(D - 1);
    let centred = x - mean;
    let var = centred.clone().square().mean_dim(D - 1);
    centred / var.add_scalar(LAYER_NORM_EPS).sqrt()
}

/// `n` layers of the same shape stacked on a leading axis: `[n, in, out]` weights, `[n, 1, out]`
/// biases, applied to every soft Q network of the ensemble in one batched matrix product.
#[derive(Module, Debug)]
pub struct StackedDense {
    /// `[n, in, out]` weights.
    pub weight: Param<Tensor<3>>,
    /// `[n, 1, out]` biases.
    pub bias: Param<Tensor<3>>,
}

impl StackedDense {
    /// `n` independently initialised layers, stacked.
    pub fn new(
        n: usize,
        d_in: usize,
        d_out: usize,
        rng: &mut ChaCha12Rng,
        device: &Device,
    ) -> Self {
        let k = 1.0 / (d_in as f32).sqrt();
        // Same draw order as `n` `Dense::new` calls: Q1's weight and bias, then Q2's, ...
        let (mut w, mut b) = (Vec::with_capacity(n * d_in * d_out), Vec::new());
        for _ in 0..n {
            w.extend(uniform(rng, d_in * d_out, k));
            b.extend(uniform(rng, d_out, k));
        }
        Self {
            weight: Param::from_tensor(Tensor::from_data(
                TensorData::new(w, [n, d_in, d_out]),
                device,
            )),
            bias: Param::from_tensor(Tensor::from_data(TensorData::new(b, [n, 1, d_out]), device)),
        }
    }
}

/// The soft Q networks `Q_i : (s, a) -> R`, fused: every layer is one batched product over all of
/// them, so the ensemble costs the per-op overhead of one network. Two (the paper's twin) unless
/// [`PasacConfig::critics`](crate::PasacConfig::critics) asks for more.
#[derive(Module, Debug)]
pub struct QEnsemble {
    /// The stacked layers, input first.
    pub layers: Vec<StackedDense>,
}

impl QEnsemble {
    /// `n` MLPs `d_in -> hidden... -> 1`.
    pub fn new(
        n: usize,
        d_in: usize,
        hidden: &[usize],
        rng: &mut ChaCha12Rng,
        device: &Device,
    ) -> Self {
        let mut dims = vec![d_in];
        dims.extend_from_slice(hidden);
        dims.push(1);
        let layers = dims
            .windows(2)
            .map(|w| StackedDense::new(n, w[0], w[1], rng, device))
            .collect();
        Self { layers }
    }

    /// The number of Q networks.
    pub fn len(&self) -> usize {
        self.layers.first().map_or(0, |l| l.weight.dims()[0])
    }

    /// Whether the ensemble holds no network (never, for one built by [`new`](Self::new) with
    /// `n >= 1`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The layer tensors as they are.
    pub fn tensors(&self) -> Vec<LayerTensors<3, 3>> {
        self.layers
            .iter()
            .map(|l| (l.weight.val(), l.bias.val()))
            .collect()
    }

    /// `[n, batch, 1]`: every Q of the `[batch, in]` input, hidden layers [`layer_norm`]ed when
    /// `norm`.
    pub fn forward(&self, x: Tensor<2>, norm: bool) -> Tensor<3> {
        ensemble_forward(&self.tensors(), x, norm)
    }
}

/// Forward pass of the Q ensemble given its layer tensors: `[batch, in]` in, `[n, batch, 1]` out;
/// every hidden layer [`layer_norm`]ed before its ReLU when `norm`.
pub fn ensemble_forward(layers: &[LayerTensors<3, 3>], x: Tensor<2>, norm: bool) -> Tensor<3> {
    let last = layers.len() - 1;
    // [1, B, in] @ [n, in, h] broadcasts over the leading axis.
    let mut x: Tensor<3> = x.unsqueeze();
    for (i, (w, b)) in layers.iter().enumerate() {
        x = x.matmul(w.clone()) + b.clone();
        if i < last {
            x = relu(if norm { layer_norm(x) } else { x });
        }
    }
    x
}

/// The sizes [`Networks::new`] builds and [`Networks::param_count`] counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NetworkSizes<'a> {
    /// Observation width.
    pub obs_dim: usize,
    /// Means the actor emits (and as many log stds): the action space's actor output width,
    /// unless [`ParamHeads::Coded`](crate::ParamHeads::Coded) ties them.
    pub actor_dim: usize,
    /// Action inputs of the critics: the actor output width, unless
    /// [`CriticInput::ExecutedCode`](crate::CriticInput::ExecutedCode) narrows them.
    pub critic_act_dim: usize,
    /// Hidden layer widths of every network.
    pub hidden: &'a [usize],
    /// The number of soft Q networks.
    pub critics: usize,
    /// Whether to keep an averaged actor.
    pub actor_average: bool,
}

/// Everything the agent trains or tracks, as one module: what a checkpoint records.
#[derive(Module, Debug)]
pub struct Networks {
    /// Actor: observation -> `[mean | raw log std]`, each `actor_output_dim` wide.
    pub actor: Mlp,
    /// The soft Q networks on `[observation | actor output]` (or its executed view).
    pub critic: QEnsemble,
    /// State-value network V.
    pub value: Mlp,
    /// Target V, a Polyak average of V.
    pub value_target: Mlp,
    /// A Polyak average of the actor, the network of the greedy policy, when
    /// [`PasacConfig::actor_average_tau`](crate::PasacConfig::actor_average_tau) is set.
    pub actor_average: Option<Mlp>,
}

impl Networks {
    /// Fresh networks of the given sizes; the target V starts as a copy of V (Algorithm 1:
    /// `psi_hat <- psi`), and the averaged actor, when `sizes` asks for one, as a copy of the
    /// actor.
    pub fn new(sizes: &NetworkSizes<'_>, rng: &mut ChaCha12Rng, device: &Device) -> Self {
        let (o, h) = (sizes.obs_dim, sizes.hidden);
        let actor = Mlp::new(o, h, 2 * sizes.actor_dim, rng, device);
        let critic = QEnsemble::new(sizes.critics, o + sizes.critic_act_dim, h, rng, device);
        let value = Mlp::new(o, h, 1, rng, device);
        let value_target = value.copy();
        let actor_average = sizes.actor_average.then(|| actor.copy());
        let mut nets = Self {
            actor,
            critic,
            value,
            value_target,
            actor_average,
        };
        nets.renumber();
        nets
    }

    /// How many `f32` parameters [`new`](Self::new) allocates for these sizes, or `None` when
    /// the count overflows `usize`: what a checkpoint's header is checked against before
    /// anything is allocated.
    pub fn param_count(sizes: &NetworkSizes<'_>) -> Option<usize> {
        let NetworkSizes {
            obs_dim,
            actor_dim,
            critic_act_dim,
            hidden,
            critics,
            actor_average,
        } = *sizes;
        fn mlp(d_in: usize, hidden: &[usize], d_out: usize) -> Option<usize> {
            let mut dims = vec![d_in];
            dims.extend_from_slice(hidden);
            dims.push(d_out);
            dims.windows(2).try_fold(0usize, |acc, w| {
                w[0].checked_mul(w[1])?.checked_add(w[1])?.checked_add(acc)
            })
        }
        let actor = mlp(obs_dim, hidden, actor_dim.checked_mul(2)?)?;
        let critic = mlp(obs_dim.checked_add(critic_act_dim)?, hidden, 1)?.checked_mul(critics)?;
        let value = mlp(obs_dim, hidden, 1)?.checked_mul(2)?; // V and its target
        let average = if actor_average { actor } else { 0 };
        actor
            .checked_add(critic)?
            .checked_add(value)?
            .checked_add(average)
    }

    /// The shape of every parameter tensor, network by network, layer by layer, weight then bias.
    pub fn shapes(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        for m in [&self.actor] {
            for (w, b) in m.tensors() {
                out.push(w.dims().to_vec());
                out.push(b.dims().to_vec());
            }
        }
        for (w, b) in self.critic.tensors() {
            out.push(w.dims().to_vec());
            out.push(b.dims().to_vec());
        }
        for m in [&self.value, &self.value_target]
            .into_iter()
            .chain(&self.actor_average)
        {
            for (w, b) in m.tensors() {
                out.push(w.dims().to_vec());
                out.push(b.dims().to_vec());
            }
        }
        out
    }

    /// The name of the first network holding a NaN or infinite parameter, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        fn finite<const D: usize>(t: Tensor<D>) -> bool {
            t.into_data()
                .as_slice::<f32>()
                .is_ok_and(|v| v.iter().all(|x| x.is_finite()))
        }
        let mlp_ok = |m: &Mlp| m.tensors().into_iter().all(|(w, b)| finite(w) && finite(b));
        if !mlp_ok(&self.actor) {
            return Some("actor");
        }
        if !self
            .critic
            .tensors()
            .into_iter()
            .all(|(w, b)| finite(w) && finite(b))
        {
            return Some("critic");
        }
        if !mlp_ok(&self.value) {
            return Some("value");
        }
        if !mlp_ok(&self.value_target) {
            return Some("target value");
        }
        if self.actor_average.as_ref().is_some_and(|m| !mlp_ok(m)) {
            return Some("averaged actor");
        }
        None
    }

    /// Gives the parameters the ids 1, 2, ... in declaration order, so that two agents built
    /// alike record byte-identical checkpoints (burn's fresh ids are process-global).
    pub(crate) fn renumber(&mut self) {
        fn set<const D: usize>(p: &mut Param<Tensor<D>>, next: &mut u64) {
            *p = Param::initialized(ParamId::from(*next), p.val());
            *next += 1;
        }
        let mut next = 1;
        for mlp in [&mut self.actor] {
            for l in &mut mlp.layers {
                set(&mut l.weight, &mut next);
                set(&mut l.bias, &mut next);
            }
        }
        for l in &mut self.critic.layers {
            set(&mut l.weight, &mut next);
            set(&mut l.bias, &mut next);
        }
        // The averaged actor last, so that networks without one keep the ids they had before
        // it existed.
        for mlp in [&mut self.value, &mut self.value_target]
            .into_iter()
            .chain(&mut self.actor_average)
        {
            for l in &mut mlp.layers {
                set(&mut l.weight, &mut next);
                set(&mut l.bias, &mut next);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn sizes(critic_act_dim: usize, critics: usize, actor_average: bool) -> NetworkSizes<'static> {
        NetworkSizes {
            obs_dim: 3,
            actor_dim: 5,
            critic_act_dim,
            hidden: &[7, 4],
            critics,
            actor_average,
        }
    }

    #[test]
    fn layer_norm_and_a_normed_critic_match_their_values_by_hand() {
        let device = crate::backend::device("default").expect("a CPU backend");
        let t = |v: Vec<f32>, shape: Vec<usize>| {
            Tensor::<3>::from_data(TensorData::new(v, shape), &device)
        };
        // [1, 2, 3, 4]: mean 2.5, biased variance 1.25, so (x - 2.5) / sqrt(1.25 + 1e-5).
        let x = Tensor::<2>::from_data(
            TensorData::new(vec![1.0f32, 2.0, 3.0, 4.0], [1, 4]),
            &device,
        );
        let got = layer_norm(x).into_data().try_to_vec::<f32>().unwrap();
        let s = (1.25f32 + 1e-5).sqrt();
        for (g, want) in got.iter().zip([-1.5 / s, -0.5 / s, 0.5 / s, 1.5 / s]) {
            assert!((g - want).abs() < 1e-6, "{got:?}");
        }
        // One Q, 2 -> 3 -> 1: on x = [1, 0] the hidden pre-activations are [1, 2, 3]; plain,
        // relu keeps them and the output is 1 + 2 + 2 * 3 + 0.5 = 9.5; normed, they become
        // [-1, 0, 1] / sqrt(2/3 + 1e-5) and only the third passes: 0.5 + 2 / sqrt(2/3 + 1e-5).
        let layers = vec![
            (
                t(vec![1.0, 2.0, 3.0, 0.0, 0.0, 0.0], vec![1, 2, 3]),
                t(vec![0.0; 3], vec![1, 1, 3]),
            ),
            (
                t(vec![1.0, 1.0, 2.0], vec![1, 3, 1]),
                t(vec![0.5], vec![1, 1, 1]),
            ),
        ];
        let x = || Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 0.0], [1, 2]), &device);
        let q = |norm| {
            ensemble_forward(&layers, x(), norm)
                .into_data()
                .try_to_vec::<f32>()
                .unwrap()[0]
        };
        assert!((q(false) - 9.5).abs() < 1e-6, "{}", q(false));
        let want = 0.5 + 2.0 / (2.0f32 / 3.0 + 1e-5).sqrt();
        assert!((q(true) - want).abs() < 1e-5, "{} against {want}", q(true));
    }

    #[test]
    fn param_count_is_what_new_allocates() {
        let device = crate::backend::device("default").expect("a CPU backend");
        let mut rng = ChaCha12Rng::seed_from_u64(0);
        let allocated = |nets: &Networks| -> usize {
            nets.actor
                .tensors()
                .into_iter()
                .chain(nets.value.tensors())
                .chain(nets.value_target.tensors())
                .chain(nets.actor_average.iter().flat_map(Mlp::tensors))
                .map(|(w, b)| w.shape().num_elements() + b.shape().num_elements())
                .chain(
                    nets.critic
                        .tensors()
                        .into_iter()
                        .map(|(w, b)| w.shape().num_elements() + b.shape().num_elements()),
                )
                .sum()
        };
        // By hand: actor 3*7+7 + 7*4+4 + 4*10+10 = 110; one Q 8*7+7 + 7*4+4 + 4+1 = 100;
        // one V 3*7+7 + 7*4+4 + 4+1 = 65. 110 + 2*100 + 2*65 = 440.
        let nets = Networks::new(&sizes(5, 2, false), &mut rng, &device);
        assert_eq!(Networks::param_count(&sizes(5, 2, false)), Some(440));
        assert_eq!(allocated(&nets), 440);
        assert_eq!(nets.critic.len(), 2);
        let huge = NetworkSizes {
            hidden: &[usize::MAX],
            ..sizes(5, 2, false)
        };
        assert_eq!(Networks::param_count(&huge), None);
        // A critic on 2 action inputs instead of 5: 3 fewer first-layer rows of 7, twice.
        assert_eq!(
            Networks::param_count(&sizes(2, 2, false)),
            Some(440 - 2 * 3 * 7)
        );
        // An averaged actor adds one actor's 110.
        assert_eq!(Networks::param_count(&sizes(5, 2, true)), Some(440 + 110));
        let averaged = Networks::new(&sizes(5, 2, true), &mut rng, &device);
        assert_eq!(allocated(&averaged), 440 + 110);
        assert_eq!(averaged.shapes().len(), nets.shapes().len() + 6);
        // Five critics add three Qs of 100.
        let five = Networks::new(&sizes(5, 5, false), &mut rng, &device);
        assert_eq!(Networks::param_count(&sizes(5, 5, false)), Some(440 + 300));
        assert_eq!(allocated(&five), 440 + 300);
        assert_eq!(five.critic.len(), 5);
        assert_eq!(five.shapes()[6], vec![5, 8, 7]);
        assert_eq!(nets.first_non_finite(), None);
    }
}
