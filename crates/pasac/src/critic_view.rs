//! The action as the twin Q networks see it under [`CriticInput::Executed`] and
//! [`CriticInput::ExecutedCode`]: only the executed discrete action and its own parameters, with
//! a straight-through gradient into the weights for the actor's loss.

use std::ops::Range;

use burn::tensor::activation::softmax;
use burn::tensor::{Device, Tensor, TensorData};

use crate::config::CriticInput;
use crate::space::HybridActionSpace;

/// Index of the largest value, lowest index on ties (the rule of
/// [`HybridActionSpace::decode_into`]).
fn argmax(w: &[f32]) -> usize {
    let mut best = 0;
    for (k, &v) in w.iter().enumerate() {
        if v > w[best] {
            best = k;
        }
    }
    best
}

/// The width of the action part of the critics' input under `input`.
pub(crate) fn critic_action_dim(input: CriticInput, space: &HybridActionSpace) -> usize {
    match input {
        CriticInput::Weights | CriticInput::Executed => space.actor_output_dim(),
        CriticInput::ExecutedCode => {
            let code = space
                .action_codes()
                .and_then(|c| c.first())
                .map_or(space.num_discrete(), Vec::len);
            space.num_shared() + space.max_params_per_action() + code
        }
    }
}

/// How [`CriticInput::ExecutedCode`] lays the executed action out.
struct Compact {
    /// Slots for the executed action's own parameters (the most any action owns).
    slots: usize,
    /// `None` when every action owns exactly `slots` parameters, so that the own parameters
    /// reshape to `[batch, k, slots]`; otherwise `[k, nc - ns]` (1 where own-parameter column
    /// `j` belongs to action `k`) and `[nc - ns, slots]` (1 where column `j` is its owner's
    /// `i`-th parameter).
    gate_place: Option<(Tensor<2>, Tensor<2>)>,
    /// Row-major `[k, width]` codes, `None`: the one-hot.
    codes: Option<(Vec<f32>, usize, Tensor<2>)>,
}

/// What [`CriticInput::Executed`] keeps: the full-width gating of every parameter column.
struct Gated {
    /// For every continuous column, the discrete action owning it (`None`: a shared parameter).
    owner: Vec<Option<usize>>,
    /// `[k, nc]`: 1 where column `j` is a parameter of action `k`.
    gate: Tensor<2>,
    /// `[1, nc]`: 1 on the shared parameters' columns.
    shared: Tensor<2>,
}

/// The layout of one of the two executed views.
enum Layout {
    /// [`CriticInput::Executed`].
    Gated(Box<Gated>),
    /// [`CriticInput::ExecutedCode`]: nothing `K x nc` is built, so large discrete sets stay
    /// cheap.
    Compact(Box<Compact>),
}

/// Precomputed layout of the executed-action view for one action space.
pub(crate) struct ExecutedView {
    /// Continuous width `nc`; the weights follow at `nc..nc + k`.
    nc: usize,
    /// Number of discrete actions.
    k: usize,
    /// Number of shared parameters (the first `ns` continuous columns).
    ns: usize,
    /// Where each action's own parameters sit in the continuous vector.
    ranges: Vec<Range<usize>>,
    layout: Layout,
    temperature: f32,
}

fn matrix(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

impl ExecutedView {
    /// The view for `space`, or `None` when `input` asks for the raw actor output.
    pub(crate) fn new(
        input: CriticInput,
        space: &HybridActionSpace,
        temperature: f32,
        device: &Device,
    ) -> Option<Self> {
        if input == CriticInput::Weights {
            return None;
        }
        let (nc, k, ns) = (
            space.num_continuous(),
            space.num_discrete(),
            space.num_shared(),
        );
        let ranges: Vec<Range<usize>> = (0..k).map(|a| space.param_range(a)).collect();
        let layout = if input == CriticInput::Executed {
            let mut owner = vec![None; nc];
            let mut gate = vec![0.0f32; k * nc];
            for (a, r) in ranges.iter().enumerate() {
                for j in r.clone() {
                    owner[j] = Some(a);
                    gate[a * nc + j] = 1.0;
                }
            }
            let shared: Vec<f32> = owner
                .iter()
                .map(|o| if o.is_none() { 1.0 } else { 0.0 })
                .collect();
            Layout::Gated(Box::new(Gated {
                owner,
                gate: matrix(gate, k, nc, device),
                shared: matrix(shared, 1, nc, device),
            }))
        } else {
            let slots = space.max_params_per_action();
            let uniform = ranges.iter().all(|r| r.len() == slots);
            let own = nc - ns;
            let gate_place = if uniform {
                None
            } else {
                let mut g = vec![0.0f32; k * own];
                let mut p = vec![0.0f32; own * slots];
                for (a, r) in ranges.iter().enumerate() {
                    for (i, j) in r.clone().enumerate() {
                        g[a * own + (j - ns)] = 1.0;
                        p[(j - ns) * slots + i] = 1.0;
                    }
                }
                Some((matrix(g, k, own, device), matrix(p, own, slots, device)))
            };
            let codes = space.action_codes().map(|rows| {
                let width = rows[0].len();
                let flat: Vec<f32> = rows.iter().flatten().copied().collect();
                let t = matrix(flat.clone(), k, width, device);
                (flat, width, t)
            });
            Layout::Compact(Box::new(Compact {
                slots,
                gate_place,
                codes,
            }))
        };
        Some(Self {
            nc,
            k,
            ns,
            ranges,
            layout,
            temperature,
        })
    }

    /// Appends the executed view of one actor-output row (`[continuous | weights]`, `nc + k`
    /// wide) to `out`. No gradient is needed for stored actions, so this is plain host
    /// arithmetic.
    pub(crate) fn apply_host(&self, row: &[f32], out: &mut Vec<f32>) {
        let (cont, w) = row.split_at(self.nc);
        let best = argmax(w);
        match &self.layout {
            Layout::Gated(g) => {
                out.extend(
                    cont.iter()
                        .zip(&g.owner)
                        .map(|(&x, o)| if o.is_some_and(|a| a != best) { 0.0 } else { x }),
                );
                out.extend((0..self.k).map(|a| if a == best { 1.0 } else { 0.0 }));
            }
            Layout::Compact(c) => {
                out.extend_from_slice(&cont[..self.ns]);
                let own = &cont[self.ranges[best].clone()];
                out.extend_from_slice(own);
                out.extend(std::iter::repeat_n(0.0, c.slots - own.len()));
                match &c.codes {
                    Some((flat, width, _)) => {
                        out.extend_from_slice(&flat[best * width..(best + 1) * width]);
                    }
                    None => out.extend((0..self.k).map(|a| if a == best { 1.0 } else { 0.0 })),
                }
            }
        }
    }

    /// The executed view of fresh actor outputs `u` (`[batch, nc + k]`, on the autodiff device):
    /// the same values as [`apply_host`](Self::apply_host) going forward, and going backward the
    /// gradient of `softmax(weights / temperature)` in place of the one-hot's (zero almost
    /// everywhere), through the one-hot, the parameter gates and the code.
    pub(crate) fn apply(&self, u: Tensor<2>) -> Tensor<2> {
        let [bsz, d] = u.dims();
        let host = u
            .clone()
            .inner()
            .into_data()
            .try_into_vec::<f32>()
            .expect("f32 actions");
        let mut hard = vec![0.0f32; bsz * self.k];
        for (row, out) in host.chunks_exact(d).zip(hard.chunks_exact_mut(self.k)) {
            out[argmax(&row[self.nc..])] = 1.0;
        }
        let device = u.device();
        let hard = Tensor::<2>::from_data(TensorData::new(hard, [bsz, self.k]), &device);
        let soft = softmax(
            u.clone()
                .narrow(1, self.nc, self.k)
                .div_scalar(self.temperature),
            1,
        );
        // Forward: hard. Backward: d soft.
        let onehot = soft.clone() - soft.detach() + hard;
        let c = match &self.layout {
            Layout::Compact(c) => c,
            Layout::Gated(g) => {
                if self.nc == 0 {
                    return onehot;
                }
                let gate = onehot.clone().matmul(g.gate.clone().to_device(&device))
                    + g.shared.clone().to_device(&device);
                let cont = u.narrow(1, 0, self.nc) * gate;
                return Tensor::cat(vec![cont, onehot], 1);
            }
        };
        let mut parts = Vec::with_capacity(3);
        if self.ns > 0 {
            parts.push(u.clone().narrow(1, 0, self.ns));
        }
        if c.slots > 0 {
            let own = u.narrow(1, self.ns, self.nc - self.ns);
            let packed = match &c.gate_place {
                Some((gate, place)) => {
                    let gated = own * onehot.clone().matmul(gate.clone().to_device(&device));
                    gated.matmul(place.clone().to_device(&device))
                }
                None => (own.reshape([bsz, self.k, c.slots])
                    * onehot.clone().unsqueeze_dim::<3>(2))
                .sum_dim(1)
                .reshape([bsz, c.slots]),
            };
            parts.push(packed);
        }
        parts.push(match &c.codes {
            Some((_, _, table)) => onehot.matmul(table.clone().to_device(&device)),
            None => onehot,
        });
        Tensor::cat(parts, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Bound;

    fn space() -> HybridActionSpace {
        // One shared parameter, then actions 0 (one parameter), 1 (none), 2 (two).
        HybridActionSpace::new(
            3,
            vec![Bound::new(-1.0, 1.0)],
            vec![
                vec![Bound::new(-1.0, 1.0)],
                vec![],
                vec![Bound::new(-1.0, 1.0), Bound::new(-1.0, 1.0)],
            ],
        )
        .unwrap()
    }

    #[test]
    fn host_view_keeps_only_the_executed_actions_parameters() {
        let device = crate::backend::device("default").unwrap();
        let view = ExecutedView::new(CriticInput::Executed, &space(), 1.0, &device).unwrap();
        // [shared, a0, a2, a2 | w0, w1, w2]; action 2 wins, then action 0 wins, then a tie
        // between 0 and 1 goes to 0 (decode_into's rule).
        let rows = vec![
            0.5, 0.1, 0.2, 0.3, -0.4, 0.0, 0.9, //
            0.5, 0.1, 0.2, 0.3, 0.7, 0.0, -0.9, //
            0.5, 0.1, 0.2, 0.3, 0.7, 0.7, -0.9,
        ];
        let mut out = Vec::new();
        for row in rows.chunks_exact(7) {
            view.apply_host(row, &mut out);
        }
        let expected = [
            0.5, 0.0, 0.2, 0.3, 0.0, 0.0, 1.0, //
            0.5, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, //
            0.5, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0,
        ];
        assert_eq!(out, expected);
    }

    #[test]
    fn weights_input_has_no_view() {
        let device = crate::backend::device("default").unwrap();
        assert!(ExecutedView::new(CriticInput::Weights, &space(), 1.0, &device).is_none());
    }

    #[test]
    fn straight_through_forward_is_the_host_view_and_backward_is_the_softmax_gradient() {
        let device = crate::backend::device("default").unwrap();
        let temperature = 0.5;
        let view =
            ExecutedView::new(CriticInput::Executed, &space(), temperature, &device).unwrap();
        let row = [0.5f32, 0.1, 0.2, 0.3, -0.4, 0.0, 0.9];
        // Loss = c . out with c = 1 on the continuous part and [1, 2, 3] on the one-hot. The
        // continuous gradient is c times the gate: 1 for the shared parameter and the executed
        // action's (2), 0 for action 0's. Through the gates each action's parameters add
        // c * u to its one-hot entry's weight, so the one-hot sees c' = [1 + 0.1, 2, 3 + 0.2 +
        // 0.3], and d/dw_i = p_i (c'_i - sum_j c'_j p_j) / T with p = softmax(w / T).
        let c = [1.0f32, 1.0, 1.0, 1.0, 1.0, 2.0, 3.0];
        let (forward, g) = forward_and_grad(&view, &row, &c);
        let mut host = Vec::new();
        view.apply_host(&row, &mut host);
        assert_eq!(forward, host);
        assert_eq!(&g[..4], &[1.0, 0.0, 1.0, 1.0]);
        let want = softmax_grad(&row[4..], &[1.1, 2.0, 3.5], temperature);
        for i in 0..3 {
            assert!(
                (g[4 + i] - want[i]).abs() < 1e-5,
                "w{i}: {} vs {}",
                g[4 + i],
                want[i]
            );
        }
    }

    /// `softmax(w / t)` and the gradient `p_i (g_i - sum_j p_j g_j) / t` it passes to the weights
    /// when the one-hot entries receive `g` (worked out by hand for the straight-through tests).
    fn softmax_grad(w: &[f32], g: &[f32], t: f32) -> Vec<f32> {
        let z: f32 = w.iter().map(|v| (v / t).exp()).sum();
        let p: Vec<f32> = w.iter().map(|v| (v / t).exp() / z).collect();
        let gbar: f32 = p.iter().zip(g).map(|(p, g)| p * g).sum();
        p.iter().zip(g).map(|(p, g)| p * (g - gbar) / t).collect()
    }

    /// Forward values and input gradient of `sum(c * view.apply(row))`.
    fn forward_and_grad(view: &ExecutedView, row: &[f32], c: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let device = crate::backend::device("default").unwrap();
        let u = Tensor::<2>::from_data(TensorData::new(row.to_vec(), [1, row.len()]), &device)
            .autodiff()
            .require_grad();
        let out = view.apply(u.clone());
        let forward = out
            .clone()
            .inner()
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        let c =
            Tensor::<2>::from_data(TensorData::new(c.to_vec(), [1, c.len()]), &device).autodiff();
        let grads = (out * c).sum().backward();
        let g = u
            .grad(&grads)
            .unwrap()
            .into_data()
            .try_into_vec::<f32>()
            .unwrap();
        (forward, g)
    }

    fn coded(space: HybridActionSpace) -> HybridActionSpace {
        space
            .with_action_codes(vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]])
            .unwrap()
    }

    #[test]
    fn compact_host_view_packs_the_executed_parameters_and_its_code() {
        let device = crate::backend::device("default").unwrap();
        // [shared, a0, a2, a2 | w0, w1, w2]: action 2 wins, then action 0, then a tie (to 0).
        let rows = [
            0.5, 0.1, 0.2, 0.3, -0.4, 0.0, 0.9, //
            0.5, 0.1, 0.2, 0.3, 0.7, 0.0, -0.9, //
            0.5, 0.1, 0.2, 0.3, 0.7, 0.7, -0.9,
        ];
        // [shared | two slots (action 2 owns the most) | code].
        let view =
            ExecutedView::new(CriticInput::ExecutedCode, &coded(space()), 1.0, &device).unwrap();
        let mut out = Vec::new();
        for row in rows.chunks_exact(7) {
            view.apply_host(row, &mut out);
        }
        let expected = [
            0.5, 0.2, 0.3, 1.0, 1.0, //
            0.5, 0.1, 0.0, 1.0, 0.0, //
            0.5, 0.1, 0.0, 1.0, 0.0,
        ];
        assert_eq!(out, expected);
        assert_eq!(
            critic_action_dim(CriticInput::ExecutedCode, &coded(space())),
            5
        );
        // Without codes the one-hot stands in for the code.
        let view = ExecutedView::new(CriticInput::ExecutedCode, &space(), 1.0, &device).unwrap();
        let mut out = Vec::new();
        view.apply_host(&rows[..7], &mut out);
        assert_eq!(out, [0.5, 0.2, 0.3, 0.0, 0.0, 1.0]);
        assert_eq!(critic_action_dim(CriticInput::ExecutedCode, &space()), 6);
        assert_eq!(critic_action_dim(CriticInput::Executed, &space()), 7);
    }

    #[test]
    fn compact_straight_through_matches_the_hand_gradient_with_uneven_parameters() {
        let device = crate::backend::device("default").unwrap();
        let t = 0.5;
        let view =
            ExecutedView::new(CriticInput::ExecutedCode, &coded(space()), t, &device).unwrap();
        let row = [0.5f32, 0.1, 0.2, 0.3, -0.4, 0.0, 0.9];
        // Loss = c . [shared, slot0, slot1, code0, code1].
        let c = [1.0f32, 2.0, 3.0, 4.0, 5.0];
        let (forward, g) = forward_and_grad(&view, &row, &c);
        assert_eq!(forward, [0.5, 0.2, 0.3, 1.0, 1.0]);
        // The shared parameter gets c0; the executed action 2's two parameters the slots' c;
        // action 0's parameter nothing.
        assert_eq!(&g[..4], &[1.0, 0.0, 2.0, 3.0]);
        // One-hot entry k receives sum_i c_slot_i x_(k,i) + code_k . c_code:
        // k = 0: 2 * 0.1 + 4; k = 1: 5; k = 2: 2 * 0.2 + 3 * 0.3 + 4 + 5.
        let want = softmax_grad(&row[4..], &[4.2, 5.0, 10.3], t);
        for i in 0..3 {
            assert!(
                (g[4 + i] - want[i]).abs() < 1e-5,
                "w{i}: {} vs {}",
                g[4 + i],
                want[i]
            );
        }
    }

    #[test]
    fn compact_straight_through_matches_the_hand_gradient_with_one_parameter_each() {
        let device = crate::backend::device("default").unwrap();
        // No shared parameter, one each: the reshape path.
        let space = HybridActionSpace::new(3, vec![], vec![vec![Bound::new(-1.0, 1.0)]; 3])
            .unwrap()
            .with_action_codes(vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]])
            .unwrap();
        let view = ExecutedView::new(CriticInput::ExecutedCode, &space, 1.0, &device).unwrap();
        let row = [0.1f32, -0.6, 0.3, 0.2, 0.8, -0.5];
        let c = [2.0f32, 3.0, -1.0];
        let (forward, g) = forward_and_grad(&view, &row, &c);
        assert_eq!(forward, [-0.6, 0.0, 1.0]);
        assert_eq!(&g[..3], &[0.0, 2.0, 0.0]);
        // k = 0: 2 * 0.1 + 3; k = 1: 2 * (-0.6) - 1; k = 2: 2 * 0.3 + 3 - 1.
        let want = softmax_grad(&row[3..], &[3.2, -2.2, 2.6], 1.0);
        for i in 0..3 {
            assert!(
                (g[3 + i] - want[i]).abs() < 1e-5,
                "w{i}: {} vs {}",
                g[3 + i],
                want[i]
            );
        }
    }

    #[test]
    fn compact_straight_through_matches_the_hand_gradient_with_two_parameters_each() {
        let device = crate::backend::device("default").unwrap();
        // Two actions owning two parameters each, no codes: the reshape path with two slots.
        let b = Bound::new(-1.0, 1.0);
        let space = HybridActionSpace::new(2, vec![], vec![vec![b, b], vec![b, b]]).unwrap();
        let view = ExecutedView::new(CriticInput::ExecutedCode, &space, 1.0, &device).unwrap();
        // [a0p0, a0p1, a1p0, a1p1 | w0, w1]: action 1 wins.
        let row = [0.1f32, 0.2, 0.3, 0.4, -0.5, 0.5];
        let c = [2.0f32, 3.0, 5.0, 7.0];
        let (forward, g) = forward_and_grad(&view, &row, &c);
        assert_eq!(forward, [0.3, 0.4, 0.0, 1.0]);
        assert_eq!(&g[..4], &[0.0, 0.0, 2.0, 3.0]);
        // k = 0: 2 * 0.1 + 3 * 0.2 + 5; k = 1: 2 * 0.3 + 3 * 0.4 + 7.
        let want = softmax_grad(&row[4..], &[5.8, 8.8], 1.0);
        for i in 0..2 {
            assert!(
                (g[4 + i] - want[i]).abs() < 1e-5,
                "w{i}: {} vs {}",
                g[4 + i],
                want[i]
            );
        }
    }
}
