"""Episode replay for the rerun viewer: ``FormationEnv(render_mode="rerun", recording=...)``.

``recording`` is an ``.rrd`` path, a ``rerun.RecordingStream`` (the caller's sinks: viewer, file,
...), or None (a memory recording: ``env.recorder.rrd_bytes()``). The env calls ``reset(env)`` at
every reset, ``step(env, ...)`` after every step and ``close()`` from ``env.close()``.

Layout (episode k of a recorder, ``E = episode_<k>`` with k from 0):

- ``E/world``: the 3-D world, right-handed z-up ENU (x = east = pe, y = north = pn, z = up = h),
  declared with ``ViewCoordinates.RIGHT_HAND_Z_UP``.
  ``E/world/uav_<i>`` pose (``Transform3D``: translation and attitude, body axes FLU) with a static
  ``E/world/uav_<i>/airframe``: the airframe (boxes, one colour per UAV, labelled) and, around it, a
  wire sphere of radius d_detection (the detection range; static, moves with the UAV);
  ``E/world/trajectories`` the growing flight paths (one strip per UAV);
  ``E/world/formation`` the links between UAVs, green at d_form, yellow at |d - d_form| = d_form / 2,
  red from |d - d_form| >= d_form;
  ``E/world/obstacles`` (static spheres), ``E/world/target`` (the target point and the target area:
  the success gate on the target line pn = pn_target, +-success_distance in pe and h).
- ``E/plots/...``: one entity per plot, its series named: ``distance`` (pairs and d_form),
  ``altitude`` (UAVs and h_target), ``speed`` (UAVs and V_target), ``obstacle_distance`` (each UAV's
  nearest obstacle surface), ``reward/total`` (per UAV), ``reward/components`` (every component the
  env reports for every UAV, "<component> <uav>": single, formation, obstacle, terminal; UAV colours,
  shaded by component), ``command/attitude`` ("theta_cmd <uav>" and "phi_cmd <uav>") and
  ``command/delta_t``.
- ``E/events``: text log: episode start, obstacle contacts (start and end), termination or
  truncation with its reason.

Timeline: ``sim_time`` (seconds from the episode's reset; one agent step is scenario.agent_step). States
(pose, trajectory, distances, altitude, speed) are logged at the reset (t = 0) and after every step:
T + 1 time points for an episode of T steps. Rewards are logged at the end of their step
(t = k dt, k = 1..T) and commands at the start of the step they were applied in (t = (k-1) dt,
drawn as steps): T time points each.

Why episode prefixes: every episode of a recorder is one segment of a single recording, under its
own ``episode_<k>`` entity prefix, and the default blueprint has one tab per episode (3-D view with
the event log on the left, the paper's Figure 5 a2-a5 panels in the middle, rewards and commands on
the right). ``sim_time`` then means the time within the episode in every tab, the episodes can be
compared at the same time cursor, and one .rrd file holds a whole replay (rerun 0.41 cannot write
several recordings into one file from the SDK, and one recording with episodes laid end to end on
one timeline would lose the episode time).

Cost: steps are buffered in lists of arrays (microseconds per step). Finished episodes are sent in
batches (RerunRecorder batch_seconds: when the first of a batch has waited 10 s, every MAX_BATCH
episodes, and at close; every episode at its end for the caller's RecordingStream, a viewer): a batch
is processed at once, cheaper than one episode at a time between simulation steps, which evict
rerun's and pyarrow's code and data from the CPU caches. An episode is one chunk per entity, built
from numpy with pyarrow (rerun's archetype classes cost 50-500 us per call in Python: they are used
once per process, for the component types and the static archetypes, whose chunks are then moved to
each episode's entities); a plot's series style is in its chunk, with the values; a batch goes to
rerun in one ``send_chunks`` call. close() sends the blueprint, with every episode's tab, once: a tab
is logged by rerun.blueprint once per process into a template, and every episode's tab is that
template with its own entity prefix, title and ids, as chunks (rerun logs a blueprint with one call
per view and container, ~3 ms a tab). Until close() the file has no blueprint (the viewer lays it out
by itself), and an unclosed one lacks the episodes of the last batch. Measure it with
``recording_overhead()`` (tools/bench.py, section recording): ~1.08 (wall and CPU) for 10 JSBSim
episodes of 3 UAVs (~60 ms each) on a shared 2-core machine, ~5 ms per episode: ~1.5 ms building
the chunks, ~1.5 ms rerun's threads encoding and writing them (~20 chunks, ~120 columns: ~10 us a
column), ~1.5 ms the blueprint tab (24 chunks).
"""
from __future__ import annotations

import re
import tempfile
import time
import uuid
from pathlib import Path

import numpy as np

APP_ID = "majppo_formation"  # rerun application id (no '/' or '.'); blueprints are per application
PALETTE = np.array([(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
                    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207)], np.uint8)
REFERENCE_COLOR = (90, 90, 90)
MAX_TRAIL_POINTS = 256  # a growing trajectory strip keeps at most this many points (decimated history)
MAX_BATCH = 64  # episodes sent together at most (RerunRecorder batch_seconds)
AIRFRAME_SCALE = 4.0  # the drawn airframe is this many times the Aerosonde's size, to be seen at 1 km

# --- attitude ---------------------------------------------------------------------------------
# World NED -> ENU: x_enu = y_ned (east), y_enu = x_ned (north), z_enu = -z_ned: a rotation by pi
# about (1, 1, 0)/sqrt(2). Body FRD -> FLU: a rotation by pi about x. Quaternions are (x, y, z, w).
_Q_NED_TO_ENU = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
_Q_FLU_TO_FRD = np.array([1.0, 0.0, 0.0, 0.0])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) xyzw quaternions."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def quat_ned_frd(phi, theta, psi) -> np.ndarray:
    """xyzw quaternion of the body-FRD-to-NED rotation for ZYX Euler angles (psi, theta, phi)."""
    cr, sr = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    cp, sp = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cy, sy = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=-1)


# q -> q(NED->ENU) * q * q(FLU->FRD) is linear in q: this matrix (applied as q @ _Q_MAP).
_Q_MAP = _qmul(_qmul(_Q_NED_TO_ENU[None], np.eye(4)), _Q_FLU_TO_FRD[None])


def quat_enu_flu(phi, theta, psi) -> np.ndarray:
    """xyzw quaternion rotating body FLU vectors (x forward, y left, z up) into the ENU world,
    from the NED/FRD Euler angles: q = q(NED->ENU) * q(FRD->NED) * q(FLU->FRD)."""
    return quat_ned_frd(phi, theta, psi) @ _Q_MAP


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of (..., 4) xyzw unit quaternions."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def ned_to_enu(pos: np.ndarray) -> np.ndarray:
    """[pn, pe, h] (..., 3) -> [east, north, up]."""
    pos = np.asarray(pos, float)
    return np.stack([pos[..., 1], pos[..., 0], pos[..., 2]], axis=-1)


def link_colors(d: np.ndarray, d_form: float) -> np.ndarray:
    """RGBA uint8 of formation links: green at d_form, yellow at |d - d_form| = d_form/2, red beyond
    |d - d_form| >= d_form (scale at least 1 m)."""
    e = np.clip(np.abs(np.asarray(d, float) - d_form) / max(d_form, 1.0), 0.0, 1.0)
    r = np.clip(2 * e, 0, 1)
    g = np.clip(2 * (1 - e), 0, 1)
    out = np.empty(e.shape + (4,), np.uint8)
    out[..., 0], out[..., 1], out[..., 2], out[..., 3] = (r * 230).astype(np.uint8), (g * 200).astype(np.uint8), 40, 255
    return out


def uav_colors(n: int) -> np.ndarray:
    return PALETTE[np.arange(n) % len(PALETTE)]


def shade(colors: np.ndarray, k: int) -> np.ndarray:
    """Variant k of RGB colours, for several series of one UAV in one view: 0 as is, 1 darker,
    2 lighter, 3 much lighter, then again."""
    c = np.asarray(colors, float)
    k %= 4
    out = c if k == 0 else c * 0.55 if k == 1 else c + (255 - c) * (0.45 if k == 2 else 0.7)
    return out.round().astype(np.uint8)


# Airframe in body FLU (x forward, y left, z up), metres before AIRFRAME_SCALE: Aerosonde-like
# fuselage 1.7 m, wing span 2.9 m, tail plane and fin.
_AIRFRAME_CENTERS = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.05], [-0.75, 0.0, 0.05], [-0.75, 0.0, 0.2]])
_AIRFRAME_HALF = np.array([[0.85, 0.09, 0.09], [0.15, 1.45, 0.02], [0.08, 0.4, 0.015], [0.08, 0.015, 0.18]])


# --- arrow columns -----------------------------------------------------------------------------------
# Everything of an episode is sent as chunks built here from numpy arrays (rerun.chunk.Chunk.from_columns)
# and handed to rerun with one send_chunks call: rerun's archetype classes cost ~50-500 us per call in
# Python, which is what made recording slow; they are used only once per recorder, to learn the
# component descriptors and arrow types (and for the static archetypes, built once and cached).
class _Col:
    """A component column for Chunk.from_columns: a descriptor and an arrow list array (one list per row)."""
    __slots__ = ("descriptor", "array")

    def __init__(self, descriptor, array):
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self):
        return self.descriptor

    def as_arrow_array(self):
        return self.array


class _Time:
    """A duration index column (seconds) for Chunk.from_columns, like rerun.TimeColumn(duration=...)."""
    __slots__ = ("name", "array")

    def __init__(self, name: str, seconds):
        import pyarrow as pa

        self.name = name
        self.array = pa.array(np.round(np.asarray(seconds, float) * 1e9).astype("timedelta64[ns]"), pa.duration("ns"))

    @classmethod
    def sequence(cls, name: str, values) -> "_Time":
        """A sequence index column (integers)."""
        import pyarrow as pa

        t = cls.__new__(cls)
        t.name, t.array = name, pa.array(np.asarray(values, np.int64), pa.int64())
        return t

    def timeline_name(self) -> str:
        return self.name

    def as_arrow_array(self):
        return self.array


_KINDS: dict = {}
_STATIC: dict = {}  # RerunRecorder._cached
_UNIFORM: dict = {}  # (items, items per row) -> list offsets
_MEMO: dict = {}  # _memo
_BLUEPRINT = None  # the _BlueprintTemplate of RerunRecorder._tab


def _kind(name: str):
    """(descriptor, arrow list type, fixed-size items?) of a temporal component, e.g. "Scalars:scalars",
    learnt from rerun."""
    if not _KINDS:
        import pyarrow as pa
        import rerun as rr

        z3 = np.zeros((1, 3))
        for c in (*rr.Transform3D.columns(translation=z3, quaternion=[[0.0, 0.0, 0.0, 1.0]]),
                  *rr.Scalars.columns(scalars=np.zeros((1, 1))),
                  *rr.LineStrips3D.columns(strips=[z3], colors=[[0, 0, 0, 0]], radii=[1.0], labels=["x"]),
                  *rr.TextLog.columns(text=["x"], level=["INFO"]),
                  *rr.Ellipsoids3D.columns(centers=z3)):
            typ = c.as_arrow_array().type
            _KINDS[str(c.component_descriptor())] = (c.component_descriptor(), typ,
                                                     pa.types.is_fixed_size_list(typ.value_type))
    return _KINDS[name]


def _one_row(n: int) -> "pa.Array":
    """The list offsets of one row of n items."""
    off = _UNIFORM.get((n, n))
    if off is None:
        import pyarrow as pa

        off = _UNIFORM[n, n] = pa.array(np.array([0, n], np.int32))
    return off


def _offsets(lengths) -> "pa.Array":
    import pyarrow as pa

    off = np.zeros(len(lengths) + 1, np.int32)
    np.cumsum(lengths, out=off[1:])
    return pa.array(off)


def _column(name: str, values, per_row: int = 1, lengths=None) -> _Col:
    """Column `name` from the flat values of all rows (numpy: a (n, k) array for fixed-size items, a
    list of strings, or an arrow array), `per_row` items in every row or the given row `lengths`."""
    import pyarrow as pa

    descriptor, typ, fixed = _kind(name)
    if not isinstance(values, pa.Array):
        if fixed:
            values = pa.FixedSizeListArray.from_arrays(pa.array(np.asarray(values, np.float32).ravel()),
                                                       type=typ.value_type)
        else:
            values = pa.array(np.ravel(values) if isinstance(values, np.ndarray) else values, type=typ.value_type)
    if lengths is not None:
        off = _offsets(lengths)
    else:
        off = _UNIFORM.get((len(values), per_row))
        if off is None:
            if len(_UNIFORM) > 256:
                _UNIFORM.clear()
            off = _UNIFORM[len(values), per_row] = pa.array(np.arange(0, len(values) + 1, per_row, dtype=np.int32))
    return _Col(descriptor, pa.ListArray.from_arrays(off, values, type=typ))


def _memo(key, make):
    """make(), kept per process under key (arrays and columns that depend on shapes and names only)."""
    v = _MEMO.get(key)
    if v is None:
        if len(_MEMO) > 1024:
            _MEMO.clear()
        v = _MEMO[key] = make()
    return v


def _strips(pts: np.ndarray, offsets) -> "pa.Array":
    """The inner LineStrip3D arrow array of consecutive strips from points (n, 3); offsets: the arrow
    int32 offsets of the strips (from _offsets)."""
    import pyarrow as pa

    strip = _kind("LineStrips3D:strips")[1].value_type  # list<fixed_size_list<float, 3>>
    vecs = pa.FixedSizeListArray.from_arrays(pa.array(np.asarray(pts, np.float32).ravel()), type=strip.value_type)
    return pa.ListArray.from_arrays(offsets, vecs, type=strip)


def _rgba32(colors) -> np.ndarray:
    """(n, 4) uint8 RGBA -> rerun's packed 0xRRGGBBAA uint32."""
    c = np.asarray(colors, np.uint32)
    return (c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | c[:, 3]


def _repeated(archetype, rows: int) -> list:
    """An archetype's component batches as columns of `rows` rows, the whole batch in every row."""
    import pyarrow as pa

    out = []
    for b in archetype.as_component_batches():
        arr = b.as_arrow_array()
        n = len(arr)
        out.append(_Col(b.component_descriptor(), pa.ListArray.from_arrays(
            pa.array(np.arange(0, n * rows + 1, n, dtype=np.int32)), arr.take(pa.array(np.tile(np.arange(n), rows))))))
    return out


def _static_columns(*archetypes) -> list:
    """Archetypes' component batches as one-row columns (a static chunk's data)."""
    import pyarrow as pa

    out = []
    for a in archetypes:
        for b in (a if isinstance(a, list) else a.as_component_batches()):
            arr = b.as_arrow_array()
            out.append(_Col(b.component_descriptor(), pa.ListArray.from_arrays(pa.array([0, len(arr)], pa.int32()), arr)))
    return out


# --- the recorder -------------------------------------------------------------------------------
class RerunRecorder:
    """Buffers each episode of a FormationEnv and logs it to rerun (see the module docstring)."""

    def __init__(self, env=None, recording=None, *, blueprint: bool = True, name: str | None = None,
                 batch_seconds: float | None = None):
        """batch_seconds: finished episodes are sent in batches, when the first of a batch has waited
        that long (wall time), every MAX_BATCH episodes, and by close(); default 10 s for a file or
        memory recording, 0 (every episode when it ends) for the caller's RecordingStream (a viewer)."""
        import rerun as rr

        self._rr = rr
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
            raise TypeError(f"recording must be an .rrd path, a rerun.RecordingStream or None, got {type(recording).__name__}")
        if name:
            self.rec.send_recording_name(name)
        self.batch_seconds = float(batch_seconds if batch_seconds is not None else 10.0 if self._own else 0.0)
        self.episode = -1  # index of the episode being buffered
        self.episode_info: dict = {}  # set before a reset (e.g. {"seed": 3}); shown in the tab and the log
        self._tabs: list[tuple[str, str]] = []  # (prefix, tab name) of the episodes sent
        self._buf = None
        self._pending: list = []  # finished episodes' buffers, not sent yet
        self._pending_since = 0.0  # time.monotonic() when the first of them finished
        self._bytes = bytearray()
        self._closed = False
        self._blueprint_tabs = 0

    # -- env hooks ---------------------------------------------------------------------------
    def reset(self, env) -> None:
        self._finish()  # an unfinished previous episode
        s = env.scenario
        self.episode += 1
        x = env.uav_states
        self._buf = {
            "prefix": f"episode_{self.episode}",
            "info": dict(self.episode_info),
            "agents": list(env.possible_agents),
            "dt": float(s.agent_step),
            "obstacles": np.array(env.obstacles, float).reshape(-1, 3),
            "radius": float(s.obstacle_radius),
            "target": np.array([s.target["pn"], s.target["pe"], s.target["h"]], float),
            "d_form": float(s.d_form), "d_detection": float(s.d_detection), "V_target": float(s.V_target),
            "success_distance": float(s.success_distance), "episode_steps": int(s.episode_steps),
            "x": [x], "t": [0], "cmd": [], "reward": [], "parts": {}, "contact": [], "events": [],
        }
        self.episode_info = {}

    def step(self, env, cmds, reward, parts, contact, reason, done) -> None:
        b = self._buf
        if b is None:
            return
        # the env hands fresh arrays every step: kept as they are, stacked when the episode is sent
        b["x"].append(env.uav_states)
        b["t"].append(env.t)
        b["cmd"].append(cmds)
        b["reward"].append(reward)
        bp = b["parts"]
        for k, v in parts.items():
            if k in bp:
                bp[k].append(v)
            else:
                bp[k] = [v]
        b["contact"].append(contact)
        if reason is not None:
            b["events"].append((int(env.t), "ERROR", f"terminated at step {env.t}: {reason}"))
        elif done:
            b["events"].append((int(env.t), "INFO", f"truncated after {env.t} steps (episode_steps)"))
        if done:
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

    # -- logging -----------------------------------------------------------------------------
    def _finish(self) -> None:
        """The episode being buffered is finished: sent with the others of its batch."""
        if self._buf is not None:
            if not self._pending:
                self._pending_since = time.monotonic()
            self._pending.append(self._buf)
            self._buf = None
        if self._pending and (len(self._pending) >= MAX_BATCH
                              or time.monotonic() - self._pending_since >= self.batch_seconds):
            self._send()

    def _send(self) -> None:
        """Sends the finished episodes, all their chunks in one call (processing a batch of episodes
        at once costs less than one at a time between simulation steps, which evict rerun's and
        pyarrow's code and data from the CPU caches)."""
        pending, self._pending = self._pending, []
        chunks = []
        for b in pending:
            chunks += self._episode_chunks(b)
        if chunks:
            self.rec.send_chunks(chunks)
        if pending and not self._own and self.blueprint and not self._blueprint_tabs:
            self._send_blueprint()  # the caller's stream (a viewer) is laid out from the first episode on

    def _episode_chunks(self, b) -> list:
        """An episode's chunks, one per entity; its tab added to the blueprint's."""
        rr = self._rr
        from rerun.chunk import Chunk

        E = b["prefix"]
        agents = b["agents"]
        N = len(agents)
        X = np.array(b["x"], float)  # (S, N, 12), S = T + 1
        steps = np.array(b["t"], int)
        S, T = len(steps), len(b["cmd"])
        dt = b["dt"]
        colors = uav_colors(N)
        pos = ned_to_enu(X[:, :, 0:3])  # (S, N, 3)
        idx_state = _memo(("t", dt, steps.tobytes()), lambda: [_Time("sim_time", steps * dt)])
        chunks = []  # every entity's chunk, sent with one call at the end

        def static(path, key, make):  # a static chunk made once (per process), moved to this episode's path
            chunks.append(self._cached(key, make).with_entity_path(f"/{E}/{path}"))

        def columns(path, index, cols):
            chunks.append(Chunk.from_columns(f"{E}/{path}", index, cols))

        # static scene
        static("world", ("enu",), lambda: rr.ViewCoordinates.RIGHT_HAND_Z_UP)
        obst = ned_to_enu(b["obstacles"])
        M = len(obst)
        if M:
            chunks.append(Chunk.from_columns(f"{E}/world/obstacles", (), [
                _column("Ellipsoids3D:centers", obst, M), *self._cached(("obstacles", M, b["radius"]), lambda: rr.Ellipsoids3D(
                    radii=np.full(M, b["radius"]), colors=[(150, 150, 150, 160)], fill_mode="Solid",
                    labels=[f"obstacle {k}" for k in range(M)], show_labels=False), chunk=False)]))
        tgt = ned_to_enu(b["target"])
        sd = b["success_distance"]
        static("world/target", ("target", tuple(tgt), sd), lambda: (
            rr.Points3D([tgt], radii=[4.0], colors=[(30, 170, 30)], labels=["target"]),
            rr.Boxes3D(centers=[tgt], half_sizes=[[sd, 0.5, sd]], colors=[(30, 170, 30, 90)],
                       fill_mode="TransparentFillMajorWireframe", labels=["target area"])))
        d_det = b["d_detection"]
        for i, a in enumerate(agents):  # the airframe and, around it, the detection range
            static(f"world/{a}/airframe", ("airframe", a, i, d_det), lambda: (rr.Boxes3D(
                centers=_AIRFRAME_CENTERS * AIRFRAME_SCALE, half_sizes=_AIRFRAME_HALF * AIRFRAME_SCALE,
                colors=[colors[i]], fill_mode="Solid", labels=[a]), rr.Ellipsoids3D(
                half_sizes=[[d_det] * 3], colors=[(*colors[i], 50)], fill_mode="MajorWireframe", line_radii=[0.3])))

        # poses, trajectories, formation links
        q = quat_enu_flu(X[:, :, 6], X[:, :, 7], X[:, :, 8])  # (S, N, 4)
        for i, a in enumerate(agents):
            columns(f"world/{a}", idx_state, [_column("Transform3D:translation", pos[:, i]),
                                              _column("Transform3D:quaternion", q[:, i])])
        # (the strips' style in every row, as the strips: one chunk per entity)
        columns("world/trajectories", idx_state, [_column("LineStrips3D:strips", self._trails(pos), N), *_memo(
            ("trail style", tuple(agents), S), lambda: [
                _column("LineStrips3D:colors", np.tile(_rgba32(np.concatenate([colors, np.full((N, 1), 255)], 1)), S), N),
                _column("LineStrips3D:labels", agents * S, N), _column("LineStrips3D:radii", np.full(S, 0.8, np.float32))])])
        iu, ju = np.triu_indices(N, 1)
        P = len(iu)
        pair = np.sqrt(((pos[:, :, None, :] - pos[:, None, :, :]) ** 2).sum(-1))[:, iu, ju]  # (S, P)
        if P:
            segs = np.stack([pos[:, iu], pos[:, ju]], axis=2).reshape(S * P * 2, 3)
            columns("world/formation", idx_state, [
                _column("LineStrips3D:strips", _strips(segs, _memo(("pairs", S * P), lambda: _offsets(np.full(S * P, 2)))), P),
                _column("LineStrips3D:colors", _rgba32(link_colors(pair, b["d_form"]).reshape(-1, 4)), P),
                _memo(("link radii", S), lambda: _column("LineStrips3D:radii", np.full(S, 0.6, np.float32)))])

        # time series: one entity per plot, its series named. The series' style (SeriesLines) is in
        # every row of the chunk, as the values (rerun lets a style change over time; this one does
        # not): one chunk per plot instead of a static one besides.
        def series(path, index, values, names, cols, interpolation=None):  # cols: () -> the series' colours
            values = np.asarray(values, float)
            style = _memo(("series", path, tuple(names), interpolation, len(values)), lambda: _repeated(rr.SeriesLines(
                colors=cols(), names=names, widths=[1.5] * len(names), interpolation_mode=interpolation), len(values)))
            columns(path, index, [_column("Scalars:scalars", values, values.shape[1]), *style])

        def with_ref(values, ref):  # a constant reference series as the last column
            return np.concatenate([values, np.full((len(values), 1), ref)], axis=1)

        ref = np.array([REFERENCE_COLOR], np.uint8)
        if P:
            series("plots/distance", idx_state, with_ref(pair, b["d_form"]),
                   [f"{agents[i]}-{agents[j]}" for i, j in zip(iu, ju)] + ["d_form"],
                   lambda: np.r_[uav_colors(P), ref])
        series("plots/altitude", idx_state, with_ref(X[:, :, 2], b["target"][2]), agents + ["h_target"],
               lambda: np.r_[colors, ref])
        V = np.sqrt((X[:, :, 3:6] ** 2).sum(-1))
        series("plots/speed", idx_state, with_ref(V, b["V_target"]), agents + ["V_target"], lambda: np.r_[colors, ref])
        if M:
            c = b["obstacles"]
            dist = np.sqrt(((X[:, :, None, 0:3] - c[None, None]) ** 2).sum(-1)) - b["radius"]  # (S, N, M)
            series("plots/obstacle_distance", idx_state, dist.min(-1), agents, lambda: colors)
        if T:
            ks = steps[1:]
            idx_end = _memo(("t end", dt, ks.tobytes()), lambda: [_Time("sim_time", ks * dt)])
            idx_start = _memo(("t start", dt, ks.tobytes()), lambda: [_Time("sim_time", (ks - 1) * dt)])
            series("plots/reward/total", idx_end, np.array(b["reward"]), agents, lambda: colors)
            parts = b["parts"]  # every component of every UAV: UAV colours, shaded by component
            if parts:
                series("plots/reward/components", idx_end, np.concatenate([np.array(v) for v in parts.values()], axis=1),
                       [f"{name} {a}" for name in parts for a in agents],
                       lambda: np.concatenate([shade(colors, k) for k in range(len(parts))]))
            cmd = np.array(b["cmd"])  # (T, N, 3)
            series("plots/command/attitude", idx_start, np.concatenate([cmd[:, :, 0], cmd[:, :, 1]], axis=1),
                   [f"{name} {a}" for name in ("theta_cmd", "phi_cmd") for a in agents],
                   lambda: np.r_[colors, shade(colors, 1)], interpolation="StepAfter")
            series("plots/command/delta_t", idx_start, cmd[:, :, 2], [f"delta_t {a}" for a in agents], lambda: colors,
                   interpolation="StepAfter")

        # events
        events = [(0, "INFO", f"episode {E[8:]} starts" + "".join(f", {k} {v}" for k, v in b["info"].items())
                   + f": {N} UAVs, {M} obstacles")]
        if T and M:  # contact starts and ends
            contact = np.array(b["contact"])  # (T, N)
            change = contact != np.vstack([np.zeros((1, N), bool), contact[:-1]])
            for r, i in zip(*np.nonzero(change)):
                if contact[r, i]:
                    j = int(dist[r + 1, i].argmin())
                    events.append((int(ks[r]), "WARN", f"{agents[i]} in contact with obstacle {j} "
                                                       f"(surface distance {dist[r + 1, i, j]:.1f} m)"))
                else:
                    events.append((int(ks[r]), "INFO", f"{agents[i]} clear of the obstacles"))
        events += b["events"]
        events.sort(key=lambda e: e[0])
        columns("events", [_Time("sim_time", np.array([e[0] for e in events]) * dt)],
                [_column("TextLog:text", [e[2] for e in events]), _column("TextLog:level", [e[1] for e in events])])
        tab = f"episode {E[8:]}" + "".join(f" {k} {v}" for k, v in b["info"].items())
        self._tabs.append((E, tab))  # the blueprint, with every episode's tab, is sent by close()
        return chunks

    @staticmethod
    def _cached(key, make, chunk: bool = True):
        """Static archetypes are the same in every episode: built once per process (the key holds
        everything they are made of; building and converting are the costly part), kept as a static
        chunk to be moved to each episode's entity (Chunk.with_entity_path: a new chunk id, the same
        row) or as its one-row arrow columns (chunk=False)."""
        a = _STATIC.get((key, chunk))
        if a is None:
            from rerun.chunk import Chunk

            if len(_STATIC) > 1024:
                _STATIC.clear()
            made = make()
            a = _static_columns(*(made if isinstance(made, tuple) else (made,)))
            a = _STATIC[key, chunk] = Chunk.from_columns("/static_template", (), a) if chunk else a
        return a

    @staticmethod
    def _trails(pos: np.ndarray):
        """Growing trajectories as one arrow array of strips: row k holds, per UAV, the strip of its
        positions 0..k (decimated to MAX_TRAIL_POINTS). pos (S, N, 3)."""
        S, N, _ = pos.shape
        t_idx, u_idx, offsets = _memo(("trails", S, N), lambda: RerunRecorder._trail_index(S, N))
        return _strips(pos[t_idx, u_idx], offsets)

    @staticmethod
    def _trail_index(S: int, N: int):
        """(time index, UAV index) of every trail point, strip offsets: the layout of _trails."""
        if S <= MAX_TRAIL_POINTS:  # row k: points 0..k of every UAV
            lengths = np.repeat(np.arange(1, S + 1), N)
            starts = np.repeat(np.cumsum(lengths) - lengths, lengths)
            t_idx = np.arange(lengths.sum()) - starts
            u_idx = np.repeat(np.tile(np.arange(N), S), lengths)
        else:
            rows = [np.unique(np.linspace(0, k, min(k + 1, MAX_TRAIL_POINTS)).round().astype(np.int64)) for k in range(S)]
            lengths = np.repeat([len(r) for r in rows], N)
            t_idx = np.concatenate([np.tile(r, N) for r in rows])
            u_idx = np.concatenate([np.repeat(np.arange(N), len(r)) for r in rows])
        return t_idx, u_idx, _offsets(lengths)

    # -- blueprint -----------------------------------------------------------------------------
    @staticmethod
    def _tab(E: str, title: str):
        """One episode's tab: the 3-D view and the event log, Figure 5's a2-a5 panels, rewards and commands."""
        import rerun.blueprint as rrb

        def ts(path, name, contents="$origin/**"):
            return rrb.TimeSeriesView(origin=f"{E}/plots/{path}", name=name, contents=contents)

        left = rrb.Vertical(rrb.Spatial3DView(origin=f"{E}/world", name="3-D: x east, y north, z up (m)"),
                            rrb.TextLogView(origin=f"{E}/events", name="events"), row_shares=[4, 1])
        middle = rrb.Vertical(ts("distance", "inter-UAV distance (m)"), ts("altitude", "altitude h (m)"),
                              ts("speed", "airspeed V (m/s)"), ts("obstacle_distance", "nearest obstacle surface (m)"))
        right = rrb.Vertical(ts("reward/total", "reward per UAV"), ts("reward/components", "reward components"),
                             ts("command/attitude", "theta_cmd, phi_cmd (rad)"),
                             ts("command/delta_t", "throttle delta_t (0-1)"))
        return rrb.Horizontal(left, middle, right, column_shares=[2, 1.2, 1], name=title)

    def make_blueprint(self):
        """The blueprint as rerun.blueprint objects: one tab per episode (see _tab), the last one active."""
        import rerun.blueprint as rrb

        tabs = [self._tab(E, title) for E, title in self._tabs]
        return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=len(tabs) - 1),
                             rrb.TimePanel(timeline="sim_time"), collapse_panels=False)

    def _send_blueprint(self) -> None:
        """Sends make_blueprint()'s blueprint, built fast: rerun logs a blueprint with one log call per view
        and container (~3 ms per tab); here the tab is logged once into a template, and every tab is
        the template with its own entity prefix, title and ids, sent as chunks with one call."""
        if not self._tabs:
            return
        global _BLUEPRINT
        if _BLUEPRINT is None:
            _BLUEPRINT = _BlueprintTemplate(self._tab, self._root)
        self.rec.send_blueprint(_BLUEPRINT.blueprint(self._tabs), make_active=True, make_default=True)
        self._blueprint_tabs = len(self._tabs)

    @staticmethod
    def _root(tabs):
        import rerun.blueprint as rrb

        return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=len(tabs) - 1), rrb.TimePanel(timeline="sim_time"),
                             collapse_panels=False)


# --- fast blueprint ------------------------------------------------------------------------------
_UUID = r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"


class _Capture:
    """Stands in for a blueprint stream: keeps what rerun.blueprint objects log, as (entity path, columns)."""

    def __init__(self):
        self.items = []

    def log(self, path, entity, **_):
        batches = entity if isinstance(entity, list) else entity.as_component_batches()
        self.items.append((path, [(b.component_descriptor(), b.as_arrow_array()) for b in batches]))


class _ChunkBlueprint:
    """A blueprint made of chunks, for RecordingStream.send_blueprint (rerun's BlueprintLike protocol:
    send_blueprint creates the blueprint stream, sets its "blueprint" time and calls _log_to_stream)."""

    def __init__(self, chunks):
        self.chunks = chunks

    def to_blueprint(self):
        return self

    def _log_to_stream(self, stream) -> None:
        stream.send_chunks(self.chunks)


class _BlueprintTemplate:
    """A tab (make_tab(E, title), a rerun.blueprint container) logged once, with placeholders, and the
    blueprint root (make_root([tab])) around it. blueprint(tabs) is then the blueprint of every (E, title)
    tab: the template's items with the placeholders and the view and container ids replaced (strings
    only: entity paths, origins, queries, names, child lists), as chunks. An item whose components
    hold no placeholder (a view's contents query) is one chunk, moved to each tab's entity."""

    E, TITLE = "__episode__", "__title__"

    def __init__(self, make_tab, make_root):
        import pyarrow as pa
        from rerun.chunk import Chunk

        tab = make_tab(self.E, self.TITLE)
        cap = _Capture()
        tab._log_to_stream(cap)
        ids = sorted(set(re.findall(_UUID, " ".join(p for p, _ in cap.items))))
        pattern = re.compile("|".join([re.escape(self.E), re.escape(self.TITLE), *ids]))
        fields = {self.E: "{E}", self.TITLE: "{T}", **{i: f"{{u{k}}}" for k, i in enumerate(ids)}}

        def fmt(x: str) -> str:  # the string as a format string of the tab's E, T and ids u<k>
            return pattern.sub(lambda m: fields[m.group(0)], x.replace("{", "{{").replace("}", "}}"))

        self.n_ids = len(ids)
        self.tab_path = fmt(tab.blueprint_path())
        self.index = [_Time.sequence("blueprint", [0])]
        self.items = []  # (path format, fixed chunk or [(descriptor, string formats | None, column)])
        for p, cols in cap.items:
            fixed = all(not pa.types.is_string(a.type) or fmt(x) == x.replace("{", "{{").replace("}", "}}")
                        for _, a in cols for x in (a.to_pylist() if pa.types.is_string(a.type) else []))
            wrapped = [(d, [fmt(x) for x in a.to_pylist()] if pa.types.is_string(a.type) else None, a.type,
                        _Col(d, pa.ListArray.from_arrays(pa.array([0, len(a)], pa.int32()), a))) for d, a in cols]
            self.items.append((fmt(p), Chunk.from_columns("/blueprint_template", self.index, [w[3] for w in wrapped])
                               if fixed else wrapped))
        paths = {p for p, _ in cap.items}
        cap = _Capture()
        make_root([tab])._log_to_stream(cap)
        self.root_items = [(p, cols) for p, cols in cap.items if p not in paths]
        self.tab_path_template = tab.blueprint_path()

    def blueprint(self, tabs) -> _ChunkBlueprint:
        import pyarrow as pa
        from rerun.chunk import Chunk

        chunks, paths = [], []
        for E, title in tabs:
            m = {"E": E, "T": title, **{f"u{k}": str(uuid.uuid4()) for k in range(self.n_ids)}}
            for p, item in self.items:
                path = "/" + p.format_map(m)
                if not isinstance(item, list):
                    chunks.append(item.with_entity_path(path))
                    continue
                cols = [c if fmts is None else _Col(d, pa.ListArray.from_arrays(
                    _one_row(len(fmts)), pa.array([f.format_map(m) for f in fmts], typ)))
                        for d, fmts, typ, c in item]
                chunks.append(Chunk.from_columns(path, self.index, cols))
            paths.append(self.tab_path.format_map(m))
        for p, cols in self.root_items:  # the Tabs container lists the tabs, the last one active
            cols = [(d, pa.array(paths if str(d).endswith(":contents") else paths[-1:], a.type)
                     if pa.types.is_string(a.type) and a.to_pylist() == [self.tab_path_template] else a)
                    for d, a in cols]
            chunks.append(Chunk.from_columns(p, self.index, [_Col(d, pa.ListArray.from_arrays(
                pa.array([0, len(a)], pa.int32()), a)) for d, a in cols]))
        return _ChunkBlueprint(chunks)


# --- overhead -------------------------------------------------------------------------------------
def _cruise(env):
    cmd = np.array([0.05, 0.0, 0.6])
    return {a: cmd for a in env.possible_agents}


def _run(env, seeds) -> None:
    for seed in seeds:
        env.reset(seed=int(seed))
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(_cruise(env))
            done = any(term.values()) or any(trunc.values())


def recording_overhead(episodes: int = 10, repeats: int = 3, backend: str = "jsbsim", details: bool = False,
                       **overrides):
    """Ratio of the wall time of `episodes` episodes recorded to an .rrd file (in a temporary
    directory) to the time of the same episodes unrecorded: the best of `repeats` interleaved rounds
    on the same seeds. A recorded round includes everything recording costs: the buffering, sending
    each episode, and ``close()`` (the blueprint, the flush to disk and the file's footer); the envs
    are built and warmed up outside the timed region. ``details=True`` returns a dict with the wall
    and CPU (all threads of the process, rerun's included) times of both and the close time."""
    from .formation_env import FormationEnv

    seeds = range(episodes)
    best = {"plain_s": float("inf"), "recorded_s": float("inf"), "plain_cpu_s": float("inf"),
            "recorded_cpu_s": float("inf"), "close_s": float("inf")}
    with tempfile.TemporaryDirectory() as tmp:
        plain = FormationEnv(backend=backend, **overrides)
        rec = FormationEnv(backend=backend, render_mode="rerun", recording=Path(tmp) / "warm.rrd", **overrides)
        _run(plain, [0])  # warm up both: first JSBSim steps, rerun's first log calls and blueprint
        _run(rec, [0])
        rec.recorder.close()
        for k in range(repeats):
            rec.recorder = RerunRecorder(rec, Path(tmp) / f"r{k}.rrd")  # a new file, the same warm env
            for env in (plain, rec):
                c, t = time.process_time(), time.perf_counter()
                _run(env, seeds)
                if env is rec:
                    t_close = time.perf_counter()
                    rec.recorder.close()
                    best["close_s"] = min(best["close_s"], time.perf_counter() - t_close)
                key = "recorded" if env is rec else "plain"
                best[key + "_s"] = min(best[key + "_s"], time.perf_counter() - t)
                best[key + "_cpu_s"] = min(best[key + "_cpu_s"], time.process_time() - c)
        rec.recorder = None
        rec.close()
        plain.close()
    ratio = best["recorded_s"] / best["plain_s"]
    if details:
        return {"ratio": ratio, "cpu_ratio": best["recorded_cpu_s"] / best["plain_cpu_s"], **best,
                "episodes": episodes, "repeats": repeats, "backend": backend}
    return ratio
