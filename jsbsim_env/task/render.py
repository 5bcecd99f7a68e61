"""render_mode="rerun" for both environments: every episode goes to a RerunRecorder, which the env
feeds with EpisodeStart and StepRecord records (jsbsim_env.task.step_record)."""

from __future__ import annotations


class RerunRendering:
    recorder = None

    def _init_rendering(self, render_mode: str | None, recording) -> None:
        if render_mode not in (None, "rerun"):
            raise ValueError(f"render_mode {render_mode!r} is not supported; use None or 'rerun'")
        self.render_mode = render_mode
        self.recorder = None
        if render_mode == "rerun":
            from ..recording import RerunRecorder

            self.recorder = RerunRecorder(recording)

    def render(self):
        """Every step is already recorded: nothing to return."""
        if self.render_mode is None:
            raise ValueError("render() needs render_mode='rerun'")

    def close(self):
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
