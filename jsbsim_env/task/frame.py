"""render_mode="rgb_array" / "human": a frame of the scene drawn with matplotlib (Agg), a top view
(east right, north up) and a side view (north, height) of the UAVs, the obstacles and the target."""

from __future__ import annotations

import numpy as np

SIZE = (640, 320)  # pixels (width, height)


class FrameDrawer:
    """One matplotlib figure, kept and redrawn: building a figure per frame costs more than drawing."""

    def __init__(self, size=SIZE, dpi: int = 80):
        from matplotlib.figure import Figure

        self.figure = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
        self.top, self.side = self.figure.subplots(1, 2)

    def draw(self, uav_states: np.ndarray, obstacles: np.ndarray, radius: float, target: np.ndarray, t: float):
        """(H, W, 3) uint8: `uav_states` (N, 12), `obstacles` (M, 3) centres [pn, pe, h], `target` (3,)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.patches import Circle

        pos = np.nan_to_num(np.asarray(uav_states, dtype=float)[:, 0:3])
        obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        points = np.vstack([pos, obstacles, np.asarray(target, dtype=float)[None]])
        for ax, (x, y), (xl, yl) in (
            (self.top, (1, 0), ("east (m)", "north (m)")),
            (self.side, (0, 2), ("north (m)", "height (m)")),
        ):
            ax.clear()
            for c in obstacles:
                ax.add_patch(Circle((c[x], c[y]), radius, color="0.6", alpha=0.6))
            ax.plot(target[x], target[y], "r*", markersize=12)
            ax.plot(pos[:, x], pos[:, y], "b^", markersize=7)
            lo, hi = points[:, [x, y]].min(axis=0) - radius, points[:, [x, y]].max(axis=0) + radius
            half = 0.55 * (hi - lo).max() + 1.0  # square limits: both views to scale
            mid = 0.5 * (lo + hi)
            ax.set_xlim(mid[0] - half, mid[0] + half)
            ax.set_ylim(mid[1] - half, mid[1] + half)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel(xl)
            ax.set_ylabel(yl)
        self.top.set_title(f"t = {t:.1f} s", fontsize=9)
        canvas = FigureCanvasAgg(self.figure)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()
