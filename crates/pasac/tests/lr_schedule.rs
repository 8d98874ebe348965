//! `LrSchedule::Linear`: the learning rates fall linearly over the updates.
//!
//! Expectations from Adam's update rule, not from a run. The step of a parameter is
//! `lr * m_hat / (sqrt(v_hat) + eps)`, and the moments do not depend on the rate, so two agents
//! that agree up to update `t` take steps at update `t + 1` in the ratio of their rates: the
//! first update is the constant schedule's, a factor `f` gives `f` times its step, and a factor
//! of 0 leaves every parameter where it was.

mod common;

use common::small::{self, params, split_params};
use pasac::{LrSchedule, PasacConfig};

/// Parameters after each of `n` updates on the same batch and noise.
fn trajectory(lr_schedule: LrSchedule, n: usize) -> Vec<Vec<f32>> {
    let mut a = small::agent(PasacConfig {
        lr_schedule,
        ..Default::default()
    });
    let (batch, eps) = (small::batch(), small::eps());
    let mut out = vec![params(&a)];
    for _ in 0..n {
        let (stats, _) = a.update_on_batch(&batch, &eps).unwrap();
        assert_eq!(stats.lr_factor, lr_schedule.factor(stats.update - 1));
        out.push(params(&a));
    }
    out
}

fn step(t: &[Vec<f32>], i: usize) -> Vec<f32> {
    t[i + 1].iter().zip(&t[i]).map(|(b, a)| b - a).collect()
}

#[test]
fn linear_schedule_to_zero_freezes_every_network_after_its_horizon() {
    let linear = trajectory(
        LrSchedule::Linear {
            updates: 2,
            final_fraction: 0.0,
        },
        4,
    );
    let constant = trajectory(LrSchedule::Constant, 4);
    assert_eq!(linear[1], constant[1], "the first update has the full rate");
    assert_ne!(linear[2], linear[1], "update 2 runs at half the rate");
    assert_eq!(linear[3], linear[2], "update 3 runs at rate 0");
    assert_eq!(linear[4], linear[2], "and so does every later one");
    assert_ne!(
        constant[3], constant[2],
        "the constant schedule keeps moving"
    );
}

#[test]
fn linear_schedule_scales_the_adam_step_by_its_factor() {
    // Factor 0.25 from update 1 on (counted from 0): the second step is a quarter of the
    // constant schedule's second step from the same point.
    let linear = trajectory(
        LrSchedule::Linear {
            updates: 1,
            final_fraction: 0.25,
        },
        2,
    );
    let constant = trajectory(LrSchedule::Constant, 2);
    assert_eq!(linear[1], constant[1]);
    let (sl, sc) = (step(&linear, 1), step(&constant, 1));
    let mut moved = 0;
    for (l, c) in sl.iter().zip(&sc) {
        // f32 rounding of p + step: a few ulps of the parameter.
        assert!((l - 0.25 * c).abs() <= 1e-6, "step {l} against 0.25 * {c}");
        moved += usize::from(c.abs() > 1e-5);
    }
    assert!(moved > sc.len() / 2, "most parameters take a visible step");
}

#[test]
fn a_constant_critic_schedule_anneals_the_actor_only() {
    // The actor's rate is half at update 1 and 0 from update 2 on (counted from 0); the
    // critics' stays full, so from the third update on the actor is frozen while Q and V keep
    // taking steps.
    let mut a = small::agent(PasacConfig {
        lr_schedule: LrSchedule::Linear {
            updates: 2,
            final_fraction: 0.0,
        },
        critic_lr_schedule: Some(LrSchedule::Constant),
        ..Default::default()
    });
    let (batch, eps) = (small::batch(), small::eps());
    let mut seen = vec![split_params(&a)];
    for _ in 0..4 {
        let (stats, _) = a.update_on_batch(&batch, &eps).unwrap();
        assert_eq!(stats.critic_lr_factor, 1.0);
        assert_eq!(
            stats.lr_factor,
            [1.0, 0.5, 0.0, 0.0][stats.update as usize - 1]
        );
        seen.push(split_params(&a));
    }
    assert_ne!(seen[2].0, seen[1].0, "the actor moves at half its rate");
    assert_eq!(seen[3].0, seen[2].0, "then stops");
    assert_eq!(seen[4].0, seen[2].0);
    for i in 2..4 {
        assert_ne!(
            seen[i + 1].1,
            seen[i].1,
            "the critics still move at update {i}"
        );
    }
}

#[test]
fn bad_critic_schedules_are_rejected_by_their_own_name() {
    let config = PasacConfig {
        critic_lr_schedule: Some(LrSchedule::Linear {
            updates: 0,
            final_fraction: 0.0,
        }),
        ..Default::default()
    };
    assert_eq!(config.validate().unwrap_err().field, "critic_lr_schedule");
    let c: PasacConfig = toml::from_str(r#"critic_lr_schedule = "constant""#).unwrap();
    assert_eq!(c.critic_lr_schedule, Some(LrSchedule::Constant));
    let json = serde_json::to_string(&PasacConfig::default()).unwrap();
    assert!(!json.contains("critic_lr_schedule"), "{json}");
}

#[test]
fn bad_linear_schedules_are_rejected_by_name() {
    for (updates, final_fraction) in [(0, 0.0), (10, -0.1), (10, 1.5), (10, f32::NAN)] {
        let config = PasacConfig {
            lr_schedule: LrSchedule::Linear {
                updates,
                final_fraction,
            },
            ..Default::default()
        };
        assert_eq!(config.validate().unwrap_err().field, "lr_schedule");
    }
}

#[test]
fn linear_schedule_reads_from_toml_and_the_default_is_omitted() {
    let c: PasacConfig =
        toml::from_str("lr_schedule = { linear = { updates = 99000, final_fraction = 0.0 } }")
            .unwrap();
    assert_eq!(
        c.lr_schedule,
        LrSchedule::Linear {
            updates: 99_000,
            final_fraction: 0.0
        }
    );
    let json = serde_json::to_string(&PasacConfig::default()).unwrap();
    assert!(!json.contains("lr_schedule"), "{json}");
}
