"""Episode replay for the rerun viewer: ``FormationEnv(render_mode="rerun", recording=...)``.

``recording`` is an ``.rrd`` path, a ``rerun.RecordingStream`` (the caller's sinks: viewer, file,
...), or None (a memory recording: ``env.recorder.rrd_bytes()``). The env hands the recorder an
``EpisodeStart`` at every reset and a ``StepRecord`` after every step (jsbsim_env.task.step_record) and
calls ``close()`` from ``env.close()``; the recorder reads nothing else of the env.

Layout (episode k of a recorder, ``E = episode_<k>`` with k from 0):

- ``E/world``: the 3-D world, right-handed z-up ENU (x = east = pe, y = north = pn, z = up = h).
  ``E/world/uav_<i>`` pose (translation and attitude, body axes FLU) with a static
  ``E/world/uav_<i>/airframe``: the airframe (one colour per UAV, labelled) inside a wire sphere of
  radius d_detection; ``E/world/trajectories`` the growing flight paths; ``E/world/wind`` (in wind)
  an arrow from each UAV, the air's drift in 5 s; ``E/world/formation`` the
  links between UAVs, green at d_form, yellow at |d - d_form| = d_form / 2, red from
  |d - d_form| >= d_form; ``E/world/obstacles`` (spheres), ``E/world/target`` (the target point
  and the success gate on the target line, +-success_distance in pe and h).
- ``E/plots/...``: one entity per plot, its series named: ``distance`` (pairs and d_form),
  ``altitude`` (UAVs and h_target), ``speed`` (UAVs and V_target; in wind "<uav> ground speed" and
  "<uav> airspeed"), ``obstacle_distance`` (each UAV's
  nearest obstacle surface), ``reward/total`` (per UAV), ``reward/components`` ("<component> <uav>"
  for every component the env reports, whatever the reward variant names them),
  ``command/attitude`` ("theta_cmd <uav>", "phi_cmd <uav>") and ``command/delta_t``.
- ``E/events``: text log: episode start, obstacle contacts (start and end), termination or
  truncation with its reason.

Timeline ``sim_time``: seconds from the episode's reset. States are logged at the reset and after
every step (T + 1 points for T steps), rewards at the end of their step, commands at the start of the
step they were applied in.

Why episode prefixes: every episode is one segment of a single recording, so ``sim_time`` is the
time within the episode in every tab, episodes can be compared at the same time cursor, and one
.rrd file holds a whole replay (the SDK writes one recording per file). The blueprint
(jsbsim_env.recording.blueprint) has one tab per episode; close() sends it, so an unclosed file has
none (the viewer then lays the entities out by itself).

Why batches: a finished episode is built into chunks (jsbsim_env.recording.episode) and sent with
the others of its batch (batch_seconds), one ``send_chunks`` call for all: processing a batch at
once costs less than one episode at a time between simulation steps.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr

from ..task.step_record import EpisodeStart, StepRecord
from .blueprint import replay_blueprint
from .episode import episode_chunks

APP_ID = "majppo_formation"  # rerun application id (no '/' or '.'); blueprints are per application
MAX_BATCH = 64  # episodes sent together at most (RerunRecorder batch_seconds)


@dataclass
class _Episode:
    prefix: str
    info: dict
    start: EpisodeStart
    steps: list[StepRecord] = field(default_factory=list)

    @property
    def title(self) -> str:
        return f"episode {self.prefix.removeprefix('episode_')}" + "".join(f" {k} {v}" for k, v in self.info.items())


class RerunRecorder:
    """Buffers each episode of an env and logs it to rerun (see the module docstring)."""

    def __init__(
        self, recording=None, *, blueprint: bool = True, name: str | None = None, batch_seconds: float | None = None
    ):
        """batch_seconds: finished episodes are sent in batches, when the first of a batch has waited
        that long (wall time), every MAX_BATCH episodes, and by close(); default 10 s for a file or
        memory recording, 0 (every episode when it ends) for the caller's RecordingStream (a viewer)."""
        self.blueprint = blueprint
        self.path: Path | None = None
        self.memory = None
        self._own = True
        if recording is None or isinstance(recording, (str, Path)):
            self.rec = rr.RecordingStream(APP_ID, recording_id=str(uuid.uuid4()))
            if recording is None:
                self.memory = self.rec.memory_recording()
            else:
                self.path = Path(recording)
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.rec.save(self.path)
        elif isinstance(recording, rr.RecordingStream):
            self.rec, self._own = recording, False
        else:
            raise TypeError(
                f"recording must be an .rrd path, a rerun.RecordingStream or None, got {type(recording).__name__}"
            )
        if name:
            self.rec.send_recording_name(name)
        self.batch_seconds = float(batch_seconds if batch_seconds is not None else 10.0 if self._own else 0.0)
        self.episode = -1  # index of the episode being buffered
        self.episode_info: dict = {}  # set before a reset (e.g. {"seed": 3}); shown in the tab and the log
        self._tabs: list[tuple[str, str]] = []  # (prefix, tab title) of the episodes sent
        self._buf: _Episode | None = None
        self._pending: list[_Episode] = []  # finished episodes, not sent yet
        self._pending_since = 0.0  # time.monotonic() when the first of them finished
        self._bytes = bytearray()
        self._closed = False
        self._blueprint_tabs = 0

    # -- env hooks ---------------------------------------------------------------------------
    def reset(self, start: EpisodeStart) -> None:
        self._finish()  # an unfinished previous episode
        self.episode += 1
        self._buf = _Episode(f"episode_{self.episode}", dict(self.episode_info), start)
        self.episode_info = {}

    def step(self, record: StepRecord) -> None:
        if self._buf is None:
            return
        self._buf.steps.append(record)
        if record.done:
            self._finish()

    def close(self) -> None:
        if self._closed:
            return
        self._finish()
        self._send()
        if self.blueprint and len(self._tabs) != self._blueprint_tabs:
            self._send_blueprint()
        self.rec.flush()
        if self.memory is not None:
            self._bytes += self.memory.drain_as_bytes()
        if self._own and self.path is not None:
            self.rec.disconnect()  # writes the file's footer
        self._closed = True

    # -- results -----------------------------------------------------------------------------
    def rrd_bytes(self) -> bytes:
        """The memory recording (recording=None) so far, as .rrd bytes."""
        if self.memory is None:
            raise RuntimeError("rrd_bytes() needs a memory recording (recording=None)")
        if not self._closed:
            self._send()
            self.rec.flush()
            self._bytes += self.memory.drain_as_bytes()
        return bytes(self._bytes)

    def save(self, path) -> Path:
        """Write the memory recording to an .rrd file."""
        path = Path(path)
        path.write_bytes(self.rrd_bytes())
        return path

    @property
    def episodes(self) -> list[str]:
        """Entity prefixes of the episodes sent so far."""
        return [p for p, _ in self._tabs]

    def make_blueprint(self):
        """The blueprint of the episodes sent so far (jsbsim_env.recording.blueprint)."""
        return replay_blueprint(self._tabs)

    # -- sending -----------------------------------------------------------------------------
    def _finish(self) -> None:
        """The episode being buffered is finished: sent with the others of its batch."""
        if self._buf is not None:
            if not self._pending:
                self._pending_since = time.monotonic()
            self._pending.append(self._buf)
            self._buf = None
        if self._pending and (
            len(self._pending) >= MAX_BATCH or time.monotonic() - self._pending_since >= self.batch_seconds
        ):
            self._send()

    def _send(self) -> None:
        """Sends the finished episodes, all their chunks in one call."""
        pending, self._pending = self._pending, []
        chunks = []
        for ep in pending:
            chunks += episode_chunks(ep.prefix, ep.start, ep.steps, ep.info)
            self._tabs.append((ep.prefix, ep.title))
        if chunks:
            self.rec.send_chunks(chunks)
        if pending and not self._own and self.blueprint and not self._blueprint_tabs:
            self._send_blueprint()  # the caller's stream (a viewer) is laid out from the first episode on

    def _send_blueprint(self) -> None:
        if self._tabs:
            self.rec.send_blueprint(self.make_blueprint(), make_active=True, make_default=True)
            self._blueprint_tabs = len(self._tabs)
