"""Pickling and deep copies of the environments on every backend. A JSBSim FDM cannot be pickled,
and its internal state (integrators, actuators, the autopilot's memory) is more than the 12 states
it reports; so an env travels as its constructor arguments, the generator it reset its episode
with and the actions stepped since: unpickled, it is built anew and replays them, and the episode
goes on as the original's would, bit for bit (the backends are deterministic)."""

from __future__ import annotations

import copy


class Rebuildable:
    """Mixin of the envs; the env calls ``_remember(kwargs)`` in its constructor,
    ``_episode_begins(rng, options)`` in reset before drawing, ``_episode_step(action)`` in step,
    and provides ``_set_rng(rng)`` / ``_get_rng()``."""

    _ctor: dict | None = None
    _episode: tuple | None = None  # (the generator as reset found it, options, [actions])

    def _remember(self, kwargs: dict) -> None:
        self._ctor = dict(kwargs)
        self._episode = None

    def _episode_begins(self, rng, options) -> None:
        self._episode = (copy.deepcopy(rng), copy.deepcopy(options), [])

    def _episode_step(self, action) -> None:
        if self._episode is not None:
            self._episode[2].append(copy.deepcopy(action))

    def __getstate__(self):
        if self._ctor.get("render_mode") == "rerun":
            raise TypeError(
                f"{type(self).__name__} with render_mode='rerun' cannot be pickled or copied: its recording "
                "stream is not; use render_mode=None or 'rgb_array'"
            )
        return {"ctor": self._ctor, "episode": self._episode, "rng": copy.deepcopy(self._get_rng())}

    def __setstate__(self, state):
        self.__init__(**state["ctor"])
        episode = state["episode"]
        if episode is not None:
            rng, options, actions = episode
            self._set_rng(copy.deepcopy(rng))
            self.reset(options=copy.deepcopy(options))
            for a in actions:
                self.step(a)
        self._set_rng(state["rng"])
