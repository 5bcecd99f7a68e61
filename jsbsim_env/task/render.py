"""The render modes of both environments. "rerun": every episode goes to a RerunRecorder, which the
env feeds with EpisodeStart and StepRecord records (jsbsim_env.task.step_record); render() returns
None. "rgb_array": render() returns a frame of the scene now (jsbsim_env.task.frame); "human": the
same frame shown in a matplotlib window. No mode: render() warns and returns None, as Gymnasium's
envs do."""

from __future__ import annotations

import numpy as np
from gymnasium import logger

RENDER_MODES = ["rerun", "rgb_array", "human"]


class RerunRendering:
    recorder = None
    _drawer = None
    _window = None

    def _init_rendering(self, render_mode: str | None, recording) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode {render_mode!r} is not supported; use None or one of {RENDER_MODES}")
        self.render_mode = render_mode
        self.recorder = None
        if render_mode == "rerun":
            from ..recording import RerunRecorder

            self.recorder = RerunRecorder(recording)

    def _scene(self):
        """(uav_states (N, 12), obstacle centres (M, 3), time in s) of the scene now: the hook each env
        of this mixin defines (FormationEnv, UAVNavigationEnv)."""
        raise NotImplementedError(f"{type(self).__name__} defines no _scene(): it cannot draw a frame")

    def render(self):
        if self.render_mode is None:
            logger.warn(
                "render() was called without a render mode; construct the env with render_mode='rgb_array' "
                "(a frame), 'human' (a window) or 'rerun' (a recording)"
            )
            return None
        if self.render_mode == "rerun":
            return None  # every step is already recorded
        from .frame import FrameDrawer

        if self._drawer is None:
            self._drawer = FrameDrawer()
        s = self.scenario
        states, obstacles, t = self._scene()
        frame = self._drawer.draw(states, obstacles, s.obstacle_radius, s.target_position, t)
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._window is None:
            self._window = plt.figure("jsbsim_env").add_subplot()
            self._window.set_axis_off()
        self._window.clear()
        self._window.set_axis_off()
        self._window.imshow(frame)
        if plt.get_backend().lower() != "agg":  # a window to refresh (Agg has none)
            plt.pause(0.001)

    def close(self):
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window.figure)
            self._window = None
        self._drawer = None
