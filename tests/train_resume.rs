//! Training that survives being killed (issue 28): a child training process is killed with
//! SIGKILL at three different steps, or stopped with SIGINT, and resumed; every output file must
//! be byte-identical to an uninterrupted run's. Kept short: tiny networks, 20 s episodes.
//!
//! The child is this test binary itself, re-run with `RESUME_CHILD_OUT` set: its
//! `child_entry` test then trains into that folder, printing `step N` lines for the parent.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use lanechange::eval::train::{StateOptions, StepControl, TrainConfig, train_with};
use lanechange::interrupt::Interrupt;

const STEPS: u64 = 3000;
const STATE_EVERY: u64 = 400;

fn config() -> TrainConfig {
    let mut cfg = TrainConfig {
        steps: STEPS,
        seed: 7,
        checkpoint_every: 1000,
        ..TrainConfig::default()
    };
    cfg.env.scenario.time_limit = 20.0;
    cfg.pasac.hidden = vec![16, 16];
    cfg.pasac.batch_size = 32;
    cfg.pasac.buffer_size = 1500;
    cfg.pasac.learning_starts = 200;
    cfg
}

fn opts(resume: bool) -> StateOptions {
    StateOptions {
        every: Some(STATE_EVERY),
        resume,
    }
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lanechange-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The run's outputs, training states aside, by name.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("output folder")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_none_or(|x| x != "pstate"))
        .map(|p| {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            (name, std::fs::read(&p).expect("readable"))
        })
        .collect();
    files.sort();
    files
}

/// The files of an uninterrupted run (trained once for all the tests here).
fn uninterrupted() -> Vec<(String, Vec<u8>)> {
    static FILES: std::sync::OnceLock<Vec<(String, Vec<u8>)>> = std::sync::OnceLock::new();
    FILES.get_or_init(train_uninterrupted).clone()
}

fn train_uninterrupted() -> Vec<(String, Vec<u8>)> {
    let dir = fresh_dir("reference");
    train_with(
        &config(),
        &dir,
        opts(false),
        |_| StepControl::Continue,
        |_| {},
    )
    .expect("trains");
    let files = outputs(&dir);
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "checkpoint_1000.pasac",
            "checkpoint_2000.pasac",
            "final.pasac",
            "train_config.json",
            "train_log.csv"
        ]
    );
    std::fs::remove_dir_all(&dir).ok();
    files
}

/// Not a test of its own: the child process's body (a no-op unless `RESUME_CHILD_OUT` is set).
#[test]
fn child_entry() {
    let Ok(out) = std::env::var("RESUME_CHILD_OUT") else {
        return;
    };
    let interrupt = Interrupt::install().expect("handlers");
    let outcome = train_with(
        &config(),
        Path::new(&out),
        opts(false),
        |step| {
            if step % 50 == 0 {
                println!("step {step}");
            }
            if interrupt.received().is_some() {
                StepControl::Suspend
            } else {
                StepControl::Continue
            }
        },
        |_| {},
    )
    .expect("trains");
    if outcome.suspended.is_some() {
        let code = interrupt.received().map_or(1, |s| s.exit_code());
        std::process::exit(i32::from(code));
    }
}

/// Starts a child training into `dir` and waits until it reports step `at` or later.
fn child_until(dir: &Path, at: u64) -> Child {
    let mut child = Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", "child_entry", "--nocapture", "--test-threads=1"])
        .env("RESUME_CHILD_OUT", dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("child starts");
    let stdout = child.stdout.take().expect("piped");
    // The pipe is drained to its end: a child writing into a closed pipe would panic.
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(step) = line
                .strip_prefix("step ")
                .and_then(|s| s.parse::<u64>().ok())
            {
                let _ = tx.send(step);
            }
        }
    });
    while let Ok(step) = rx.recv() {
        if step >= at {
            return child;
        }
    }
    let _ = child.wait();
    panic!("the child finished before step {at}");
}

fn resume(dir: &Path) -> lanechange::eval::train::TrainOutcome {
    train_with(
        &config(),
        dir,
        opts(true),
        |_| StepControl::Continue,
        |_| {},
    )
    .expect("resumes")
}

#[test]
fn sigkill_at_three_steps_then_resume_gives_the_uninterrupted_files() {
    let reference = uninterrupted();
    for at in [650, 1500, 2600] {
        let dir = fresh_dir(&format!("kill-{at}"));
        let mut child = child_until(&dir, at);
        child.kill().expect("SIGKILL");
        child.wait().expect("reaped");
        let outcome = resume(&dir);
        let resumed = outcome
            .resumed_at
            .expect("a state was there to resume from");
        assert!(
            resumed > 0 && resumed <= at,
            "resumed at {resumed}, killed at {at}"
        );
        assert!(outcome.suspended.is_none());
        assert_eq!(outputs(&dir), reference, "killed at step {at}");
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn sigint_writes_a_state_and_exits_130_and_the_resume_matches() {
    let reference = uninterrupted();
    let dir = fresh_dir("sigint");
    let child = child_until(&dir, 900);
    let pid = child.id().to_string();
    let status = Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let out = child.wait_with_output().expect("child ends");
    assert_eq!(out.status.code(), Some(130), "exit status after SIGINT");
    assert!(
        !dir.join("final.pasac").exists(),
        "a suspended run writes no final checkpoint"
    );
    let outcome = resume(&dir);
    assert!(outcome.resumed_at.is_some_and(|s| s >= 900));
    assert_eq!(outputs(&dir), reference);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_flipped_byte_in_the_newest_state_falls_back_to_the_one_before() {
    let reference = uninterrupted();
    let dir = fresh_dir("flip");
    let mut child = child_until(&dir, 2000);
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    let states = pasac::state::StateDir::new(&dir).list().expect("listed");
    assert_eq!(states.len(), 2, "the newest two states are kept");
    let (newest, older) = (&states[0], &states[1]);
    let mut bytes = std::fs::read(&newest.1).expect("state");
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&newest.1, bytes).expect("rewritten");
    // Regression: a kill during a state's write left its temporary file, which the resumed run
    // kept (this test failed in CI when the kill landed there). Planted here so it always does.
    let stale = dir.join(".train_state_000000009000.pstate.4242.tmp");
    std::fs::write(&stale, b"half a state").expect("planted");
    let outcome = resume(&dir);
    assert!(
        !stale.exists(),
        "the resumed run removes a killed writer's temporary file"
    );
    assert_eq!(outcome.resumed_at, Some(older.0));
    assert_eq!(outcome.skipped_states.len(), 1);
    assert!(outcome.skipped_states[0].contains("checksum"));
    assert_eq!(outputs(&dir), reference);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_state_from_another_seed_or_config_is_rejected() {
    let dir = fresh_dir("other-seed");
    let mut child = child_until(&dir, 1000);
    child.kill().expect("SIGKILL");
    child.wait().expect("reaped");
    let mut other = config();
    other.seed = 8;
    let err = train_with(&other, &dir, opts(true), |_| StepControl::Continue, |_| {})
        .expect_err("another seed is refused");
    assert!(err.to_string().contains("seed: 7 vs 8"), "{err}");
    let mut other = config();
    other.pasac.gamma = 0.9;
    let err = train_with(&other, &dir, opts(true), |_| StepControl::Continue, |_| {})
        .expect_err("another config is refused");
    assert!(err.to_string().contains("pasac.gamma"), "{err}");
    let err = lanechange::eval::train::resume_config(&dir, Some(9), None, None)
        .expect_err("--seed 9 differs");
    assert!(err.to_string().contains("--seed 9"), "{err}");
    let err = lanechange::eval::train::resume_config(&dir, None, None, Some(10))
        .expect_err("fewer steps");
    assert!(err.to_string().contains("--steps 10"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_larger_step_total_continues_to_it() {
    let dir = fresh_dir("extend");
    train_with(
        &config(),
        &dir,
        opts(false),
        |_| StepControl::Continue,
        |_| {},
    )
    .expect("trains");
    let longer = lanechange::eval::train::resume_config(&dir, None, None, Some(STEPS + 600))
        .expect("a larger total");
    let outcome = train_with(&longer, &dir, opts(true), |_| StepControl::Continue, |_| {})
        .expect("continues");
    assert!(outcome.resumed_at.is_some_and(|s| s < STEPS));
    let extended = outputs(&dir);
    let direct = fresh_dir("extend-direct");
    train_with(
        &longer,
        &direct,
        opts(false),
        |_| StepControl::Continue,
        |_| {},
    )
    .expect("trains");
    assert_eq!(extended, outputs(&direct));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&direct).ok();
}

#[test]
fn an_unwritable_output_folder_fails_before_training() {
    let file = fresh_dir("not-a-folder");
    std::fs::write(&file, b"a file").expect("written");
    let mut steps = 0u64;
    let err = train_with(
        &config(),
        &file.join("out"),
        opts(false),
        |_| {
            steps += 1;
            StepControl::Continue
        },
        |_| {},
    )
    .expect_err("a folder under a file cannot be made");
    assert_eq!(steps, 0, "no step before the error: {err}");
    assert!(
        matches!(err, lanechange::eval::EvalError::Io { .. }),
        "{err}"
    );
    std::fs::remove_file(&file).ok();
}
