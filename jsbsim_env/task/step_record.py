"""What an env hands its rerun recorder: the start of an episode and each step, as plain data.

The recorder draws these records and reads nothing else, so any env can be recorded by building
them (FormationEnv, UAVNavigationEnv, a test) without offering the recorder a view of its
attributes. Positions are NED [pn, pe, h] in metres, states the UAV's 12 states (SI, rad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class EpisodeStart:
    """An episode at its reset, and the scenario constants the recording draws."""

    agents: tuple[str, ...]  # the UAVs' names, one per row of the states
    states: np.ndarray  # (N, 12) at the reset
    dt: float  # seconds per agent step
    obstacles: np.ndarray  # (M, 3) obstacle centres
    obstacle_radius: float
    target: np.ndarray  # (3,) the target point
    V_target: float
    d_form: float  # the formation distance (link colours, the distance plot's reference)
    d_detection: float  # the detection range, drawn around each UAV
    success_distance: float  # the half-size of the target gate
    air: np.ndarray | None = None  # (N, 3) north-east-down air velocity at the reset; None: calm

    @classmethod
    def of(cls, scenario, agents, states, obstacles, dt: float | None = None, air=None) -> EpisodeStart:
        """The start of an episode of `scenario` (dt: its agent_step unless given; air: the UAVs'
        north-east-down air velocity, UAVBackend.air)."""
        s = scenario
        return cls(
            tuple(agents),
            np.asarray(states, float),
            float(s.agent_step if dt is None else dt),
            np.asarray(obstacles, float).reshape(-1, 3),
            float(s.obstacle_radius),
            np.asarray(s.target_position, float),
            float(s.V_target),
            float(s.d_form),
            float(s.d_detection),
            float(s.success_distance),
            None if air is None else np.asarray(air, float).reshape(-1, 3),
        )


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One agent step, as it ended."""

    step: int  # agent steps since the reset: 1 after the first
    states: np.ndarray  # (N, 12) after the step
    commands: np.ndarray  # (N, 3) [theta_cmd, phi_cmd, delta_t] applied (NaN where not commanded)
    rewards: np.ndarray  # (N,) the step's reward
    reward_components: dict  # name -> (N,): the reward variant's terms, any names
    contact: np.ndarray  # (N,) bool: in contact with an obstacle
    termination: str | None  # why the episode terminated at this step, or None
    done: bool  # the episode ended here (terminated or truncated)
    air: np.ndarray | None = None  # (N, 3) north-east-down air velocity of the step's last frame; None: calm
