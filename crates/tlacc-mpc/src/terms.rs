//! The cost as a list of terms, each a convex function of one predicted
//! quantity `z = phi . x0 + g . u` read off the condensed matrices.

use crate::condense::Condensed;
use crate::config::{CostForm, GapCost, LaneKind, MpcConfig};
use crate::model::{D_F, D_P, JERK, STATE_DIM, V_EGO, V_P};

/// A costed term `f(phi . x0 + g . u)`.
#[derive(Debug, Clone)]
pub(crate) struct Term {
    pub phi: [f64; STATE_DIM],
    /// Coefficients on the decision inputs (after tying the last input).
    pub g: Vec<f64>,
    pub shape: Shape,
}

#[derive(Debug, Clone)]
pub(crate) enum Shape {
    /// Convex piecewise linear, `max_i (alpha_i z + beta_i)`.
    Pwl(Vec<(f64, f64)>),
    /// `w (z - r)^2`.
    Quad { w: f64, r: f64 },
}

impl Shape {
    pub fn eval(&self, z: f64) -> f64 {
        match self {
            Shape::Pwl(pieces) => pieces
                .iter()
                .map(|&(alpha, beta)| alpha * z + beta)
                .fold(f64::NEG_INFINITY, f64::max),
            Shape::Quad { w, r } => w * (z - r) * (z - r),
        }
    }
}

impl Term {
    pub fn phi_dot(&self, x: &[f64; STATE_DIM]) -> f64 {
        dot(&self.phi, x)
    }

    /// The piece of a piecewise-linear term that is active for every
    /// feasible input, if one is: `z` ranges over an interval when every
    /// input ranges over `[lo, hi]`, and a convex piecewise-linear function
    /// that equals the same piece at both ends of an interval equals it
    /// throughout (it lies below that piece, its chord, and above it).
    pub fn known_piece(&self, x: &[f64; STATE_DIM], lo: f64, hi: f64) -> Option<(f64, f64)> {
        let Shape::Pwl(pieces) = &self.shape else {
            return None;
        };
        let c = self.phi_dot(x);
        let (mut z_lo, mut z_hi) = (c, c);
        for &gj in &self.g {
            let (p, q) = (gj * lo, gj * hi);
            z_lo += p.min(q);
            z_hi += p.max(q);
        }
        // Widen by a rounding margin so that a kink within rounding distance
        // of an end counts as inside: the term then stays in the problem,
        // which is exact, instead of being linearised on the wrong piece.
        let margin = 1e-9 * (1.0 + z_lo.abs().max(z_hi.abs()));
        let at_lo = argmax(pieces, z_lo - margin);
        let at_hi = argmax(pieces, z_hi + margin);
        (at_lo == at_hi).then(|| pieces[at_lo])
    }
}

fn argmax(pieces: &[(f64, f64)], z: f64) -> usize {
    let mut best = 0;
    let mut best_v = f64::NEG_INFINITY;
    for (i, &(alpha, beta)) in pieces.iter().enumerate() {
        let v = alpha * z + beta;
        if v > best_v {
            best = i;
            best_v = v;
        }
    }
    best
}

pub(crate) fn dot(a: &[f64; STATE_DIM], b: &[f64; STATE_DIM]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `w |z - r| + rho max(0, f - z)` as pieces. The cross piece
/// `w (z - r) + rho (f - z)` is dominated when `f <= r` (the usual
/// `d_min <= d_safe`), so it is only added when it can be active.
fn merged_pieces(w: f64, r: f64, floor: Option<Floor>) -> Vec<(f64, f64)> {
    let mut pieces = vec![(w, -w * r), (-w, w * r)];
    if let Some((f, rho)) = floor {
        pieces.push((-w - rho, w * r + rho * f));
        if f > r {
            pieces.push((w - rho, -w * r + rho * f));
        }
    }
    pieces.dedup_by(|a, b| a == b);
    pieces
}

/// `w max(0, r - z) + rho max(0, f - z)` as pieces ([`GapCost::ShortfallOnly`]). The piece
/// `rho (f - z)` alone is dominated when `f <= r`, so it is only added when it can be active.
fn shortfall_pieces(w: f64, r: f64, floor: Option<Floor>) -> Vec<(f64, f64)> {
    let mut pieces = vec![(0.0, 0.0), (-w, w * r)];
    if let Some((f, rho)) = floor {
        pieces.push((-w - rho, w * r + rho * f));
        if f > r {
            pieces.push((-rho, rho * f));
        }
    }
    pieces.dedup_by(|a, b| a == b);
    pieces
}

/// A soft lower bound `(f, rho)`: penalty `rho max(0, f - z)`.
type Floor = (f64, f64);

/// Decision-input layout: `U = T u` where `T` repeats the last decision
/// input when the last of the horizon's inputs is tied to it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inputs {
    pub horizon: usize,
    pub nu: usize,
    pub tied: bool,
}

impl Inputs {
    pub fn new(horizon: usize, tie_last: bool) -> Self {
        let tied = tie_last && horizon >= 2;
        Self {
            horizon,
            nu: if tied { horizon - 1 } else { horizon },
            tied,
        }
    }

    /// `g . U` as coefficients on the decision inputs.
    fn reduce(&self, g: Vec<f64>) -> Vec<f64> {
        let mut r = g[..self.nu].to_vec();
        if self.tied {
            r[self.nu - 1] += g[self.horizon - 1];
        }
        r
    }
}

/// All terms of the cost for `lane`, split into those the inputs can move
/// and those they cannot (which are only evaluated, never optimised). With
/// `drop_constant_terms` off, everything is "movable", as in the literal
/// formulation.
pub(crate) fn build_terms(
    config: &MpcConfig,
    lane: LaneKind,
    cond: &Condensed,
    inputs: Inputs,
) -> (Vec<Term>, Vec<Term>) {
    let form = config.formulation;
    let w = config.weights;
    let w2 = config.follower_weight(lane);
    // rho = 0 switches the soft constraint off entirely.
    let floor = (config.rho > 0.0).then_some((config.d_min, config.rho));
    let quadratic = config.cost_form == CostForm::Quadratic;
    let mut movable = Vec::new();
    let mut constant = Vec::new();
    for k in 1..=inputs.horizon {
        let specs: [(usize, f64, f64, Option<Floor>); 4] = [
            (D_P, w.w1, w.d_safe, floor),
            (
                D_F,
                w2,
                w.d_safe,
                if lane == LaneKind::Target {
                    floor
                } else {
                    None
                },
            ),
            (V_EGO, w.w3, w.v_safe, None),
            (JERK, w.w4, 0.0, None),
        ];
        for (comp, weight, reference, floor) in specs {
            let shortfall =
                config.gap_cost == GapCost::ShortfallOnly && (comp == D_P || comp == D_F);
            let pieces = |floor| {
                if shortfall {
                    shortfall_pieces(weight, reference, floor)
                } else {
                    merged_pieces(weight, reference, floor)
                }
            };
            let phi = cond.phi_row(k, comp);
            let g = inputs.reduce(cond.gamma_row(k, comp));
            let mut shapes = Vec::new();
            if quadratic || !form.merge_gap_slack {
                if weight > 0.0 {
                    shapes.push(if quadratic {
                        Shape::Quad {
                            w: weight,
                            r: reference,
                        }
                    } else {
                        Shape::Pwl(pieces(None))
                    });
                }
                if let Some((f, rho)) = floor {
                    shapes.push(Shape::Pwl(vec![(0.0, 0.0), (-rho, rho * f)]));
                }
            } else if weight > 0.0 || floor.is_some() {
                shapes.push(Shape::Pwl(pieces(floor)));
            }
            let is_constant = form.drop_constant_terms && g.iter().all(|&v| v == 0.0);
            for shape in shapes {
                let term = Term {
                    phi,
                    g: g.clone(),
                    shape,
                };
                if is_constant {
                    constant.push(term);
                } else {
                    movable.push(term);
                }
            }
        }
    }
    if let Some((weight, half)) = config.terminal_term() {
        let n = inputs.horizon;
        let (dp, ve, vp) = (
            cond.phi_row(n, D_P),
            cond.phi_row(n, V_EGO),
            cond.phi_row(n, V_P),
        );
        let phi = std::array::from_fn(|c| dp[c] + half * (vp[c] - ve[c]));
        let (gd, ge, gp) = (
            cond.gamma_row(n, D_P),
            cond.gamma_row(n, V_EGO),
            cond.gamma_row(n, V_P),
        );
        let g: Vec<f64> = (0..n).map(|i| gd[i] + half * (gp[i] - ge[i])).collect();
        let shape = if quadratic {
            Shape::Quad {
                w: weight,
                r: w.d_safe,
            }
        } else if config.gap_cost == GapCost::ShortfallOnly {
            Shape::Pwl(shortfall_pieces(weight, w.d_safe, None))
        } else {
            Shape::Pwl(merged_pieces(weight, w.d_safe, None))
        };
        let term = Term {
            phi,
            g: inputs.reduce(g),
            shape,
        };
        if form.drop_constant_terms && term.g.iter().all(|&v| v == 0.0) {
            constant.push(term);
        } else {
            movable.push(term);
        }
    }
    (movable, constant)
}
