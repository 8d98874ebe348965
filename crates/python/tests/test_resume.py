"""lanechange.train(..., resume=True): a training process killed with SIGKILL, or stopped with
Ctrl-C, goes on from its training state to the same files, byte for byte, as a run never
stopped."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import lanechange

TINY = {
    "checkpoint_every": 500,
    "env": {"scenario": {"time_limit": 10.0}},
    "pasac": {"hidden": [16, 16], "batch_size": 32, "buffer_size": 1000, "learning_starts": 100},
}
STEPS = 1500

CHILD = """
import json, sys
import lanechange
cfg = json.loads(sys.argv[1])
def progress(m):
    print("step", m["step"], flush=True)
try:
    lanechange.train(cfg, steps=%d, seed=4, out_dir=sys.argv[2], callback=progress, every=50,
                     state_every=200)
except KeyboardInterrupt:
    sys.exit(130)
""" % STEPS


def outputs(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.suffix != ".pstate"}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    d = tmp_path_factory.mktemp("reference")
    lanechange.train(TINY, steps=STEPS, seed=4, out_dir=d, state_every=200)
    return outputs(d)


def child_until(out: Path, at: int) -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", CHILD, json.dumps(TINY), str(out)],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None
    for line in p.stdout:
        if line.startswith("step ") and int(line.split()[1]) >= at:
            return p
    p.wait()
    raise AssertionError(f"the child finished before step {at}")


def test_sigkill_then_resume_gives_the_uninterrupted_files(tmp_path, reference):
    out = tmp_path / "killed"
    p = child_until(out, 900)
    p.kill()
    p.wait()
    assert not (out / "final.pasac").exists()
    r = lanechange.train(TINY, steps=STEPS, seed=4, out_dir=out, resume=True)
    assert r["resumed_at"] is not None and 0 < r["resumed_at"] <= 900
    assert outputs(out) == reference


def test_ctrl_c_writes_a_state_raises_keyboard_interrupt_and_resumes(tmp_path, reference):
    out = tmp_path / "interrupted"
    p = child_until(out, 600)
    p.send_signal(signal.SIGINT)
    # The child drains its output to the end (a closed pipe would fail its prints).
    rest = p.communicate(timeout=120)[0]
    assert p.returncode == 130, rest
    assert list(out.glob("train_state_*.pstate")), "the state was written before the raise"
    r = lanechange.train(None, out_dir=out, resume=True)
    assert r["resumed_at"] is not None and r["resumed_at"] >= 600
    assert outputs(out) == reference


def test_resume_refuses_another_seed_and_starts_an_empty_folder(tmp_path):
    out = tmp_path / "run"
    lanechange.train(TINY, steps=300, seed=4, out_dir=out, state_every=100)
    with pytest.raises(ValueError, match="--seed 5 differs"):
        lanechange.train(TINY, steps=300, seed=5, out_dir=out, resume=True)
    fresh = lanechange.train(TINY, steps=300, seed=4, out_dir=tmp_path / "empty", resume=True)
    assert fresh["resumed_at"] is None
    assert os.path.exists(fresh["checkpoint"])
