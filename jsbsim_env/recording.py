"""Episode replay for the rerun viewer: ``FormationEnv(render_mode="rerun", recording=...)``.

``recording`` is an ``.rrd`` path, a ``rerun.RecordingStream`` (the caller's sinks: viewer, file,
...), or None (a memory recording: ``env.recorder.rrd_bytes()``). The env calls ``reset(env)`` at
every reset, ``step(env, ...)`` after every step and ``close()`` from ``env.close()``.

Layout (episode k of a recorder, ``E = episode_<k>`` with k from 0):

- ``E/world``: the 3-D world, right-handed z-up ENU (x = east = pe, y = north = pn, z = up = h),
  declared with ``ViewCoordinates.RIGHT_HAND_Z_UP``.
  ``E/world/uav_<i>`` pose (``Transform3D``: translation and attitude, body axes FLU) with a static
  airframe ``E/world/uav_<i>/airframe`` (boxes, one colour per UAV, labelled);
  ``E/world/trajectories`` the growing flight paths (one strip per UAV);
  ``E/world/uav_<i>/detection`` a wire sphere of radius d_detection around the UAV (static, moves with it);
  ``E/world/formation`` the links between UAVs, green at d_form, yellow at |d - d_form| = d_form / 2,
  red from |d - d_form| >= d_form;
  ``E/world/obstacles`` (static spheres), ``E/world/target`` (the target point and the target area:
  the success gate on the target line pn = pn_target, +-success_distance in pe and h).
- ``E/plots/...``: ``distance`` (pairs and d_form), ``altitude`` (UAVs and h_target), ``speed``
  (UAVs and V_target), ``obstacle_distance`` (each UAV's nearest obstacle surface), ``reward/<part>``
  (``total`` and every component the env reports: single, formation, obstacle, terminal),
  ``command/<theta_cmd|phi_cmd|delta_t>``.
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

Cost: steps are buffered in lists of arrays (microseconds per step); the whole episode is sent with
one ``send_columns`` per entity when it ends (or at the next reset / at close for an unfinished one);
static archetypes are built once per recorder; close() sends the blueprint with every episode's tab
(about 2 ms per tab) and writes the file's footer. Measure it with ``recording_overhead()``: about
1.18 (wall and CPU) for 10 JSBSim episodes of 3 UAVs on a shared 2-core machine, 5-6 ms per episode
in the rerun SDK's per-call Python overhead (~40 calls) and ~3 ms in the blueprint.
"""
from __future__ import annotations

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


def quat_enu_flu(phi, theta, psi) -> np.ndarray:
    """xyzw quaternion rotating body FLU vectors (x forward, y left, z up) into the ENU world,
    from the NED/FRD Euler angles: q = q(NED->ENU) * q(FRD->NED) * q(FLU->FRD)."""
    q = quat_ned_frd(phi, theta, psi)
    return _qmul(_qmul(np.broadcast_to(_Q_NED_TO_ENU, q.shape), q), np.broadcast_to(_Q_FLU_TO_FRD, q.shape))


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


# --- the recorder -------------------------------------------------------------------------------
class RerunRecorder:
    """Buffers each episode of a FormationEnv and logs it to rerun (see the module docstring)."""

    def __init__(self, env=None, recording=None, *, blueprint: bool = True, name: str | None = None):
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
        self.episode = -1  # index of the episode being buffered
        self.episode_info: dict = {}  # set before a reset (e.g. {"seed": 3}); shown in the tab and the log
        self._tabs: list[tuple[str, str]] = []  # (prefix, tab name) of the episodes sent
        self._buf = None
        self._bytes = bytearray()
        self._closed = False
        self._static: dict = {}
        self._blueprint_tabs = 0

    # -- env hooks ---------------------------------------------------------------------------
    def reset(self, env) -> None:
        self._send()  # an unfinished previous episode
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
        b["x"].append(env.uav_states)
        b["t"].append(int(env.t))
        b["cmd"].append(np.array(cmds, float))
        b["reward"].append(np.array(reward, float))
        for k, v in parts.items():
            b["parts"].setdefault(k, []).append(np.array(v, float))
        b["contact"].append(np.array(contact, bool))
        if reason is not None:
            b["events"].append((int(env.t), "ERROR", f"terminated at step {env.t}: {reason}"))
        elif done:
            b["events"].append((int(env.t), "INFO", f"truncated after {env.t} steps (episode_steps)"))
        if done:
            self._send()

    def close(self) -> None:
        if self._closed:
            return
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
    def _send(self) -> None:
        b, self._buf = self._buf, None
        if b is None:
            return
        rr, rec = self._rr, self.rec
        E = b["prefix"]
        agents = b["agents"]
        N = len(agents)
        X = np.array(b["x"], float)  # (S, N, 12), S = T + 1
        steps = np.array(b["t"], int)
        T = len(b["cmd"])
        dt = b["dt"]
        colors = uav_colors(N)
        pos = ned_to_enu(X[:, :, 0:3])  # (S, N, 3)
        t_state = steps * dt
        idx_state = [rr.TimeColumn("sim_time", duration=t_state)]

        def log(path, *arch, static=True):
            rec.log(f"{E}/{path}", *arch, static=static)

        def columns(path, index, cols):
            rec.send_columns(f"{E}/{path}", indexes=index, columns=cols)

        # static scene
        log("world", self._cached(("enu",), lambda: rr.ViewCoordinates.RIGHT_HAND_Z_UP))
        obst = ned_to_enu(b["obstacles"])
        if len(obst):
            log("world/obstacles", rr.Ellipsoids3D(
                centers=obst, radii=np.full(len(obst), b["radius"]), colors=[(150, 150, 150, 160)],
                fill_mode="Solid", labels=[f"obstacle {k}" for k in range(len(obst))], show_labels=False))
        tgt = ned_to_enu(b["target"])
        sd = b["success_distance"]
        log("world/target", rr.Points3D([tgt], radii=[4.0], colors=[(30, 170, 30)], labels=["target"]),
            rr.Boxes3D(centers=[tgt], half_sizes=[[sd, 0.5, sd]], colors=[(30, 170, 30, 90)],
                       fill_mode="TransparentFillMajorWireframe", labels=["target area"]))
        d_det = b["d_detection"]
        for i, a in enumerate(agents):  # the airframe and, around it, the detection range
            log(f"world/{a}/airframe", self._cached(("airframe", a, i), lambda: rr.Boxes3D(
                centers=_AIRFRAME_CENTERS * AIRFRAME_SCALE, half_sizes=_AIRFRAME_HALF * AIRFRAME_SCALE,
                colors=[colors[i]], fill_mode="Solid", labels=[a])))
            log(f"world/{a}/detection", self._cached(("detection", a, i, d_det), lambda: rr.Ellipsoids3D(
                half_sizes=[[d_det] * 3], colors=[(*colors[i], 50)], fill_mode="MajorWireframe", line_radii=[0.3])))

        # poses, trajectories, detection ranges, formation links
        q = quat_enu_flu(X[:, :, 6], X[:, :, 7], X[:, :, 8])  # (S, N, 4)
        for i, a in enumerate(agents):
            columns(f"world/{a}", idx_state, rr.Transform3D.columns(translation=pos[:, i], quaternion=q[:, i]))
        S = len(steps)
        log("world/trajectories", self._cached(("trail", tuple(agents)), lambda: rr.LineStrips3D.from_fields(
            colors=colors, labels=agents, radii=[0.8])))
        columns("world/trajectories", idx_state, rr.LineStrips3D.columns(strips=self._trails(pos)).partition([N] * S))
        iu, ju = np.triu_indices(N, 1)
        P = len(iu)
        pair = np.sqrt(((pos[:, :, None, :] - pos[:, None, :, :]) ** 2).sum(-1))[:, iu, ju]  # (S, P)
        if P:
            segs = np.stack([pos[:, iu], pos[:, ju]], axis=2).reshape(S * P, 2, 3)
            log("world/formation", self._cached(("links",), lambda: rr.LineStrips3D.from_fields(radii=[0.6])))
            columns("world/formation", idx_state, rr.LineStrips3D.columns(
                strips=self._strips(segs.reshape(-1, 3), np.full(S * P, 2)),
                colors=link_colors(pair, b["d_form"]).reshape(-1, 4)).partition([P] * S))

        # time series: states
        def series(path, index, values, names, cols, interpolation=None):
            log(path, self._cached(("series", tuple(names), interpolation), lambda: rr.SeriesLines(
                colors=cols, names=names, widths=[1.5] * len(names), interpolation_mode=interpolation)))
            columns(path, index, rr.Scalars.columns(scalars=np.asarray(values, float)))

        ref = np.array([REFERENCE_COLOR], np.uint8)
        if P:
            series("plots/distance", idx_state, np.c_[pair, np.full(S, b["d_form"])],
                   [f"{agents[i]}-{agents[j]}" for i, j in zip(iu, ju)] + ["d_form"],
                   np.r_[uav_colors(P), ref])
        series("plots/altitude", idx_state, np.c_[X[:, :, 2], np.full(S, b["target"][2])], agents + ["h_target"],
               np.r_[colors, ref])
        V = np.sqrt((X[:, :, 3:6] ** 2).sum(-1))
        series("plots/speed", idx_state, np.c_[V, np.full(S, b["V_target"])], agents + ["V_target"], np.r_[colors, ref])
        if len(obst):
            c = b["obstacles"]
            dist = np.sqrt(((X[:, :, None, 0:3] - c[None, None]) ** 2).sum(-1)) - b["radius"]  # (S, N, M)
            series("plots/obstacle_distance", idx_state, dist.min(-1), agents, colors)

        # time series: per step
        if T:
            ks = steps[1:]
            idx_end = [rr.TimeColumn("sim_time", duration=ks * dt)]
            idx_start = [rr.TimeColumn("sim_time", duration=(ks - 1) * dt)]
            series("plots/reward/total", idx_end, np.array(b["reward"]), agents, colors)
            for k, (name, vals) in enumerate(b["parts"].items()):  # one view: UAV colours, shaded by part
                series(f"plots/reward/{name}", idx_end, np.array(vals), [f"{name} {a}" for a in agents],
                       shade(colors, k))
            cmd = np.array(b["cmd"])
            for j, name in enumerate(("theta_cmd", "phi_cmd", "delta_t")):
                series(f"plots/command/{name}", idx_start, cmd[:, :, j], [f"{name} {a}" for a in agents],
                       shade(colors, j % 2), interpolation="StepAfter")

        # events
        events = [(0, "INFO", f"episode {E[8:]} starts" + "".join(f", {k} {v}" for k, v in b["info"].items())
                   + f": {N} UAVs, {len(obst)} obstacles")]
        if T and len(obst):  # contact starts and ends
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
        es = np.array([e[0] for e in events])
        columns("events", [rr.TimeColumn("sim_time", duration=es * dt)],
                rr.TextLog.columns(text=[e[2] for e in events], level=[e[1] for e in events]))

        tab = f"episode {E[8:]}" + "".join(f" {k} {v}" for k, v in b["info"].items())
        self._tabs.append((E, tab))
        if self.blueprint and len(self._tabs) == 1:  # at once, so that an unclosed file opens laid out;
            self._send_blueprint()  # the blueprint with every episode's tab is sent by close()

    def _send_blueprint(self) -> None:
        if self._tabs:
            self.rec.send_blueprint(self.make_blueprint(), make_active=True, make_default=True)
            self._blueprint_tabs = len(self._tabs)

    def _cached(self, key, make):
        """Static archetypes are the same in every episode: built once, kept as component batches
        (building and converting are the costly part)."""
        a = self._static.get(key)
        if a is None:
            a = self._static[key] = list(make().as_component_batches())
        return a

    @staticmethod
    def _trails(pos: np.ndarray):
        """Growing trajectories as one arrow column: row k holds, per UAV, the strip of its positions
        0..k (decimated to MAX_TRAIL_POINTS). pos (S, N, 3)."""
        S, N, _ = pos.shape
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
        return RerunRecorder._strips(pos[t_idx, u_idx], lengths)

    @staticmethod
    def _strips(pts: np.ndarray, lengths: np.ndarray):
        """A LineStrip3D arrow array of consecutive strips of the given lengths from points (n, 3)."""
        import pyarrow as pa
        import rerun as rr
        from rerun.encodings import Vec3DBatch

        pts = np.ascontiguousarray(pts, np.float32)
        offsets = np.zeros(len(lengths) + 1, np.int32)
        np.cumsum(lengths, out=offsets[1:])
        inner = Vec3DBatch(pts).as_arrow_array()
        dtype = rr.components.LineStrip3DBatch._ARROW_DATATYPE
        return pa.ListArray.from_arrays(pa.array(offsets), inner, type=dtype)

    def make_blueprint(self):
        """Tabs, one per episode: the 3-D view and the event log, Figure 5's a2-a5 panels, rewards
        and commands."""
        import rerun.blueprint as rrb

        def ts(origin, name, contents="$origin/**"):
            return rrb.TimeSeriesView(origin=origin, name=name, contents=contents)

        tabs = []
        for E, title in self._tabs:
            left = rrb.Vertical(rrb.Spatial3DView(origin=f"{E}/world", name="3-D: x east, y north, z up (m)"),
                                rrb.TextLogView(origin=f"{E}/events", name="events"), row_shares=[4, 1])
            middle = rrb.Vertical(ts(f"{E}/plots/distance", "inter-UAV distance (m)"),
                                  ts(f"{E}/plots/altitude", "altitude h (m)"),
                                  ts(f"{E}/plots/speed", "airspeed V (m/s)"),
                                  ts(f"{E}/plots/obstacle_distance", "nearest obstacle surface (m)"))
            parts = [f"+ {E}/plots/reward/**", f"- {E}/plots/reward/total"]
            right = rrb.Vertical(ts(f"{E}/plots/reward/total", "reward per UAV"),
                                 ts(f"{E}/plots/reward", "reward components", contents=parts),
                                 ts(f"{E}/plots/command", "theta_cmd, phi_cmd (rad)",
                                    contents=[f"+ {E}/plots/command/theta_cmd", f"+ {E}/plots/command/phi_cmd"]),
                                 ts(f"{E}/plots/command/delta_t", "throttle delta_t (0-1)"))
            tabs.append(rrb.Horizontal(left, middle, right, column_shares=[2, 1.2, 1], name=title))
        return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=len(tabs) - 1),
                             rrb.TimePanel(timeline="sim_time"), collapse_panels=False)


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
