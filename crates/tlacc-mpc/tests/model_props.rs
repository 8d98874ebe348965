//! Property tests of the model and the condensed prediction matrices.

use proptest::prelude::*;
use tlacc_mpc::{ACCEL, Condensed, D_F, D_P, JERK, Model, STATE_DIM, State, V_EGO, V_F, V_P};

fn state() -> impl Strategy<Value = State> {
    (
        -50.0..1000.0f64,
        -50.0..1000.0f64,
        0.0..40.0f64,
        0.0..40.0f64,
        0.0..40.0f64,
        -6.0..4.0f64,
        -50.0..50.0f64,
    )
        .prop_map(|(d_p, d_f, v_ego, v_p, v_f, a, j)| State {
            d_p,
            d_f,
            v_ego,
            v_p,
            v_f,
            a,
            j,
        })
}

/// Horizon, sampling time and an input sequence of that length.
fn setup() -> impl Strategy<Value = (usize, f64, Vec<f64>)> {
    (1usize..=12, 0.01..1.0f64)
        .prop_flat_map(|(n, ts)| (Just(n), Just(ts), prop::collection::vec(-6.0..4.0f64, n)))
}

/// Absolute tolerance scaled to the magnitudes involved: entries reach
/// about 1e3 (gaps) and |u|/Ts reaches 1e3 (jerk at Ts = 0.01).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn assert_states_close(a: &State, b: &State) -> Result<(), TestCaseError> {
    for (i, (x, y)) in a.to_array().iter().zip(b.to_array()).enumerate() {
        prop_assert!(close(*x, y), "component {i}: {x} vs {y}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(256) })]

    #[test]
    fn condensed_equals_step_by_step((n, ts, u) in setup(), x0 in state()) {
        let model = Model::new(ts).unwrap();
        let cond = Condensed::new(&model, n).unwrap();
        let predicted = cond.predict(&x0, &u).unwrap();
        let simulated = model.simulate(&x0, &u);
        prop_assert_eq!(predicted.len(), n);
        for (p, s) in predicted.iter().zip(&simulated) {
            assert_states_close(p, s)?;
        }
    }

    #[test]
    fn matrices_equal_step_by_step((_n, ts, u) in setup(), x0 in state()) {
        // The same check as above but on A and B themselves: x(k+1) = A x(k) + B u(k).
        let model = Model::new(ts).unwrap();
        let (a, b) = (model.a_matrix(), model.b_matrix());
        let mut x = x0.to_array();
        for &uk in &u {
            let next: [f64; STATE_DIM] =
                std::array::from_fn(|r| (0..STATE_DIM).map(|c| a[(r, c)] * x[c]).sum::<f64>() + b[(r, 0)] * uk);
            let stepped = model.step(&State::from_array(x), uk);
            assert_states_close(&State::from_array(next), &stepped)?;
            x = next;
        }
    }

    #[test]
    fn gamma_is_block_lower_triangular(n in 1usize..=12, ts in 0.01..1.0f64) {
        let cond = Condensed::new(&Model::new(ts).unwrap(), n).unwrap();
        let gamma = cond.gamma();
        prop_assert_eq!(gamma.nrows(), STATE_DIM * n);
        prop_assert_eq!(gamma.ncols(), n);
        // Input i (applied at step i) first shows in x(i+1), block i; the
        // blocks of x(1)..x(i) above it must be zero.
        for i in 0..n {
            for row in 0..STATE_DIM * i {
                prop_assert_eq!(gamma[(row, i)], 0.0, "row {} col {}", row, i);
            }
        }
    }

    #[test]
    fn acceleration_jerk_and_gaps_follow_the_model((n, ts, u) in setup(), x0 in state()) {
        let cond = Condensed::new(&Model::new(ts).unwrap(), n).unwrap();
        let xs = cond.predict(&x0, &u).unwrap();
        let mut prev = x0;
        for (k, x) in xs.iter().enumerate() {
            // a(k+1) = u(k)
            prop_assert!(close(x.a, u[k]));
            // j(k+1) = (a(k+1) - a(k)) / Ts
            prop_assert!(close(x.j, (x.a - prev.a) / ts));
            // gaps integrate the relative speed at step k
            prop_assert!(close(x.d_p - prev.d_p, ts * (prev.v_p - prev.v_ego)));
            prop_assert!(close(x.d_f - prev.d_f, ts * (prev.v_ego - prev.v_f)));
            // the ego speed integrates the current acceleration
            prop_assert!(close(x.v_ego - prev.v_ego, ts * prev.a));
            // neighbours keep their speed over the horizon
            prop_assert_eq!(x.v_p, x0.v_p);
            prop_assert_eq!(x.v_f, x0.v_f);
            prev = *x;
        }
    }

    #[test]
    fn prediction_is_linear_in_x0_and_u(
        (n, ts, u) in setup(),
        x0 in state(),
        y0 in state(),
        alpha in -3.0..3.0f64,
        seed in prop::collection::vec(-6.0..4.0f64, 12),
    ) {
        let cond = Condensed::new(&Model::new(ts).unwrap(), n).unwrap();
        let v: Vec<f64> = seed[..n].to_vec();
        let comb = |a: &State, b: &State| {
            let (a, b) = (a.to_array(), b.to_array());
            State::from_array(std::array::from_fn(|i| alpha * a[i] + b[i]))
        };
        let uv: Vec<f64> = u.iter().zip(&v).map(|(a, b)| alpha * a + b).collect();
        let lhs = cond.predict(&comb(&x0, &y0), &uv).unwrap();
        let px = cond.predict(&x0, &u).unwrap();
        let py = cond.predict(&y0, &v).unwrap();
        for k in 0..n {
            assert_states_close(&lhs[k], &comb(&px[k], &py[k]))?;
        }
        // Zero state and zero input predict zero.
        let zero = cond.predict(&State::default(), &vec![0.0; n]).unwrap();
        for x in zero {
            prop_assert_eq!(x.to_array(), [0.0; STATE_DIM]);
        }
    }
}

#[test]
fn matrices_match_eq_21() {
    let ts = 0.1;
    let m = Model::new(ts).unwrap();
    let a = m.a_matrix();
    let b = m.b_matrix();
    #[rustfmt::skip]
    let expected_a = [
        [1.0, 0.0, -ts, ts, 0.0, 0.0, 0.0],
        [0.0, 1.0, ts, 0.0, -ts, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0, ts, 0.0],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, -1.0 / ts, 0.0],
    ];
    let expected_b = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0 / ts];
    for r in 0..STATE_DIM {
        for c in 0..STATE_DIM {
            assert_eq!(a[(r, c)], expected_a[r][c], "A[{r}][{c}]");
        }
        assert_eq!(b[(r, 0)], expected_b[r], "B[{r}]");
    }
    assert_eq!(
        [D_P, D_F, V_EGO, V_P, V_F, ACCEL, JERK],
        [0, 1, 2, 3, 4, 5, 6]
    );
}

#[test]
fn bad_model_parameters_are_typed_errors() {
    use tlacc_mpc::{ConfigError, MpcError};
    assert_eq!(Model::new(0.0), Err(ConfigError::NonPositiveTs(0.0)));
    assert!(matches!(
        Model::new(f64::NAN),
        Err(ConfigError::NonFinite { field: "ts", .. })
    ));
    let m = Model::new(0.1).unwrap();
    assert_eq!(Condensed::new(&m, 0).unwrap_err(), ConfigError::ZeroHorizon);
    let c = Condensed::new(&m, 3).unwrap();
    assert_eq!(
        c.predict(&State::default(), &[0.0; 2]).unwrap_err(),
        MpcError::InputLength {
            got: 2,
            expected: 3
        }
    );
}
