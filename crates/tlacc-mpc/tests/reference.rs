//! The shrunk problem against an independently built literal LP.
//!
//! The reference below is the formulation written from scratch
//! (one epigraph variable per absolute value, one slack per soft
//! constraint, every input free within its bounds), with its own
//! simulation and solved by clarabel at tight tolerances. Its dual objective
//! bounds the exact optimum from below and the forward-simulated cost of its
//! plan from above, so the check "within 1e-6 of the exact optimum" is a
//! check against a bracket whose width is itself verified.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use proptest::prelude::*;
use tlacc_mpc::{
    CostForm, Formulation, LaneKind, LaneMpc, MpcConfig, SolverOptions, State, Tlacc, TlaccConfig,
};

const N: usize = 5;
const TS: f64 = 0.1;

/// Predicted `[d_p, d_f, v, j]` at steps 1..=N, by plain simulation.
fn simulate(x0: [f64; 7], u: &[f64; N]) -> [[f64; 4]; N] {
    let [mut dp, mut df, mut v, vp, vf, mut a, _] = x0;
    let mut out = [[0.0; 4]; N];
    for k in 0..N {
        dp += TS * (vp - v);
        df += TS * (v - vf);
        v += TS * a;
        let j = (u[k] - a) / TS;
        a = u[k];
        out[k] = [dp, df, v, j];
    }
    out
}

/// The default-configuration cost, written out independently.
fn cost(x0: [f64; 7], u: &[f64; N], target: bool) -> f64 {
    simulate(x0, u)
        .iter()
        .map(|&[dp, df, v, j]| {
            let mut c = 0.5 * (dp - 25.0).abs()
                + 0.72 * (v - 13.89).abs()
                + 0.5 * j.abs()
                + 100.0 * (5.0 - dp).max(0.0);
            if target {
                c += 0.4 * (df - 25.0).abs() + 100.0 * (5.0 - df).max(0.0);
            }
            c
        })
        .sum()
}

struct Reference {
    cost_upper: f64,
    dual_lower: f64,
}

/// Literal LP: variables [u(5) | t_dp(5) t_v(5) t_j(5) s_p(5) | t_df(5) s_f(5)].
fn reference(x0: [f64; 7], target: bool) -> Reference {
    // Affine dependence of each predicted quantity on U, by superposition.
    let base = simulate(x0, &[0.0; N]);
    let mut zero_state = x0;
    zero_state.iter_mut().for_each(|v| *v = 0.0);
    let unit: Vec<[[f64; 4]; N]> = (0..N)
        .map(|i| {
            let mut e = [0.0; N];
            e[i] = 1.0;
            simulate(zero_state, &e)
        })
        .collect();

    let groups = if target { 6 } else { 4 };
    let n = N + groups * N;
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    let mut b = Vec::new();
    let mut q = vec![0.0; n];
    let mut row = 0;
    // |z - r| <= t as two rows, cost w t.
    let mut abs_term = |comp: usize,
                        r: f64,
                        w: f64,
                        tcol: usize,
                        k: usize,
                        tr: &mut Vec<(usize, usize, f64)>,
                        b: &mut Vec<f64>,
                        q: &mut Vec<f64>| {
        q[tcol] = w;
        for sign in [1.0, -1.0] {
            // sign (z - r) - t <= 0 with z = base + sum_i unit_i u_i
            for (i, un) in unit.iter().enumerate() {
                if un[k][comp] != 0.0 {
                    tr.push((row, i, sign * un[k][comp]));
                }
            }
            tr.push((row, tcol, -1.0));
            b.push(-sign * (base[k][comp] - r));
            row += 1;
        }
    };
    for k in 0..N {
        abs_term(0, 25.0, 0.5, N + k, k, &mut triplets, &mut b, &mut q);
        abs_term(2, 13.89, 0.72, 2 * N + k, k, &mut triplets, &mut b, &mut q);
        abs_term(3, 0.0, 0.5, 3 * N + k, k, &mut triplets, &mut b, &mut q);
        if target {
            abs_term(1, 25.0, 0.4, 5 * N + k, k, &mut triplets, &mut b, &mut q);
        }
    }
    // Soft minimum gaps: -(z + s) <= -d_min, -s <= 0, cost rho s.
    let mut slack = |comp: usize,
                     scol: usize,
                     k: usize,
                     tr: &mut Vec<(usize, usize, f64)>,
                     b: &mut Vec<f64>,
                     q: &mut Vec<f64>| {
        q[scol] = 100.0;
        for (i, un) in unit.iter().enumerate() {
            if un[k][comp] != 0.0 {
                tr.push((row, i, -un[k][comp]));
            }
        }
        tr.push((row, scol, -1.0));
        b.push(base[k][comp] - 5.0);
        row += 1;
        tr.push((row, scol, -1.0));
        b.push(0.0);
        row += 1;
    };
    for k in 0..N {
        slack(0, 4 * N + k, k, &mut triplets, &mut b, &mut q);
        if target {
            slack(1, 6 * N + k, k, &mut triplets, &mut b, &mut q);
        }
    }
    for i in 0..N {
        triplets.push((b.len(), i, 1.0));
        b.push(2.6);
        triplets.push((b.len(), i, -1.0));
        b.push(4.5);
    }
    let m = b.len();
    assert_eq!((n, m), if target { (35, 70) } else { (25, 50) });
    let (ri, (ci, vi)): (Vec<usize>, (Vec<usize>, Vec<f64>)) =
        triplets.into_iter().map(|(r, c, v)| (r, (c, v))).unzip();
    let a = CscMatrix::new_from_triplets(m, n, ri, ci, vi);
    let p = CscMatrix::zeros((n, n));
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        max_iter: 200,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(
        &p,
        &q,
        &a,
        &b,
        &[SupportedConeT::NonnegativeConeT(m)],
        settings,
    )
    .unwrap();
    solver.solve();
    let sol = &solver.solution;
    assert!(
        matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "reference status {:?}",
        sol.status
    );
    let u: [f64; N] = std::array::from_fn(|i| sol.x[i].clamp(-4.5, 2.6));
    Reference {
        cost_upper: cost(x0, &u, target),
        dual_lower: sol.obj_val_dual,
    }
}

fn state() -> impl Strategy<Value = [f64; 7]> {
    // Gaps from collision range to absent-neighbour range; speeds and
    // accelerations over the urban range, accelerations beyond the bounds
    // included (a measured a(0) need not respect the command bounds).
    (
        prop_oneof![0.0..10.0f64, 0.0..80.0f64, Just(1000.0)],
        prop_oneof![0.0..10.0f64, 0.0..80.0f64, Just(1000.0)],
        0.0..25.0f64,
        0.0..25.0f64,
        0.0..25.0f64,
        -6.0..4.0f64,
        -20.0..20.0f64,
    )
        .prop_map(|(dp, df, v, vp, vf, a, j)| [dp, df, v, vp, vf, a, j])
}

fn check_against_reference(
    x0: [f64; 7],
    lane: LaneKind,
    mpc: &mut LaneMpc,
) -> Result<(), TestCaseError> {
    let target = lane == LaneKind::Target;
    let r = reference(x0, target);
    let scale = r.cost_upper.abs().max(1.0);
    // The bracket [dual_lower, cost_upper] pins the exact optimum.
    prop_assert!(
        r.cost_upper - r.dual_lower <= 1e-8 * scale,
        "reference bracket {} {}",
        r.dual_lower,
        r.cost_upper
    );
    let plan = mpc.solve(&State::from_array(x0)).unwrap();
    let u: [f64; N] = plan.u.clone().try_into().unwrap();
    let ours = cost(x0, &u, target);
    prop_assert!(
        (ours - plan.cost).abs() <= 1e-9 * scale,
        "crate cost {} vs independent {}",
        plan.cost,
        ours
    );
    prop_assert!(
        ours >= r.dual_lower - 1e-9 * scale,
        "below the optimum: {} < {}",
        ours,
        r.dual_lower
    );
    prop_assert!(
        (ours - r.cost_upper).abs() <= 1e-6 * scale,
        "{:?} {lane}: ours {} reference {}",
        x0,
        ours,
        r.cost_upper
    );
    prop_assert!(
        (plan.solver_cost - plan.cost).abs() <= 1e-6 * scale,
        "solver cost {} vs {}",
        plan.solver_cost,
        plan.cost
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(300) })]

    #[test]
    fn shrunk_lp_matches_literal_reference(x0 in state()) {
        let config = MpcConfig::default();
        let mut cur = LaneMpc::new(&config, LaneKind::Current).unwrap();
        let mut tgt = LaneMpc::new(&config, LaneKind::Target).unwrap();
        check_against_reference(x0, LaneKind::Current, &mut cur)?;
        check_against_reference(x0, LaneKind::Target, &mut tgt)?;
    }

    #[test]
    fn plans_respect_the_bounds(x0 in state()) {
        let config = MpcConfig::default();
        for lane in [LaneKind::Current, LaneKind::Target] {
            let plan = LaneMpc::new(&config, lane).unwrap().solve(&State::from_array(x0)).unwrap();
            prop_assert_eq!(plan.u.len(), N);
            for &u in &plan.u {
                prop_assert!((config.a_min..=config.a_max).contains(&u));
            }
        }
    }

    #[test]
    fn every_formulation_has_the_same_optimum(x0 in state(), quadratic in any::<bool>()) {
        // Every combination of reductions, in both cost forms, against the
        // literal formulation solved at tight tolerances.
        let mut config = MpcConfig::default();
        if quadratic {
            config.cost_form = CostForm::Quadratic;
        }
        let tight = MpcConfig {
            formulation: Formulation::literal(),
            solver: SolverOptions {
                tol_gap_abs: 1e-11,
                tol_gap_rel: 1e-11,
                tol_feas: 1e-11,
                max_iter: 200,
                equilibrate: true,
                iterative_refinement: true,
            },
            ..config
        };
        let x = State::from_array(x0);
        for lane in [LaneKind::Current, LaneKind::Target] {
            let exact = LaneMpc::new(&tight, lane).unwrap().solve(&x).unwrap().cost;
            for bits in 0..16u8 {
                config.formulation = Formulation {
                    drop_constant_terms: bits & 1 != 0,
                    merge_gap_slack: bits & 2 != 0,
                    tie_last_input: bits & 4 != 0,
                    linearize_known_signs: bits & 8 != 0,
                };
                let j = LaneMpc::new(&config, lane).unwrap().solve(&x).unwrap().cost;
                prop_assert!(
                    (j - exact).abs() <= 1e-6 * exact.max(1.0),
                    "{lane} {:?} quadratic {quadratic}: {j} vs {exact}", config.formulation
                );
                prop_assert!(j >= exact - 1e-9 * exact.max(1.0));
            }
        }
    }

    #[test]
    fn tlacc_applies_algorithm_2(xc in state(), xt in state()) {
        let config = TlaccConfig::default();
        let mut tlacc = Tlacc::new(&config).unwrap();
        let (xc, xt) = (State::from_array(xc), State::from_array(xt));
        let d = tlacc.decide(&xc, &xt).unwrap();
        let jc = LaneMpc::new(&config.mpc, LaneKind::Current).unwrap().solve(&xc).unwrap();
        prop_assert!((d.cost_current - jc.cost).abs() <= 1e-9 * jc.cost.max(1.0));
        if jc.cost <= config.j_th {
            prop_assert!(!d.change);
            prop_assert_eq!(d.cost_target, None);
            prop_assert_eq!(d.accel, jc.first());
        } else {
            let jt = LaneMpc::new(&config.mpc, LaneKind::Target).unwrap().solve(&xt).unwrap();
            let ct = d.cost_target.unwrap();
            prop_assert!((ct - jt.cost).abs() <= 1e-9 * jt.cost.max(1.0));
            prop_assert_eq!(d.change, (1.0 + config.k_p) * ct <= d.cost_current);
            let chosen = if d.change { &jt } else { &jc };
            prop_assert!((d.accel - chosen.first()).abs() <= 1e-9);
            prop_assert_eq!(d.plan.u.len(), N);
        }
    }
}

#[test]
fn quadratic_optimum_survives_perturbation() {
    let config = MpcConfig {
        cost_form: CostForm::Quadratic,
        ..MpcConfig::default()
    };
    let x0 = State::from_array([12.0, 8.0, 16.0, 11.0, 15.0, 0.5, 0.0]);
    for lane in [LaneKind::Current, LaneKind::Target] {
        let plan = LaneMpc::new(&config, lane).unwrap().solve(&x0).unwrap();
        let j = tlacc_mpc::plan_cost(&config, lane, &x0, &plan.u).unwrap();
        assert!((j - plan.cost).abs() < 1e-12 * j);
        assert!((plan.solver_cost - j).abs() <= 1e-6 * j);
        for i in 0..N {
            for step in [-1e-3, 1e-3, -1e-2, 1e-2] {
                let mut u = plan.u.clone();
                u[i] = (u[i] + step).clamp(config.a_min, config.a_max);
                let jp = tlacc_mpc::plan_cost(&config, lane, &x0, &u).unwrap();
                assert!(jp >= j - 1e-9 * j, "{lane} u[{i}] {step}: {jp} < {j}");
            }
        }
    }
}

#[test]
fn tight_solver_options_agree_with_defaults() {
    let tight = MpcConfig {
        solver: SolverOptions {
            tol_gap_abs: 1e-11,
            tol_gap_rel: 1e-11,
            tol_feas: 1e-11,
            max_iter: 200,
            ..SolverOptions::default()
        },
        ..MpcConfig::default()
    };
    let x0 = State::from_array([6.0, 4.0, 15.0, 10.0, 17.0, -1.0, 0.0]);
    for lane in [LaneKind::Current, LaneKind::Target] {
        let a = LaneMpc::new(&MpcConfig::default(), lane)
            .unwrap()
            .solve(&x0)
            .unwrap();
        let b = LaneMpc::new(&tight, lane).unwrap().solve(&x0).unwrap();
        assert!((a.cost - b.cost).abs() <= 1e-6 * b.cost);
    }
}

#[test]
fn structure_cache_stays_bounded_and_exact() {
    // States straddling every threshold produce many linearisation
    // patterns; once the cache is full, structures are recycled, and no
    // optimum may change.
    let config = MpcConfig::default();
    let mut literal_config = config;
    literal_config.formulation = Formulation::literal();
    let mut s = 0x9e3779b97f4a7c15u64;
    let mut r = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for lane in [LaneKind::Current, LaneKind::Target] {
        let mut mpc = LaneMpc::new(&config, lane).unwrap();
        let mut reference = LaneMpc::new(&literal_config, lane).unwrap();
        for _ in 0..3000 {
            let x = State::from_array([
                [25.0, 5.0][(r() * 2.0) as usize] + 1.2 * (r() - 0.5),
                [25.0, 5.0][(r() * 2.0) as usize] + 1.2 * (r() - 0.5),
                13.89 + 6.0 * (r() - 0.5),
                13.89 + 6.0 * (r() - 0.5),
                13.89 + 6.0 * (r() - 0.5),
                -6.0 + 10.0 * r(),
                0.0,
            ]);
            let a = mpc.solve(&x).unwrap().cost;
            let b = reference.solve(&x).unwrap().cost;
            assert!((a - b).abs() <= 1e-6 * b.max(1.0), "{x:?}: {a} vs {b}");
        }
        // The target lane meets more patterns than the cache holds, so
        // eviction is exercised there.
        assert!(mpc.num_structures() <= tlacc_mpc::MAX_STRUCTURES);
        if lane == LaneKind::Target {
            assert_eq!(mpc.num_structures(), tlacc_mpc::MAX_STRUCTURES);
        }
    }
}
