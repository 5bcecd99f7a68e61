"""infos="arrays": the infos that array clients (TorchRL, BenchMARL, SuperSuit) stack into tensors:
per agent the same keys at reset and at every step, each a number or a fixed-shape numeric array.
A reward term, a metric not yet valid (before the episode's last step), a command before the first
step are 0; ``episode_valid`` says when the ``episode_*`` values are the episode's."""

from __future__ import annotations

import numpy as np

from .metrics import METRIC_NAMES


def reward_names(reward_cfg) -> list[str]:
    """The reward terms of ``infos[agent]["reward_components"]`` (the terminal cost included)."""
    if reward_cfg.variant == "mission":
        names = ["slot", "formation", "altitude", "speed", "obstacle"]
        if reward_cfg.mission.w_shaping:
            names.append("shaping")
    else:
        names = ["single", "formation", "obstacle"]
    return [*names, "terminal"]


def formation_infos(names, pair, obs_dist, others, parts=None, command=None, contact=None, metrics=None) -> list:
    """One dict per UAV. pair (N, N), obs_dist (N, M): the distances now; parts (term -> (N,)),
    command (N, 3), contact (N,): the step's (None at reset); metrics (metric -> float): the
    episode's, at its last step."""
    n, m = obs_dist.shape
    out = []
    for i in range(n):
        info = {f"reward_{k}": float(parts[k][i]) if parts is not None else 0.0 for k in names}
        info["command"] = (np.zeros(3) if command is None else np.asarray(command[i], dtype=float)).copy()
        info["distance_uavs"] = pair[i, others[i]].astype(float)
        info["distance_obstacles"] = obs_dist[i].astype(float)
        info["nearest_obstacle"] = float(obs_dist[i].min()) if m else float("inf")
        info["obstacle_contact"] = bool(contact[i]) if contact is not None else False
        for k in METRIC_NAMES:
            info[f"episode_{k}"] = float(metrics[k]) if metrics is not None else 0.0
        info["episode_valid"] = metrics is not None
        out.append(info)
    return out


NAVIGATION_METRICS = ("success", "min_distance", "final_distance", "crash", "E_h", "E_v")


def navigation_info(terminal_reward: float = 0.0, metrics=None) -> dict:
    """UAVNavigationEnv's info: the crash's terminal reward (0 otherwise) and the episode metrics."""
    info = {"terminal_reward": float(terminal_reward)}
    for k in NAVIGATION_METRICS:
        info[f"episode_{k}"] = float(metrics[k]) if metrics is not None else 0.0
    info["episode_valid"] = metrics is not None
    return info
