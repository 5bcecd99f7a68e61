"""The Ray rollout backend (majppo.ray_backend), with Ray in local mode (one module-wide
``ray.init(num_cpus=2)``): same runs as the process backend, lost actors replaced, a lost cluster
stops the run with a checkpoint, clear errors without Ray or with a bad address.

Needs the optional extra ``majppo[ray]``; without Ray only the missing-Ray test runs.
"""

import os
import re
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from majppo import cli
from majppo.backends import make_backend
from majppo.policy import ActorBundle, EnvSpec
from majppo.rollout import EpisodeSpec, InlineBackend, WorkerError
from majppo.toy import ToyFormationEnv
from majppo.trainer import Trainer
from majppo_helpers import TOY, read_rows, toy_config

TOY_YAML = str(Path(__file__).parents[1] / "configs/train/toy.yaml")
RUN = ["train.iterations=2", "train.seed=7", "train.eval_episodes=2", "train.workers=2"]


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    if started:
        ray.shutdown()


@pytest.fixture(scope="module")
def process_rows(tmp_path_factory):
    """metrics.csv and eval.csv rows of the reference run on the process backend."""
    d = tmp_path_factory.mktemp("ref")
    tr = Trainer(toy_config(*RUN, "train.rollout=process"), d, progress=False)
    tr.train()
    tr.close()
    return read_rows(d / "metrics.csv"), read_rows(d / "eval.csv")


def _run(cfg, d):
    tr = Trainer(cfg, d, progress=False)
    try:
        tr.train()
    finally:
        tr.close()
    return read_rows(d / "metrics.csv"), read_rows(d / "eval.csv")


def _sets(*kv):
    return [x for item in kv for x in ("--set", item)]


def _weights(cfg):
    return ActorBundle(cfg, EnvSpec.from_env(ToyFormationEnv())).get_weights()


def _same(got, ref):
    assert [e.index for e in got] == [e.index for e in ref]
    for x, y in zip(got, ref, strict=True):
        assert x.seed == y.seed and np.array_equal(x.rewards, y.rewards)
        assert all(np.array_equal(p, q) for p, q in zip(x.actions, y.actions, strict=True))


def test_ray_run_equals_process_run(ray_local, tmp_path, process_rows):
    metrics, evals = process_rows
    assert len(metrics) == 2 and [r["iteration"] for r in evals] == ["0", "1", "2"]
    assert _run(toy_config(*RUN, "train.rollout=ray"), tmp_path / "r2") == process_rows
    # and with one actor: the data do not depend on the number of actors
    assert _run(toy_config(*RUN, "train.rollout=ray", "train.workers=1"), tmp_path / "r1") == process_rows
    assert not (tmp_path / "r2/events.log").exists()  # no fault, nothing logged


@pytest.mark.slow
def test_actors_run_elsewhere_and_match_inline(ray_local):
    cfg = toy_config("train.rollout=ray", "train.ray_cpus_per_worker=0.5")
    w, specs = _weights(cfg), [EpisodeSpec(k, 100 + k) for k in range(10)]
    with pytest.raises(WorkerError, match="3 rollout actors of 1 CPUs .* need 3 CPUs; the Ray cluster has 2"):
        make_backend(toy_config("train.rollout=ray"), workers=3)
    with make_backend(cfg, workers=3) as b:
        assert len(b.actors) == 3 and os.getpid() not in {i["pid"] for i in b.info}
        got = b.collect(w, specs)
        again = b.collect(w, specs, deterministic=True)
    with InlineBackend(cfg) as b:
        _same(got, b.collect(w, specs))
        _same(again, b.collect(w, specs, deterministic=True))


@pytest.mark.parametrize(
    "how", ["exit", pytest.param("hang", marks=pytest.mark.slow), pytest.param("ray.kill", marks=pytest.mark.slow)]
)
def test_lost_actor_is_replaced_and_its_block_collected_again(ray_local, tmp_path, how):
    once = tmp_path / "failed"
    extra = {
        "exit": [f"env.overrides={{fail_mode: exit, fail_at_step: 3, fail_once_file: '{once}'}}"],
        "hang": [
            f"env.overrides={{fail_mode: hang, fail_at_step: 3, fail_once_file: '{once}'}}",
            "train.worker_timeout=3",
        ],
        "ray.kill": ["env.overrides={busy_us: 4000}"],
    }[how]
    cfg = toy_config("train.rollout=ray", *extra)
    w, specs = _weights(cfg), [EpisodeSpec(k, 100 + k) for k in range(16)]
    events = []
    with make_backend(cfg, workers=2) as b:
        b.on_event = events.append
        before = {i["pid"] for i in b.info}
        if how == "ray.kill":  # 4 blocks of 4 episodes x 20 steps x 4 ms: the kill lands mid-collection
            threading.Timer(0.3, lambda: ray_local.kill(b.actors[0], no_restart=True)).start()
        t0 = time.monotonic()
        got = b.collect(w, specs)
        assert time.monotonic() - t0 < 600  # liveness bound (no hang), not a speed claim
        assert b.failures == 1 and len(events) == 1 and len({i["pid"] for i in b.info} - before) == 1
        _same(b.collect(w, specs), got)  # the replacement works on
    assert "lost" in events[0] and re.search(r"replacing it and collecting its [48] episodes again", events[0])
    if how != "ray.kill":
        assert once.exists()
    with InlineBackend(toy_config()) as ib:
        _same(got, ib.collect(w, specs))


def test_lost_actor_mid_run_is_logged_and_the_run_goes_on(ray_local, tmp_path, process_rows):
    once = tmp_path / "failed"
    # one episode of iteration 2 (seeds 7e10 + 8..15) kills its actor, once
    cfg = toy_config(
        *RUN,
        "train.rollout=ray",
        "env.overrides={fail_mode: exit, fail_at_step: 3, "
        f"fail_min_seed: 70000000008, fail_max_seed: 70000000015, fail_once_file: '{once}'}}",
    )
    assert _run(cfg, tmp_path / "r") == process_rows  # the recollected episodes are the same episodes
    log = (tmp_path / "r/events.log").read_text().splitlines()
    assert len(log) == 1 and "iteration 2: rollout actor" in log[0] and "replacing it" in log[0]


def test_env_exception_is_a_bug_not_a_fault(ray_local):
    cfg = toy_config("train.rollout=ray", "env.overrides={fail_mode: raise, fail_at_step: 3}")
    with make_backend(cfg, workers=2) as b:
        with pytest.raises(WorkerError, match="injected failure in step") as ei:
            b.collect(_weights(cfg), [EpisodeSpec(k, k) for k in range(8)])
        assert b.failures == 0 and "RayClusterError" not in type(ei.value).__name__


def test_repeated_failures_stop_the_run_with_a_checkpoint(ray_local, tmp_path, capsys):
    from majppo.checkpoint import load_checkpoint

    # every episode of iteration 2 (seeds 7e10 + 8..15) kills its actor: beyond train.ray_max_failures
    run = tmp_path / "run"
    sets = _sets(
        *TOY,
        *RUN,
        "train.iterations=3",
        "train.checkpoint_every=10",
        "train.ray_max_failures=2",
        "env.overrides={fail_mode: exit, fail_at_step: 3, fail_min_seed: 70000000008, fail_max_seed: 70000000015}",
    )
    rc = cli.main(["train", "--out", str(run), "--config", TOY_YAML, "--no-progress", "--rollout", "ray"] + sets)
    err = capsys.readouterr().err
    assert rc == 3, err
    assert "3 rollout actors lost within one collection (more than train.ray_max_failures=2)" in err
    assert "run saved at iteration 1" in err and "--resume" in err
    assert load_checkpoint(run / "checkpoints/last.pt")["iteration"] == 1
    assert len(read_rows(run / "metrics.csv")) == 1
    log = (run / "events.log").read_text()
    assert log.count("replacing it") == 2 and "giving up" in log and "rollouts failed, stopping" in log
    # the checkpoint is a good one: resumed (fixed env, process backend) it gives the uninterrupted run
    good = _sets(*TOY, *RUN, "train.iterations=3", "train.checkpoint_every=10")
    assert cli.main(["train", "--out", str(run), "--resume", "--no-progress", "--rollout", "process"] + good) == 0
    ref = tmp_path / "ref"
    assert (
        cli.main(["train", "--out", str(ref), "--config", TOY_YAML, "--no-progress", "--rollout", "process"] + good)
        == 0
    )
    assert read_rows(run / "metrics.csv") == read_rows(ref / "metrics.csv")


@pytest.mark.slow
def test_no_node_for_a_replacement_stops_clearly(ray_local, tmp_path, monkeypatch):
    """All nodes lost: a replacement actor cannot be placed (simulated: it asks for a resource that no
    node has) and the backend gives up after train.ray_start_timeout."""
    from majppo.ray_backend import RayBackend, RayClusterError

    cfg = toy_config(
        "train.rollout=ray", f"env.overrides={{fail_mode: exit, fail_at_step: 3, fail_once_file: '{tmp_path / 'f'}'}}"
    )
    with make_backend(cfg, workers=2) as b:
        b.start_timeout = 3  # train.ray_start_timeout, for the replacement only (CPUs of earlier tests' actors)
        monkeypatch.setattr(
            RayBackend,
            "_new_actor",
            lambda self: self._actor_cls.options(num_cpus=1, resources={"node_that_is_gone": 1}).remote(
                self.cfg_dict, self.record_state
            ),
        )
        t0 = time.monotonic()
        with pytest.raises(RayClusterError, match=r"did not start within 3 s .*nodes lost"):
            b.collect(_weights(cfg), [EpisodeSpec(k, k) for k in range(8)])
        assert time.monotonic() - t0 < 300  # liveness: gave up after the 3 s start timeout, not Ray's minutes


def test_without_ray_the_error_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if ray were not installed
    with pytest.raises(ImportError, match=r"pip install 'majppo\[ray\]'"):
        make_backend(toy_config("train.rollout=ray"))
    run = tmp_path / "run"
    rc = cli.main(["train", "--out", str(run), "--config", TOY_YAML, "--no-progress", "--rollout", "ray"])
    err = capsys.readouterr().err
    assert rc == 2 and "needs Ray" in err and "pip install 'majppo[ray]'" in err
    assert not run.exists()  # stopped before anything was written


def test_unreachable_address_fails_before_the_run(tmp_path, capsys):
    pytest.importorskip("ray")
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    run = tmp_path / "run"
    rc = cli.main(
        [
            "train",
            "--out",
            str(run),
            "--config",
            TOY_YAML,
            "--no-progress",
            "--rollout",
            "ray",
            "--ray-address",
            f"127.0.0.1:{port}",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and f"cannot reach the Ray cluster at 127.0.0.1:{port}" in err and "ray start --head" in err
    assert time.monotonic() - t0 < 120 and not run.exists()  # liveness: the 10 s probe, not ray.init's retries
    rc = cli.main(
        [
            "train",
            "--out",
            str(run),
            "--config",
            TOY_YAML,
            "--no-progress",
            "--rollout",
            "ray",
            "--ray-address",
            "no-port-here",
        ]
    )
    assert rc == 2 and "expected auto, local, HOST:PORT" in capsys.readouterr().err
