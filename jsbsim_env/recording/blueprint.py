"""The default layout of a recording in the rerun viewer, built with rerun.blueprint.

One tab per episode, laid out like the paper's Figure 5: the 3-D view with the event log on the
left, the a2-a5 panels (inter-UAV distance, altitude, airspeed, nearest obstacle) in the middle,
rewards and commands on the right; the last episode's tab is active.
"""

from __future__ import annotations

import rerun.blueprint as rrb


def episode_tab(prefix: str, title: str) -> rrb.Container:
    """The tab of the episode under entity prefix `prefix` (e.g. "episode_3"), named `title`."""

    def plot(path, name):
        return rrb.TimeSeriesView(origin=f"{prefix}/plots/{path}", name=name, contents="$origin/**")

    left = rrb.Vertical(
        rrb.Spatial3DView(origin=f"{prefix}/world", name="3-D: x east, y north, z up (m)"),
        rrb.TextLogView(origin=f"{prefix}/events", name="events"),
        row_shares=[4, 1],
    )
    middle = rrb.Vertical(
        plot("distance", "inter-UAV distance (m)"),
        plot("altitude", "altitude h (m)"),
        plot("speed", "airspeed V (m/s)"),
        plot("obstacle_distance", "nearest obstacle surface (m)"),
    )
    right = rrb.Vertical(
        plot("reward/total", "reward per UAV"),
        plot("reward/components", "reward components"),
        plot("command/attitude", "theta_cmd, phi_cmd (rad)"),
        plot("command/delta_t", "throttle delta_t (0-1)"),
    )
    return rrb.Horizontal(left, middle, right, column_shares=[2, 1.2, 1], name=title)


def replay_blueprint(tabs: list[tuple[str, str]]) -> rrb.Blueprint:
    """The blueprint of the episodes `tabs` [(entity prefix, tab title)], on the sim_time timeline."""
    return rrb.Blueprint(
        rrb.Tabs(*(episode_tab(p, t) for p, t in tabs), active_tab=len(tabs) - 1),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )
