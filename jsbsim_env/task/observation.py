"""The observation of FormationEnv as one layout: named blocks that give the space, the vector and
its slices (``layout.slices["others"]``), so that no consumer counts indices by hand.

Blocks, in order (the first three are the paper's; the rest are switched on in ``observation:``):

- ``own``: [pn, pe, h, u, v, w]
- ``others``: the other UAVs' [pn, pe, h], in agent order (``nearest_uavs: K``: the K nearest,
  nearest first, so that the observation's size does not grow with the team)
- ``obstacle_range``: the paper's range-only sensor, the distance to every obstacle surface clipped
  at d_detection, in obstacle order (``obstacle_sensor: range``); or ``obstacles``
  (``obstacle_sensor: bearing_range``): per obstacle, nearest first, [range / d_detection, unit
  vector to the obstacle centre in the heading frame], the unit vector zero beyond d_detection; or
  the same with the vector to the centre over d_detection in place of the unit vector
  (``obstacle_sensor: position``): the miss distance of a straight course (its right and up parts)
  then reads off linearly, where the unit vector hides it in a product with the range; or
  (``obstacle_sensor: approach``) per obstacle [range / d_detection, the time to the point of the
  present straight course nearest its centre over the horizon, that point's offset from the centre
  in the heading frame over d_detection]: the miss itself, which way and how far. The horizon is
  the time the slowest UAV takes to fly d_detection. ``obstacle_order: approach`` sorts the
  obstacles by the length of that miss in place of their range: the obstacle to avoid comes first,
  not the one just passed. ``nearest_obstacles: K`` keeps the first K of the block (of the range
  sensor, the K nearest, nearest first)
- ``attitude``: phi, theta; ``heading``: sin psi, cos psi; ``time``: t / T
- ``relative``: the other UAVs' positions minus the own one in the heading frame [forward, right, up],
  the same UAVs in the same order as ``others``
- ``slot``: the own formation slot (``FormationEnv.slot_positions``) minus the own position, in the
  heading frame
- ``prior_command``: the scripted baseline's [theta, phi, delta_t] for the coming step, to which the
  action is added (``action.prior: scripted``): what the baseline will do depends on its memory of
  the episode (the obstacles it has localised from ranges), which the rest of the observation does
  not hold
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from ..geometry import approach, heading_frame


@dataclass(frozen=True)
class FlightView:
    """What one observation is made of, for E episodes of N UAVs at once."""

    x: np.ndarray  # (E, N, 12) states
    velocity: np.ndarray  # (E, N, 3) inertial velocities [north, east, up] (geometry.inertial_velocity of x)
    obstacle_distance: np.ndarray  # (E, N, M) to the surfaces
    obstacles: np.ndarray  # (E, M, 3) centres [pn, pe, h]
    slots: np.ndarray  # (E, N, 3) slot positions
    time_fraction: np.ndarray  # (E,)
    prior_command: np.ndarray | None = None  # (E, N, 3) the baseline's coming command, when it is observed


class ObservationLayout:
    """``command_box``: (low, high) of the attitude command, the bounds of the ``prior_command`` block."""

    def __init__(self, scenario, position_bound: float, altitude_bound: float, speed_bound: float, command_box=None):
        s, o = scenario, scenario.observation
        self.N, self.M, self.d_detection = s.num_uavs, s.num_obstacles, s.d_detection
        self.options = o
        K = o.nearest_uavs or self.N - 1  # other UAVs seen
        self.K_obs = o.nearest_obstacles or self.M  # obstacles seen
        P, H, V = position_bound, altitude_bound, speed_bound
        R = 2 * P  # bound of a relative horizontal position
        blocks = [
            ("own", [-P, -P, -1.0, -V, -V, -V], [P, P, H, V, V, V]),
            ("others", [-P, -P, -1.0] * K, [P, P, H] * K),
        ]
        k = self.K_obs
        if self.M and o.obstacle_sensor == "range":
            blocks.append(("obstacle_range", [0.0] * k, [s.d_detection] * k))
        elif self.M and o.obstacle_sensor == "approach":  # the miss lies within d_detection + radius
            b = 1.0 + s.obstacle_radius / s.d_detection
            blocks.append(("obstacles", [0.0, 0.0, -b, -b, -b] * k, [1.0, 1.0, b, b, b] * k))
        elif self.M:  # a detected centre lies within d_detection + radius
            b = 1.0 + s.obstacle_radius / s.d_detection if o.obstacle_sensor == "position" else 1.0
            blocks.append(("obstacles", [0.0, -b, -b, -b] * k, [1.0, b, b, b] * k))
        if o.attitude:
            blocks.append(("attitude", [-np.pi, -np.pi / 2], [np.pi, np.pi / 2]))
        if o.heading:
            blocks.append(("heading", [-1.0, -1.0], [1.0, 1.0]))
        if o.time:
            blocks.append(("time", [0.0], [1.0]))
        if o.relative:
            blocks.append(("relative", [-R, -R, -H] * K, [R, R, H] * K))
        if o.slot:
            blocks.append(("slot", [-R, -R, -H], [R, R, H]))
        if o.prior_command:
            blocks.append(("prior_command", list(command_box[0]), list(command_box[1])))
        self.slices, start = {}, 0
        for name, lo, _ in blocks:
            self.slices[name] = slice(start, start + len(lo))
            start += len(lo)
        self.low = np.array([v for _, lo, _ in blocks for v in lo], dtype=np.float32)
        self.high = np.array([v for _, _, hi in blocks for v in hi], dtype=np.float32)
        self.space = spaces.Box(self.low, self.high, dtype=np.float32)
        self._names = [name for name, _, _ in blocks]
        self._others = np.array([[j for j in range(self.N) if j != i] for i in range(self.N)], dtype=int)
        self._K = K

    @property
    def size(self) -> int:
        return int(self.low.shape[0])

    def observe(self, v: FlightView) -> np.ndarray:
        """(E, N, size) float32 observations, clipped to the space."""
        x = np.nan_to_num(v.x)
        E, N = x.shape[:2]
        pos, psi = x[..., 0:3], x[..., 8]
        others = np.broadcast_to(self._others, (E,) + self._others.shape)
        if self._K < self.N - 1:  # the K nearest, nearest first
            d = np.linalg.norm(pos[:, others[0]] - pos[:, :, None], axis=-1)
            others = np.take_along_axis(others, np.argsort(d, axis=-1, kind="stable")[..., : self._K], axis=-1)
        seen = np.take_along_axis(pos[:, None, :, :], others[..., None], axis=2)  # (E, N, K, 3)
        cols = []
        for name in self._names:
            if name == "own":
                cols.append(x[..., 0:6])
            elif name == "others":
                cols.append(seen.reshape(E, N, -1))
            elif name == "obstacle_range":
                r = v.obstacle_distance
                cols.append(np.sort(r, axis=-1)[..., : self.K_obs] if self.K_obs < self.M else r)
            elif name == "obstacles":
                cols.append(self._nearest_obstacles(pos, psi, v))
            elif name == "attitude":
                cols.append(x[..., 6:8])
            elif name == "heading":
                cols += [np.sin(psi)[..., None], np.cos(psi)[..., None]]
            elif name == "time":
                cols.append(np.broadcast_to(np.asarray(v.time_fraction, dtype=float)[:, None, None], (E, N, 1)))
            elif name == "relative":
                cols.append(heading_frame(seen - pos[:, :, None], psi).reshape(E, N, -1))
            elif name == "slot":
                cols.append(heading_frame((v.slots - pos)[:, :, None], psi).reshape(E, N, -1))
            elif name == "prior_command":
                cols.append(v.prior_command)
        return np.clip(np.concatenate(cols, axis=-1), self.low, self.high).astype(np.float32)

    def _nearest_obstacles(self, pos, psi, v: FlightView) -> np.ndarray:
        o = self.options
        E, N = pos.shape[:2]
        rng = np.clip(v.obstacle_distance, 0.0, self.d_detection)
        seen = rng < self.d_detection
        if "approach" in (o.obstacle_sensor, o.obstacle_order):
            vel = np.nan_to_num(v.velocity)
            # the straight course over the time the slowest UAV of the episode takes to fly d_detection
            horizon = self.d_detection / np.maximum(np.linalg.norm(vel, axis=-1).min(axis=-1), 1.0)
            t_ca, miss = approach(pos, vel, v.obstacles, horizon)
        if o.obstacle_sensor == "approach":
            cols = [t_ca[..., None] / horizon[:, None, None, None], heading_frame(miss, psi) / self.d_detection]
        else:
            d = heading_frame(v.obstacles[:, None, :, :] - pos[:, :, None, :], psi)  # (E, N, M, 3) to the centres
            if o.obstacle_sensor == "position":
                cols = [d / self.d_detection]
            else:
                cols = [d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)]
        feats = np.where(seen[..., None], np.concatenate(cols, axis=-1), 0.0)
        # nearest first, or the nearest the present course comes first; the network sees no obstacle index
        key = np.where(seen, np.linalg.norm(miss, axis=-1), np.inf) if o.obstacle_order == "approach" else rng
        order = np.argsort(key, axis=-1, kind="stable")
        rng = np.take_along_axis(rng, order, axis=-1) / self.d_detection
        feats = np.take_along_axis(feats, order[..., None], axis=-2)
        return np.concatenate([rng[..., None], feats], axis=-1)[:, :, : self.K_obs].reshape(E, N, -1)
