"""One recorded episode as rerun chunks: the 3-D scene, the time series and the event log.

Built from the env's records (EpisodeStart, StepRecords) once the episode is over, one chunk per
entity from whole-episode arrays (recording_columns), so that recording costs little beside the
simulation. The layout it produces is described in jsbsim_env/recording/__init__.py.
"""

from __future__ import annotations

import numpy as np
import rerun as rr
from rerun.chunk import Chunk

from ..geometry import ned_to_body
from ..task.step_record import EpisodeStart, StepRecord
from .columns import TimeIndex, column, memo, offsets, repeated, rgba32, static, strips
from .frames import ned_to_enu, quat_enu_flu

PALETTE = np.array(
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    np.uint8,
)
REFERENCE_COLOR = (90, 90, 90)
MAX_TRAIL_POINTS = 256  # a growing trajectory strip keeps at most this many points (decimated history)
WIND_ARROW_SECONDS = 5.0  # a wind arrow is the air's drift in this many seconds (10 m/s: 50 m)
AIRFRAME_SCALE = 4.0  # the drawn airframe is this many times the Aerosonde's size, to be seen at 1 km

# Airframe in body FLU (x forward, y left, z up), metres before AIRFRAME_SCALE: Aerosonde-like
# fuselage 1.7 m, wing span 2.9 m, tail plane and fin.
_AIRFRAME_CENTERS = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.05], [-0.75, 0.0, 0.05], [-0.75, 0.0, 0.2]])
_AIRFRAME_HALF = np.array([[0.85, 0.09, 0.09], [0.15, 1.45, 0.02], [0.08, 0.4, 0.015], [0.08, 0.015, 0.18]])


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
    return t_idx, u_idx, offsets(lengths)


def _trails(pos: np.ndarray):
    """Growing trajectories as one arrow array of strips: row k holds, per UAV, the strip of its
    positions 0..k (decimated to MAX_TRAIL_POINTS). pos (S, N, 3)."""
    S, N, _ = pos.shape
    t_idx, u_idx, strip_offsets = memo(("trails", S, N), lambda: _trail_index(S, N))
    return strips(pos[t_idx, u_idx], strip_offsets)


def episode_chunks(prefix: str, start: EpisodeStart, steps: list[StepRecord], info: dict) -> list[Chunk]:
    """The chunks of one episode under the entity prefix `prefix` (e.g. "episode_3"); info: shown in
    the first event (e.g. {"seed": 3})."""
    E = prefix
    agents = list(start.agents)
    N = len(agents)
    X = np.array([start.states, *(r.states for r in steps)], float)  # (S, N, 12), S = T + 1
    ks = np.array([r.step for r in steps], int)  # T steps
    state_steps = np.r_[0, ks]
    S, T = len(state_steps), len(ks)
    dt = start.dt
    colors = uav_colors(N)
    pos = ned_to_enu(X[:, :, 0:3])  # (S, N, 3)
    idx_state = memo(("t", dt, state_steps.tobytes()), lambda: [TimeIndex("sim_time", state_steps * dt)])
    chunks = []  # every entity's chunk

    def put_static(path, key, make):  # a static chunk made once (per process), moved to this episode's path
        chunks.append(static(key, make).with_entity_path(f"/{E}/{path}"))

    def columns(path, index, cols):
        chunks.append(Chunk.from_columns(f"{E}/{path}", index, cols))

    # static scene
    put_static("world", ("enu",), lambda: rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    obst = ned_to_enu(start.obstacles)
    M = len(obst)
    radius = start.obstacle_radius
    if M:
        chunks.append(
            Chunk.from_columns(
                f"{E}/world/obstacles",
                (),
                [
                    column("Ellipsoids3D:centers", obst, M),
                    *static(
                        ("obstacles", M, radius),
                        lambda: rr.Ellipsoids3D(
                            radii=np.full(M, radius),
                            colors=[(150, 150, 150, 160)],
                            fill_mode="Solid",
                            labels=[f"obstacle {k}" for k in range(M)],
                            show_labels=False,
                        ),
                        chunk=False,
                    ),
                ],
            )
        )
    tgt = ned_to_enu(start.target)
    sd = start.success_distance
    put_static(
        "world/target",
        ("target", tuple(tgt), sd),
        lambda: (
            rr.Points3D([tgt], radii=[4.0], colors=[(30, 170, 30)], labels=["target"]),
            rr.Boxes3D(
                centers=[tgt],
                half_sizes=[[sd, 0.5, sd]],
                colors=[(30, 170, 30, 90)],
                fill_mode="TransparentFillMajorWireframe",
                labels=["target area"],
            ),
        ),
    )
    d_det = start.d_detection
    for i, a in enumerate(agents):  # the airframe and, around it, the detection range
        put_static(
            f"world/{a}/airframe",
            ("airframe", a, i, d_det),
            lambda a=a, i=i: (
                rr.Boxes3D(
                    centers=_AIRFRAME_CENTERS * AIRFRAME_SCALE,
                    half_sizes=_AIRFRAME_HALF * AIRFRAME_SCALE,
                    colors=[colors[i]],
                    fill_mode="Solid",
                    labels=[a],
                ),
                rr.Ellipsoids3D(
                    half_sizes=[[d_det] * 3], colors=[(*colors[i], 50)], fill_mode="MajorWireframe", line_radii=[0.3]
                ),
            ),
        )

    # poses, trajectories, formation links
    q = quat_enu_flu(X[:, :, 6], X[:, :, 7], X[:, :, 8])  # (S, N, 4)
    for i, a in enumerate(agents):
        columns(
            f"world/{a}",
            idx_state,
            [column("Transform3D:translation", pos[:, i]), column("Transform3D:quaternion", q[:, i])],
        )
    # (the strips' style in every row, as the strips: one chunk per entity)
    columns(
        "world/trajectories",
        idx_state,
        [
            column("LineStrips3D:strips", _trails(pos), N),
            *memo(
                ("trail style", tuple(agents), S),
                lambda: [
                    column(
                        "LineStrips3D:colors", np.tile(rgba32(np.concatenate([colors, np.full((N, 1), 255)], 1)), S), N
                    ),
                    column("LineStrips3D:labels", agents * S, N),
                    column("LineStrips3D:radii", np.full(S, 0.8, np.float32)),
                ],
            ),
        ],
    )
    air = None if start.air is None else np.array([start.air, *(r.air for r in steps)], float)  # (S, N, 3) NED
    if air is not None:  # the air each UAV flies in: an arrow from the UAV, its drift in WIND_ARROW_SECONDS
        drift = np.stack([air[..., 1], air[..., 0], -air[..., 2]], -1) * WIND_ARROW_SECONDS  # ENU
        columns(
            "world/wind",
            idx_state,
            [column("Arrows3D:origins", pos.reshape(-1, 3), N), column("Arrows3D:vectors", drift.reshape(-1, 3), N)],
        )
    iu, ju = np.triu_indices(N, 1)
    P = len(iu)
    pair = np.sqrt(((pos[:, :, None, :] - pos[:, None, :, :]) ** 2).sum(-1))[:, iu, ju]  # (S, P)
    if P:
        segs = np.stack([pos[:, iu], pos[:, ju]], axis=2).reshape(S * P * 2, 3)
        columns(
            "world/formation",
            idx_state,
            [
                column(
                    "LineStrips3D:strips", strips(segs, memo(("pairs", S * P), lambda: offsets(np.full(S * P, 2)))), P
                ),
                column("LineStrips3D:colors", rgba32(link_colors(pair, start.d_form).reshape(-1, 4)), P),
                memo(("link radii", S), lambda: column("LineStrips3D:radii", np.full(S, 0.6, np.float32))),
            ],
        )

    # time series: one entity per plot, its series named. The series' style (SeriesLines) is in
    # every row of the chunk, as the values (rerun lets a style change over time; this one does
    # not): one chunk per plot instead of a static one besides.
    def series(path, index, values, names, cols, interpolation=None):  # cols: () -> the series' colours
        values = np.asarray(values, float)
        style = memo(
            ("series", path, tuple(names), interpolation, len(values)),
            lambda: repeated(
                rr.SeriesLines(colors=cols(), names=names, widths=[1.5] * len(names), interpolation_mode=interpolation),
                len(values),
            ),
        )
        columns(path, index, [column("Scalars:scalars", values, values.shape[1]), *style])

    def with_ref(values, ref):  # a constant reference series as the last column
        return np.concatenate([values, np.full((len(values), 1), ref)], axis=1)

    ref = np.array([REFERENCE_COLOR], np.uint8)
    if P:
        series(
            "plots/distance",
            idx_state,
            with_ref(pair, start.d_form),
            [f"{agents[i]}-{agents[j]}" for i, j in zip(iu, ju, strict=True)] + ["d_form"],
            lambda: np.r_[uav_colors(P), ref],
        )
    series(
        "plots/altitude",
        idx_state,
        with_ref(X[:, :, 2], start.target[2]),
        agents + ["h_target"],
        lambda: np.r_[colors, ref],
    )
    V = np.sqrt((X[:, :, 3:6] ** 2).sum(-1))
    if air is None:  # calm: ground speed is airspeed
        series("plots/speed", idx_state, with_ref(V, start.V_target), agents + ["V_target"], lambda: np.r_[colors, ref])
    else:  # ground speed and, darker, airspeed (the view's V)
        rel = X[:, :, 3:6] - ned_to_body(
            X[:, :, 6].ravel(), X[:, :, 7].ravel(), X[:, :, 8].ravel(), air.reshape(-1, 3)
        ).reshape(S, N, 3)
        series(
            "plots/speed",
            idx_state,
            with_ref(np.concatenate([V, np.sqrt((rel**2).sum(-1))], axis=1), start.V_target),
            [f"{a} ground speed" for a in agents] + [f"{a} airspeed" for a in agents] + ["V_target"],
            lambda: np.r_[colors, shade(colors, 1), ref],
        )
    if M:
        c = start.obstacles
        dist = np.sqrt(((X[:, :, None, 0:3] - c[None, None]) ** 2).sum(-1)) - radius  # (S, N, M)
        series("plots/obstacle_distance", idx_state, dist.min(-1), agents, lambda: colors)
    if T:
        idx_end = memo(("t end", dt, ks.tobytes()), lambda: [TimeIndex("sim_time", ks * dt)])
        idx_start = memo(("t start", dt, ks.tobytes()), lambda: [TimeIndex("sim_time", (ks - 1) * dt)])
        series("plots/reward/total", idx_end, np.array([r.rewards for r in steps]), agents, lambda: colors)
        # every component of every UAV, whatever the reward variant names them: UAV colours, shaded by component
        names = list(dict.fromkeys(k for r in steps for k in r.reward_components))
        if names:
            missing = np.full(N, np.nan)
            parts = [np.array([r.reward_components.get(k, missing) for r in steps], float) for k in names]
            series(
                "plots/reward/components",
                idx_end,
                np.concatenate(parts, axis=1),
                [f"{name} {a}" for name in names for a in agents],
                lambda: np.concatenate([shade(colors, k) for k in range(len(names))]),
            )
        cmd = np.array([r.commands for r in steps], float)  # (T, N, 3)
        series(
            "plots/command/attitude",
            idx_start,
            np.concatenate([cmd[:, :, 0], cmd[:, :, 1]], axis=1),
            [f"{name} {a}" for name in ("theta_cmd", "phi_cmd") for a in agents],
            lambda: np.r_[colors, shade(colors, 1)],
            interpolation="StepAfter",
        )
        series(
            "plots/command/delta_t",
            idx_start,
            cmd[:, :, 2],
            [f"delta_t {a}" for a in agents],
            lambda: colors,
            interpolation="StepAfter",
        )

    # events: the start, obstacle contacts (start and end), the end
    events = [
        (
            0,
            "INFO",
            f"episode {E.removeprefix('episode_')} starts"
            + "".join(f", {k} {v}" for k, v in info.items())
            + f": {N} UAVs, {M} obstacles",
        )
    ]
    if T and M:
        contact = np.array([r.contact for r in steps], bool)  # (T, N)
        change = contact != np.vstack([np.zeros((1, N), bool), contact[:-1]])
        for r, i in zip(*np.nonzero(change), strict=True):
            if contact[r, i]:
                j = int(dist[r + 1, i].argmin())
                events.append(
                    (
                        int(ks[r]),
                        "WARN",
                        f"{agents[i]} in contact with obstacle {j} (surface distance {dist[r + 1, i, j]:.1f} m)",
                    )
                )
            else:
                events.append((int(ks[r]), "INFO", f"{agents[i]} clear of the obstacles"))
    for r in steps:
        if r.termination is not None:
            events.append((r.step, "ERROR", f"terminated at step {r.step}: {r.termination}"))
        elif r.done:
            events.append((r.step, "INFO", f"truncated after {r.step} steps (episode_steps)"))
    events.sort(key=lambda e: e[0])
    columns(
        "events",
        [TimeIndex("sim_time", np.array([e[0] for e in events]) * dt)],
        [column("TextLog:text", [e[2] for e in events]), column("TextLog:level", [e[1] for e in events])],
    )
    return chunks
