"""Interruptions of a training run: a full disk stops it with a named error and its last good
checkpoint intact and resumable; two trainers cannot write one run directory; a long run's memory
stays flat (the soak test, slow; docs/robustness.md has its figures)."""

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from majppo.checkpoint import load_checkpoint
from majppo.run_lock import RunBusyError
from majppo.trainer import Trainer
from majppo_helpers import TOY, read_rows, toy_config

ROOT = Path(__file__).parents[1]
FAST = ["train.iterations=4", "train.checkpoint_every=1", "train.eval_episodes=0"]


def _sets(*kv):
    return [a for item in kv for a in ("--set", item)]


def majppo(*args, limit_file_size=None, **kw):
    """`majppo ARGS` in a child process, its files limited to `limit_file_size` bytes (RLIMIT_FSIZE:
    a write past it fails with EFBIG, as one on a full disk fails with ENOSPC)."""

    def limit():
        if limit_file_size is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_file_size, limit_file_size))

    cmd = [sys.executable, "-m", "majppo", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(cmd, cwd=ROOT, env=env, preexec_fn=limit, text=True, **kw)


def test_a_full_disk_stops_the_run_with_its_last_checkpoint_resumable(tmp_path):
    ref = Trainer(toy_config(*FAST), tmp_path / "ref", progress=False)
    ref.train()
    ref.close()
    run = tmp_path / "run"
    part = Trainer(toy_config(*FAST), run, progress=False)
    part.train(stop_after=2)
    part.close()
    size = (run / "checkpoints/last.pt").stat().st_size
    # the next checkpoint cannot be written whole: the other files of the run stay far below the limit
    p = majppo(
        "train", "--resume", "--out", str(run), "--no-progress", limit_file_size=size // 2, stderr=subprocess.PIPE
    )
    _, err = p.communicate(timeout=600)
    assert p.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "checkpoints/last.pt: File too large" in err, err  # the first file of iteration 3's checkpoint
    assert f"{run / 'checkpoints/last.pt'} (iteration 2)" in err and "--resume" in err, err
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["iter_000001.pt", "iter_000002.pt", "last.pt"]
    assert load_checkpoint(run / "checkpoints/last.pt")["iteration"] == 2
    # with room again, --resume gives the run it would have been
    again = Trainer(toy_config(*FAST), run, resume=True, progress=False)
    again.train()
    again.close()
    assert read_rows(run / "metrics.csv") == read_rows(tmp_path / "ref/metrics.csv")


def test_a_second_trainer_on_a_run_directory_is_refused(tmp_path):
    first = Trainer(toy_config(*FAST), tmp_path / "r", progress=False)
    with pytest.raises(RunBusyError, match=f"pid {os.getpid()}"):
        Trainer(toy_config(*FAST), tmp_path / "r", progress=False)
    first.train(stop_after=1)
    with pytest.raises(RunBusyError):
        Trainer(toy_config(*FAST), tmp_path / "r", resume=True, progress=False)
    first.close()
    second = Trainer(toy_config(*FAST), tmp_path / "r", resume=True, progress=False)  # the lock is free again
    assert second.iteration == 1
    second.close()


def test_two_majppo_train_commands_cannot_both_write_one_out(tmp_path):
    out = tmp_path / "run"
    args = ["train", "--config", "toy", "--out", str(out), "--no-progress"]
    sets = _sets(*TOY, "train.iterations=100000", "train.checkpoint_every=100000", "train.eval_episodes=0")
    first = majppo(*args, *sets, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 300
        while not (out / "metrics.csv").exists():  # its first iteration is done: it holds the lock
            assert first.poll() is None, first.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.2)
        second = majppo(*args, *sets, stderr=subprocess.PIPE)
        _, err = second.communicate(timeout=300)
        assert second.returncode == 2, err
        assert f"being written by another trainer (pid {first.pid}" in err and "Traceback" not in err, err
    finally:
        first.send_signal(signal.SIGTERM)  # the first one checkpoints and stops
        first.communicate(timeout=300)
    assert first.returncode == 130
    assert load_checkpoint(out / "checkpoints/last.pt")["iteration"] >= 1


def _rss_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _iterations(metrics: Path) -> int:
    try:
        with open(metrics, "rb") as f:
            return max(0, sum(1 for _ in f) - 1)
    except OSError:
        return 0


SOAK_ITERATIONS = 2000
SOAK = [
    f"train.iterations={SOAK_ITERATIONS}",
    "train.episodes_per_iteration=2",
    "env.overrides={episode_len: 10}",
    "ppo.epochs=1",
    "ppo.minibatch_size=20",
    "model.lstm_hidden=16",
    "model.fc_hidden=16",
    "train.rollout=inline",
    "train.inference_batch=2",
    "train.num_envs=2",
    "train.checkpoint_every=100",
    "train.keep_checkpoints=2",
    "train.eval_episodes=2",
]


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the trainer's RSS from /proc")
def test_soak_a_long_run_keeps_its_memory_flat(tmp_path):
    """Thousands of iterations of the toy env (the whole trainer: rollouts, updates, metrics,
    TensorBoard, checkpoints): the trainer's RSS after the first tenth of the run grows by less than
    a few MB. The samples go to tmp_path/rss.json (and, with MAJPPO_SOAK_JSON set, to that file)."""
    out = tmp_path / "run"
    p = majppo("train", "--config", "toy", "--out", str(out), "--no-progress", *_sets(*SOAK), stderr=subprocess.PIPE)
    samples = []  # (iteration, RSS KiB)
    while p.poll() is None:
        rss, it = _rss_kib(p.pid), _iterations(out / "metrics.csv")
        if rss is not None and it > 0:
            samples.append((it, rss))
        time.sleep(0.25)
    err = p.stderr.read()
    assert p.returncode == 0, err
    report = {"iterations": SOAK_ITERATIONS, "samples": samples}
    (tmp_path / "rss.json").write_text(json.dumps(report))
    if os.environ.get("MAJPPO_SOAK_JSON"):
        Path(os.environ["MAJPPO_SOAK_JSON"]).write_text(json.dumps(report))
    warm = [r for it, r in samples if it >= SOAK_ITERATIONS // 10]
    assert len(warm) >= 20, samples
    first, last = warm[: len(warm) // 10], warm[-len(warm) // 10 :]
    growth_mib = (sum(last) / len(last) - sum(first) / len(first)) / 1024
    assert growth_mib < 8, f"RSS grew {growth_mib:.1f} MiB over the run: {samples[:: max(1, len(samples) // 20)]}"
