//! The networks: the tanh-Gaussian actor, the twin soft Q networks (fused into one batched
//! pass) and the state-value network V (and its target).
//!
//! Parameters live as burn [`Module`]s on the agent's plain (non-autodiff) device; an update
//! lifts them onto the autodiff device for one backward pass (see [`Agent`](crate::Agent)).
//! Weights are stored `[in, out]` (burn's convention; PyTorch's is `[out, in]`) and initialised
//! as PyTorch's `nn.Linear`: weights and biases uniform in `±1/sqrt(fan_in)`.

use burn::module::{Module, Param, ParamId};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData, module::linear};
use rand::{Rng, rngs::StdRng};

fn uniform(rng: &mut StdRng, n: usize, bound: f32) -> Vec<f32> {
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
    pub fn new(d_in: usize, d_out: usize, rng: &mut StdRng, device: &Device) -> Self {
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
        rng: &mut StdRng,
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
        let last = self.layers.len() - 1;
        let mut x = x;
        for (i, l) in self.layers.iter().enumerate() {
            x = linear(x, l.weight.val(), Some(l.bias.val()));
            if i < last {
                x = relu(x);
            }
        }
        x
    }
}

/// Forward pass of an MLP given its layer tensors (e.g. lifted onto the autodiff device).
pub fn mlp_forward(layers: &[LayerTensors<2, 1>], x: Tensor<2>) -> Tensor<2> {
    let last = layers.len() - 1;
    let mut x = x;
    for (i, (w, b)) in layers.iter().enumerate() {
        x = linear(x, w.clone(), Some(b.clone()));
        if i < last {
            x = relu(x);
        }
    }
    x
}

/// Two layers of the same shape stacked on a leading axis: `[2, in, out]` weights, `[2, 1, out]`
/// biases, applied to both halves of the twin critic in one batched matrix product.
#[derive(Module, Debug)]
pub struct TwinDense {
    /// `[2, in, out]` weights.
    pub weight: Param<Tensor<3>>,
    /// `[2, 1, out]` biases.
    pub bias: Param<Tensor<3>>,
}

impl TwinDense {
    /// Two independently initialised layers, stacked.
    pub fn new(d_in: usize, d_out: usize, rng: &mut StdRng, device: &Device) -> Self {
        let k = 1.0 / (d_in as f32).sqrt();
        // Same draw order as two `Dense::new` calls: Q1's weight and bias, then Q2's.
        let (mut w, mut b) = (Vec::with_capacity(2 * d_in * d_out), Vec::new());
        for _ in 0..2 {
            w.extend(uniform(rng, d_in * d_out, k));
            b.extend(uniform(rng, d_out, k));
        }
        Self {
            weight: Param::from_tensor(Tensor::from_data(
                TensorData::new(w, [2, d_in, d_out]),
                device,
            )),
            bias: Param::from_tensor(Tensor::from_data(TensorData::new(b, [2, 1, d_out]), device)),
        }
    }
}

/// The twin soft Q networks `Q1, Q2 : (s, a) -> R`, fused: every layer is one batched product
/// over both networks, so the pair costs the per-op overhead of one.
#[derive(Module, Debug)]
pub struct TwinQ {
    /// The stacked layers, input first.
    pub layers: Vec<TwinDense>,
}

impl TwinQ {
    /// Twin MLPs `d_in -> hidden... -> 1`.
    pub fn new(d_in: usize, hidden: &[usize], rng: &mut StdRng, device: &Device) -> Self {
        let mut dims = vec![d_in];
        dims.extend_from_slice(hidden);
        dims.push(1);
        let layers = dims
            .windows(2)
            .map(|w| TwinDense::new(w[0], w[1], rng, device))
            .collect();
        Self { layers }
    }

    /// The layer tensors as they are.
    pub fn tensors(&self) -> Vec<LayerTensors<3, 3>> {
        self.layers
            .iter()
            .map(|l| (l.weight.val(), l.bias.val()))
            .collect()
    }

    /// `[2, batch, 1]`: Q1 and Q2 of the `[batch, in]` input.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<3> {
        twin_forward(&self.tensors(), x)
    }
}

/// Forward pass of the twin critic given its layer tensors: `[batch, in]` in, `[2, batch, 1]` out.
pub fn twin_forward(layers: &[LayerTensors<3, 3>], x: Tensor<2>) -> Tensor<3> {
    let last = layers.len() - 1;
    // [1, B, in] @ [2, in, h] broadcasts over the leading axis.
    let mut x: Tensor<3> = x.unsqueeze();
    for (i, (w, b)) in layers.iter().enumerate() {
        x = x.matmul(w.clone()) + b.clone();
        if i < last {
            x = relu(x);
        }
    }
    x
}

/// Everything the agent trains or tracks, as one module: what a checkpoint records.
#[derive(Module, Debug)]
pub struct Networks {
    /// Actor: observation -> `[mean | raw log std]`, each `actor_output_dim` wide.
    pub actor: Mlp,
    /// Twin soft Q networks on `[observation | actor output]`.
    pub critic: TwinQ,
    /// State-value network V.
    pub value: Mlp,
    /// Target V, a Polyak average of V.
    pub value_target: Mlp,
}

impl Networks {
    /// Fresh networks for `obs_dim` observations and `act_dim` actor outputs; the target V starts
    /// as a copy of V (Algorithm 1: `psi_hat <- psi`).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        rng: &mut StdRng,
        device: &Device,
    ) -> Self {
        let actor = Mlp::new(obs_dim, hidden, 2 * act_dim, rng, device);
        let critic = TwinQ::new(obs_dim + act_dim, hidden, rng, device);
        let value = Mlp::new(obs_dim, hidden, 1, rng, device);
        let value_target = Mlp {
            layers: value
                .layers
                .iter()
                .map(|l| Dense {
                    weight: Param::from_tensor(l.weight.val()),
                    bias: Param::from_tensor(l.bias.val()),
                })
                .collect(),
        };
        let mut nets = Self {
            actor,
            critic,
            value,
            value_target,
        };
        nets.renumber();
        nets
    }

    /// Gives the parameters the ids 1, 2, ... in declaration order, so that two agents built
    /// alike record byte-identical checkpoints (burn's fresh ids are process-global).
    fn renumber(&mut self) {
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
        for mlp in [&mut self.value, &mut self.value_target] {
            for l in &mut mlp.layers {
                set(&mut l.weight, &mut next);
                set(&mut l.bias, &mut next);
            }
        }
    }
}
