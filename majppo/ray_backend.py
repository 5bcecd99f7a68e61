"""Rollouts on a Ray cluster: ``RayBackend``, a ``RolloutBackend`` whose workers are Ray actors.

Ray is optional (``pip install 'majppo[ray]'``); this module imports it only when a backend is built,
so it can be imported (and its errors caught) without Ray.

- Every actor builds its own envs from the configuration on its own node (``_EnvPool``, as a process
  worker does): no env or JSBSim object crosses a process boundary, only dicts of numpy arrays
  (weights) and ``Episode`` objects (data).
- Weights go out once per collection with ``ray.put``; the actors receive the reference (wrapped in a
  list so that Ray does not resolve it per call) and fetch it once.
- The batch is cut into its inference blocks (``train.inference_batch`` episodes each), handed to
  actors a block at a time (up to two in flight per actor, so that an actor never waits for a round
  trip) and gathered as they finish (``ray.wait``): a slow or busy node gets fewer blocks. The
  blocks, seeds and noise are those of the other backends, so the data are the same bit for bit
  whatever the number of actors or which actor ran a block.
- Faults: an actor that dies (``RayActorError``: process crash, node lost) or does not answer within
  ``train.worker_timeout`` is killed, replaced by a new actor and its blocks are collected again. More
  than ``train.ray_max_failures`` losses within one collection, a replacement that cannot start within
  ``train.ray_start_timeout`` (no node left with free CPUs) or a Ray system error raise
  ``RayClusterError``; the trainer then stops with a checkpoint. An exception raised by the env
  itself is a bug, not a fault: ``WorkerError`` with the remote traceback, no retry (as in
  ``ProcessBackend``).
"""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time
from collections import deque

from .config import Config, config_from_dict
from .rollout import Episode, EpisodeSpec, RolloutBackend, WorkerError, _EnvPool

log = logging.getLogger("majppo.ray")

INSTALL_HINT = (
    "--rollout ray (train.rollout=ray) needs Ray, an optional extra of this package: "
    "pip install 'majppo[ray]'  (from a checkout: pip install -e '.[ray]'; or directly: "
    "pip install 'ray[default]>=2.40,<3')"
)
PIPELINE = 2  # tasks in flight per actor: the next block is already there when one is sent back
PROBE_TIMEOUT = 10.0  # seconds to reach HOST:PORT before ray.init (which retries for minutes)


class RayClusterError(WorkerError):
    """The Ray cluster cannot be reached, or is lost (no node can run actors, repeated failures)."""


def import_ray():
    """``ray``, or ImportError with the install command."""
    try:
        import ray
    except ImportError as e:  # also when sys.modules["ray"] is None
        raise ImportError(f"{INSTALL_HINT} [import ray: {e}]") from None
    return ray


def resolve_address(cfg: Config) -> str:
    """``local`` (a new local instance), ``auto`` or a concrete address."""
    return cfg.train.ray_address or os.environ.get("RAY_ADDRESS") or "local"


def preflight(cfg: Config) -> None:
    """Fail fast, before a run starts: Ray importable, a concrete HOST:PORT reachable over TCP."""
    import_ray()
    addr = resolve_address(cfg)
    if addr in ("local", "auto"):
        return
    hostport = addr.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        raise RayClusterError(f"train.ray_address {addr!r}: expected auto, local, HOST:PORT or ray://HOST:PORT")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=PROBE_TIMEOUT).close()
    except OSError as e:
        raise RayClusterError(
            f"cannot reach the Ray cluster at {addr} ({e}); is the head node up (ray start --head "
            "--port=PORT) and the port open? Check train.ray_address / --ray-address"
        ) from None


class _RolloutActor:
    """The body of one Ray actor (wrapped with ``ray.remote`` at run time)."""

    def __init__(self, cfg_dict: dict, record_state: bool):
        import torch

        torch.set_num_threads(1)
        cfg = config_from_dict(cfg_dict)
        self.pool = pool = _EnvPool(cfg)
        pool.venv(1)  # build an env now: a broken node fails at start, not mid-run
        self.record_state = record_state
        self._wid, self._w = None, None

    def ready(self) -> dict:
        return {"pid": os.getpid(), "node": socket.gethostname()}

    def run(self, wref: list, specs: list[EpisodeSpec], deterministic: bool) -> list[Episode]:
        import ray

        if wref[0].hex() != self._wid:  # weights fetched once per collection
            self._w, self._wid = ray.get(wref[0]), wref[0].hex()
        return self.pool.run(self._w, specs, deterministic, self.record_state)

    def close(self) -> None:
        self.pool.close()


class RayBackend(RolloutBackend):
    """Rollout workers as Ray actors (see the module docstring). ``on_event(msg)``, if set, is called
    with a line of text on every fault handled (the trainer logs it)."""

    def __init__(self, cfg: Config, workers: int | None = None, record_state: bool = False):
        ray = self.ray = import_ray()
        preflight(cfg)
        t = cfg.train
        self.cfg_dict, self.record_state = cfg.to_dict(), record_state
        self.inference_batch, self.timeout = t.inference_batch, t.worker_timeout
        self.max_failures, self.start_timeout = t.ray_max_failures, t.ray_start_timeout
        self.cpus = t.ray_cpus_per_worker
        self.on_event = None
        self.failures = 0  # actor losses handled over the backend's life
        self.owns_ray = False
        self.actors: list = []
        self.info: list[dict] = []
        addr = resolve_address(cfg)
        if not ray.is_initialized():
            kw = dict(num_cpus=t.ray_num_cpus, include_dashboard=False) if addr == "local" else {}
            term = signal.getsignal(signal.SIGTERM)
            try:
                ray.init(address=addr, log_to_driver=True, **kw)
            except Exception as e:  # ConnectionError (no cluster), RuntimeError, ValueError (bad address)
                raise RayClusterError(
                    f"cannot connect to Ray (train.ray_address={addr!r}): {type(e).__name__}: {e}"
                ) from None
            self.owns_ray = True
            # ray.init replaces the driver's SIGTERM handler with one that aborts the process at once: put
            # the trainer's back (finish the iteration, checkpoint, exit 130)
            if term is not None and threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGTERM, term)
        try:
            total = ray.cluster_resources().get("CPU", 0)
            n = workers or t.workers or max(1, int(total // self.cpus))
            if n * self.cpus > total + 1e-9:  # would wait for train.ray_start_timeout, then fail
                raise RayClusterError(
                    f"{n} rollout actors of {self.cpus:g} CPUs (train.ray_cpus_per_worker) need {n * self.cpus:g} "
                    f"CPUs; the Ray cluster has {total:g}. Use fewer --workers, a smaller "
                    "train.ray_cpus_per_worker, or add nodes (ray start --address=HEAD:PORT)"
                )
            self._actor_cls = ray.remote(_RolloutActor)
            self.actors = [self._new_actor() for _ in range(n)]
            self.info = [self._wait_ready(w, a) for w, a in enumerate(self.actors)]
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ actors
    def _new_actor(self):
        return self._actor_cls.options(
            num_cpus=self.cpus, max_restarts=0, max_task_retries=0, scheduling_strategy="SPREAD"
        ).remote(self.cfg_dict, self.record_state)

    def _wait_ready(self, w: int, actor) -> dict:
        ray = self.ray
        try:
            return ray.get(actor.ready.remote(), timeout=self.start_timeout)
        except ray.exceptions.GetTimeoutError:
            cpus = ray.available_resources().get("CPU", 0)
            raise RayClusterError(
                f"rollout actor {w} did not start within {self.start_timeout:.0f} s (train.ray_start_timeout); "
                f"the cluster has {cpus:g} free CPUs and each actor needs {self.cpus:g} "
                "(nodes lost, or fewer CPUs than --workers?)"
            ) from None
        except ray.exceptions.RayActorError as e:
            raise WorkerError(f"rollout actor {w} failed to start (env construction on its node):\n{e}") from None
        except ray.exceptions.RayError as e:
            raise RayClusterError(f"rollout actor {w} could not be started: {type(e).__name__}: {e}") from None

    def _event(self, msg: str) -> None:
        if self.on_event is not None:
            self.on_event(msg)
        else:
            log.warning(msg)

    def _replace(self, w: int, why: str, n_eps: int, failures: int) -> None:
        self.failures += 1
        where = self.info[w] if w < len(self.info) else {}
        msg = (
            f"rollout actor {w} (pid {where.get('pid')}, node {where.get('node')}) lost: {why}; "
            f"failure {failures} of at most {self.max_failures} in this collection"
        )
        if failures > self.max_failures:
            self._event(msg + ": giving up")
            raise RayClusterError(
                f"{failures} rollout actors lost within one collection (more than train.ray_max_failures="
                f"{self.max_failures}); last: {why}. Ray cluster lost or env crashing deterministically?"
            )
        self._event(msg + f"; replacing it and collecting its {n_eps} episodes again")
        try:
            self.ray.kill(self.actors[w], no_restart=True)
        except Exception:
            pass
        self.actors[w] = self._new_actor()
        self.info[w] = self._wait_ready(w, self.actors[w])

    # ------------------------------------------------------------------ collect
    def collect(self, weights, specs, deterministic=False):
        ray = self.ray
        if not self.actors:
            raise WorkerError("rollout backend is closed")
        W = len(self.actors)
        B = self.inference_batch or max(1, -(-len(specs) // W))
        blocks = [specs[i : i + B] for i in range(0, len(specs), B)]
        try:
            wref = ray.put(weights)  # one copy per collection, fetched once per node
        except ray.exceptions.RayError as e:
            raise RayClusterError(f"ray.put of the weights failed: {type(e).__name__}: {e}") from None
        queue: deque[int] = deque(range(len(blocks)))
        inflight: dict = {}  # ObjectRef -> (actor, block)
        busy, last = [0] * W, [time.monotonic()] * W  # tasks in flight, time of last sign of life
        results: dict[int, list[Episode]] = {}
        failures = 0

        def lost(w: int, why: str, first: int | None = None) -> None:
            nonlocal failures
            mine = [first] if first is not None else []
            mine += [inflight.pop(r)[1] for r in [r for r, (v, _) in inflight.items() if v == w]]
            failures += 1
            self._replace(w, why, sum(len(blocks[b]) for b in mine), failures)
            queue.extendleft(sorted(mine, reverse=True))
            busy[w], last[w] = 0, time.monotonic()

        while queue or inflight:
            # idle actors first; a second task per actor (hides the round trip) while work remains for all
            for depth in range(1, PIPELINE + 1):
                for w in range(W):
                    if queue and busy[w] < depth and (depth == 1 or len(queue) >= W):
                        if busy[w] == 0:
                            last[w] = time.monotonic()
                        b = queue.popleft()
                        inflight[self.actors[w].run.remote([wref], blocks[b], deterministic)] = (w, b)
                        busy[w] += 1
            try:
                ready, _ = ray.wait(list(inflight), num_returns=1, timeout=1.0)
            except ray.exceptions.RayError as e:
                raise RayClusterError(f"ray.wait failed: {type(e).__name__}: {e}") from None
            for ref in ready:
                if ref not in inflight:  # dropped with its actor just now
                    continue
                w, b = inflight.pop(ref)
                busy[w] -= 1
                last[w] = time.monotonic()
                try:
                    results[b] = ray.get(ref)
                except ray.exceptions.RayTaskError as e:  # the env (or policy) raised: a bug, no retry
                    raise WorkerError(f"rollout actor {w} raised an exception:\n{e}") from None
                except ray.exceptions.RayError as e:  # actor died, node lost, result object lost
                    lost(w, f"{type(e).__name__}: {_first_line(e)}", b)
            now = time.monotonic()
            for w in range(W):
                if busy[w] and now - last[w] > self.timeout:
                    lost(w, f"no answer within {self.timeout:.0f} s (train.worker_timeout)")
        return [ep for b in range(len(blocks)) for ep in results[b]]

    def close(self) -> None:
        ray = self.ray
        for a in self.actors:
            try:
                ray.kill(a, no_restart=True)
            except Exception:
                pass
        self.actors = []
        if self.owns_ray and ray.is_initialized():
            ray.shutdown()
        self.owns_ray = False


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0][:300] if text else ""
