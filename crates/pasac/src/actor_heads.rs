//! How the actor's last layer yields the per-action parameters: one output per parameter
//! ([`ParamHeads::PerAction`], the paper's) or, under [`ParamHeads::Coded`], tied through the
//! discrete actions' codes, so that what the actor learns for one action's parameter carries to
//! actions described alike.

use burn::tensor::{Device, Tensor, TensorData};

use crate::config::ParamHeads;
use crate::error::AgentError;
use crate::space::HybridActionSpace;

/// The number of values in each half (`mean`, `log std`) of the actor's raw output.
pub(crate) fn actor_dim(heads: ParamHeads, space: &HybridActionSpace) -> usize {
    match heads {
        ParamHeads::PerAction => space.actor_output_dim(),
        ParamHeads::Coded => {
            let code = space
                .action_codes()
                .and_then(|c| c.first())
                .map_or(0, Vec::len);
            space.num_shared() + (code + 1) * space.max_params_per_action() + space.num_discrete()
        }
    }
}

/// The expansion of [`ParamHeads::Coded`]: each half of the raw output is `[shared | tied |
/// weights]` with `tied` holding `P` values per code entry plus one intercept, and action `k`'s
/// `i`-th parameter is `sum_c tied[c, i] * code_k[c] + tied[C, i]`.
pub(crate) struct CodedHeads {
    ns: usize,
    k: usize,
    /// Parameters per action.
    p: usize,
    /// Code width plus the intercept.
    c1: usize,
    /// `[C + 1, K]`: the codes, transposed, with a row of ones below.
    codes_t: Tensor<2>,
}

impl CodedHeads {
    /// The expansion for `space`.
    ///
    /// # Errors
    /// [`AgentError::ParamHeads`] when the space has no action codes, no per-action parameters,
    /// or actions owning different numbers of parameters.
    pub(crate) fn new(space: &HybridActionSpace, device: &Device) -> Result<Self, AgentError> {
        let bad = |reason: &str| {
            Err(AgentError::ParamHeads {
                reason: reason.to_string(),
            })
        };
        let Some(codes) = space.action_codes() else {
            return bad("param_heads = \"coded\" needs a space with action codes");
        };
        let (k, p) = (space.num_discrete(), space.max_params_per_action());
        if p == 0 {
            return bad("param_heads = \"coded\" needs per-action parameters");
        }
        if (0..k).any(|a| space.param_range(a).len() != p) {
            return bad(
                "param_heads = \"coded\" needs every action to own the same number of parameters",
            );
        }
        let c1 = codes[0].len() + 1;
        let mut t = vec![1.0f32; c1 * k];
        for (a, code) in codes.iter().enumerate() {
            for (c, &v) in code.iter().enumerate() {
                t[c * k + a] = v;
            }
        }
        Ok(Self {
            ns: space.num_shared(),
            k,
            p,
            c1,
            codes_t: Tensor::from_data(TensorData::new(t, [c1, k]), device),
        })
    }

    /// `[batch, 2 * raw]` raw actor outputs to the `[batch, 2 * actor_output_dim]` head the
    /// per-action layout has (`[mean | log std]`), on `raw`'s device (plain or autodiff).
    pub(crate) fn expand(&self, raw: Tensor<2>) -> Tensor<2> {
        let [bsz, _] = raw.dims();
        let (ns, k, p, c1) = (self.ns, self.k, self.p, self.c1);
        let half = ns + c1 * p + k;
        let codes_t = self.codes_t.clone().to_device(&raw.device());
        let mut parts = Vec::with_capacity(6);
        for h in 0..2 {
            let off = h * half;
            if ns > 0 {
                parts.push(raw.clone().narrow(1, off, ns));
            }
            let tied = raw.clone().narrow(1, off + ns, c1 * p);
            // [B, C+1, P] -> [B * P, C+1] @ [C+1, K] -> [B, P, K] -> [B, K * P].
            let own = if p == 1 {
                tied.matmul(codes_t.clone())
            } else {
                tied.reshape([bsz, c1, p])
                    .swap_dims(1, 2)
                    .reshape([bsz * p, c1])
                    .matmul(codes_t.clone())
                    .reshape([bsz, p, k])
                    .swap_dims(1, 2)
                    .reshape([bsz, k * p])
            };
            parts.push(own);
            parts.push(raw.clone().narrow(1, off + ns + c1 * p, k));
        }
        Tensor::cat(parts, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Bound;

    fn host(t: Tensor<2>) -> Vec<f32> {
        t.into_data().try_into_vec::<f32>().unwrap()
    }

    #[test]
    fn tied_parameters_are_the_codes_times_the_raw_outputs_plus_an_intercept() {
        let device = crate::backend::device("default").unwrap();
        // One shared parameter, three actions with two parameters each, codes of width 2.
        let space = HybridActionSpace::new(
            3,
            vec![Bound::new(-1.0, 1.0)],
            vec![vec![Bound::new(-1.0, 1.0); 2]; 3],
        )
        .unwrap()
        .with_action_codes(vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 1.0]])
        .unwrap();
        // Each half: 1 shared + (2 + 1) * 2 tied + 3 weights = 10.
        assert_eq!(actor_dim(ParamHeads::Coded, &space), 10);
        assert_eq!(actor_dim(ParamHeads::PerAction, &space), 1 + 6 + 3);
        let heads = CodedHeads::new(&space, &device).unwrap();
        // Tied values t[c][i] (c = code entry, then the intercept; i = parameter):
        // t = [[1, 2], [10, 20], [100, 200]], stored c-major.
        let mean = [0.5, 1.0, 2.0, 10.0, 20.0, 100.0, 200.0, 0.1, 0.2, 0.3];
        let log_std: Vec<f32> = mean.iter().map(|v| -v).collect();
        let row: Vec<f32> = mean.iter().copied().chain(log_std).collect();
        let raw = Tensor::<2>::from_data(TensorData::new(row, [1, 20]), &device);
        let out = host(heads.expand(raw));
        // Action 0 (code [1, 0]): [1 + 100, 2 + 200]; action 1 ([0, 1]): [10 + 100, 20 + 200];
        // action 2 ([1, 1]): [1 + 10 + 100, 2 + 20 + 200].
        let want_mean = [0.5, 101.0, 202.0, 110.0, 220.0, 111.0, 222.0, 0.1, 0.2, 0.3];
        let want: Vec<f32> = want_mean
            .iter()
            .copied()
            .chain(want_mean.iter().map(|v| -v))
            .collect();
        assert_eq!(out, want);
    }

    #[test]
    fn coded_heads_need_codes_and_even_parameters() {
        let device = crate::backend::device("default").unwrap();
        let b = Bound::new(-1.0, 1.0);
        let plain = HybridActionSpace::new(2, vec![], vec![vec![b], vec![b]]).unwrap();
        assert!(CodedHeads::new(&plain, &device).is_err());
        let uneven = HybridActionSpace::new(2, vec![], vec![vec![b], vec![b, b]])
            .unwrap()
            .with_action_codes(vec![vec![0.0], vec![1.0]])
            .unwrap();
        assert!(CodedHeads::new(&uneven, &device).is_err());
        let shared_only = HybridActionSpace::new(2, vec![b], vec![])
            .unwrap()
            .with_action_codes(vec![vec![0.0], vec![1.0]])
            .unwrap();
        assert!(CodedHeads::new(&shared_only, &device).is_err());
    }
}
