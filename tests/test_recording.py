"""RerunRecorder: attitude in the ENU world, what a recorded episode holds (checked with the rerun CLI),
the blueprint, recording leaves the episode unchanged, the overhead function of tools/bench.py."""

import importlib.util
import math
import shutil
import subprocess
import sys
import uuid
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from jsbsim_env.recording import RerunRecorder
from jsbsim_env.recording.blueprint import replay_blueprint
from jsbsim_env.recording.episode import link_colors
from jsbsim_env.recording.frames import ned_to_enu, quat_enu_flu, quat_to_matrix
from jsbsim_env.task.formation_env import FormationEnv
from jsbsim_env.task.navigation_env import UAVNavigationEnv
from jsbsim_env.task.step_record import EpisodeStart, StepRecord

RERUN = (
    str(Path(sys.executable).with_name("rerun"))
    if Path(sys.executable).with_name("rerun").exists()
    else shutil.which("rerun")
)
STEPS = 8
CRUISE = np.array([0.05, 0.0, 0.6])


def rerun_cli(*args) -> subprocess.CompletedProcess:
    assert RERUN, "the rerun command line (installed with rerun-sdk) is missing"
    return subprocess.run([RERUN, *args], capture_output=True, text=True, timeout=60)


def verify(path) -> None:
    r = rerun_cli("rrd", "verify", str(path))
    assert r.returncode == 0, r.stdout + r.stderr


def chunks(path) -> dict[str, list[tuple[int, str]]]:
    """entity path -> [(rows, data columns)] from `rerun rrd print`."""
    r = rerun_cli("rrd", "print", str(path))
    assert r.returncode == 0, r.stderr
    out = defaultdict(list)
    for line in r.stdout.splitlines():
        if line.startswith("Chunk(") and " rows " in line:
            rows = int(line.split(" with ")[1].split(" rows")[0])
            entity, cols = line.split(" - ", 2)[1:3]
            out[entity].append((rows, cols))
    return out


def series_names(path, entity) -> list[str]:
    """The SeriesLines names of an entity's time series (read back with rerun's rrd reader)."""
    from rerun.chunk import RrdReader

    for c in RrdReader(path).store().stream():
        rb = c.to_record_batch()
        if c.entity_path == entity and "SeriesLines:names" in rb.schema.names:
            return rb.column("SeriesLines:names")[0].as_py()
    raise AssertionError(f"no series names at {entity}")


def rows(ch, entity, column) -> int:
    return sum(n for n, cols in ch.get(entity, []) if column in cols)


def fly(env, seed, episodes=1, action=CRUISE):
    for k in range(episodes):
        env.reset(seed=seed + k)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step({a: action for a in env.possible_agents})
            done = any(term.values()) or any(trunc.values())


# --- attitude ----------------------------------------------------------------------------------
def axes(phi, theta, psi):
    """Body FLU axes (nose, left wing, up) in ENU, as the columns of the rotation."""
    R = quat_to_matrix(quat_enu_flu(phi, theta, psi))
    return R[:, 0], R[:, 1], R[:, 2]


@pytest.mark.parametrize(
    "phi, theta, psi, nose, left, up",
    [
        (0, 0, 0, [0, 1, 0], [-1, 0, 0], [0, 0, 1]),  # level, heading north: nose north, left wing west
        (0, 0, math.pi / 2, [1, 0, 0], [0, 1, 0], [0, 0, 1]),  # heading east: left wing north
        (0, 0, -math.pi / 2, [-1, 0, 0], [0, -1, 0], [0, 0, 1]),  # heading west
        (0, 0, math.pi, [0, -1, 0], [1, 0, 0], [0, 0, 1]),  # heading south
        (
            0,
            math.radians(30),
            0,
            [0, math.cos(math.radians(30)), 0.5],
            [-1, 0, 0],
            [0, -0.5, math.cos(math.radians(30))],
        ),  # nose up 30 deg (theta > 0 climbs)
        (
            math.radians(30),
            0,
            0,
            [0, 1, 0],
            [-math.cos(math.radians(30)), 0, 0.5],
            [0.5, 0, math.cos(math.radians(30))],
        ),  # right wing down 30 deg: left wing up, lift tilted east
        (
            math.radians(30),
            0,
            math.pi / 2,
            [1, 0, 0],
            [0, math.cos(math.radians(30)), 0.5],
            [0, -0.5, math.cos(math.radians(30))],
        ),  # heading east, banked right: lift tilted south
    ],
)
def test_enu_attitude_hand_cases(phi, theta, psi, nose, left, up):
    n, lw, u = axes(phi, theta, psi)
    np.testing.assert_allclose(n, nose, atol=1e-12)
    np.testing.assert_allclose(lw, left, atol=1e-12)
    np.testing.assert_allclose(u, up, atol=1e-12)


def test_enu_attitude_matches_the_ned_rotation_matrix():
    rng = np.random.default_rng(0)
    phi, theta, psi = rng.uniform(-3, 3, 50), rng.uniform(-1.4, 1.4, 50), rng.uniform(-3, 3, 50)
    q = quat_enu_flu(phi, theta, psi)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    for k in range(50):
        c, s = np.cos, np.sin
        Rz = np.array([[c(psi[k]), -s(psi[k]), 0], [s(psi[k]), c(psi[k]), 0], [0, 0, 1]])
        Ry = np.array([[c(theta[k]), 0, s(theta[k])], [0, 1, 0], [-s(theta[k]), 0, c(theta[k])]])
        Rx = np.array([[1, 0, 0], [0, c(phi[k]), -s(phi[k])], [0, s(phi[k]), c(phi[k])]])
        ned_frd = Rz @ Ry @ Rx  # body FRD -> NED
        T = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]])  # NED -> ENU
        B = np.diag([1, -1, -1])  # FLU -> FRD
        np.testing.assert_allclose(quat_to_matrix(q[k]), T @ ned_frd @ B, atol=1e-12)
        # a body-FRD velocity (u, v, w) rotated by both routes: NED then swapped to ENU
        uvw = rng.normal(size=3)
        np.testing.assert_allclose(quat_to_matrix(q[k]) @ (B @ uvw), ned_to_enu(ned_frd @ uvw * [1, 1, -1]), atol=1e-12)


def test_positions_and_link_colours():
    np.testing.assert_array_equal(ned_to_enu([[100.0, -20.0, 200.0]]), [[-20.0, 100.0, 200.0]])
    c = link_colors(np.array([50.0, 75.0, 100.0, 0.0]), 50.0)
    assert tuple(c[0, :2]) == (0, 200) and tuple(c[2, :2]) == (230, 0) and tuple(c[3, :2]) == (230, 0)
    assert c[1, 0] == 230 and c[1, 1] == 200  # half way: yellow


# --- recorded episodes -------------------------------------------------------------------------------
def test_memory_recording_verified_with_rerun_cli(tmp_path):
    env = FormationEnv(render_mode="rerun", recording=None, episode_steps=STEPS)
    rec = env.recorder
    fly(env, seed=3)
    env.close()
    path = rec.save(tmp_path / "memory.rrd")
    verify(path)
    ch = chunks(path)
    E = "/episode_0"
    for entity in [
        "world",
        "world/obstacles",
        "world/target",
        "world/trajectories",
        "world/formation",
        "events",
        "plots/distance",
        "plots/altitude",
        "plots/speed",
        "plots/obstacle_distance",
        "plots/reward/total",
        "plots/reward/components",
        "plots/command/attitude",
        "plots/command/delta_t",
    ] + [f"world/uav_{i}{part}" for i in range(3) for part in ("", "/airframe")]:
        assert f"{E}/{entity}" in ch, f"{E}/{entity} missing; entities: {sorted(ch)}"
    assert "ViewCoordinates:xyz" in ch[f"{E}/world"][0][1]
    for i in range(3):  # the airframe and, around it, the detection sphere
        assert "Boxes3D:half_sizes" in ch[f"{E}/world/uav_{i}/airframe"][0][1]
        assert "Ellipsoids3D:half_sizes" in ch[f"{E}/world/uav_{i}/airframe"][0][1]
    assert any("/viewport" == e for e in ch), "no blueprint in the file"
    # every reward component and both attitude commands of every UAV: named series
    assert series_names(path, f"{E}/plots/reward/components") == [
        f"{part} uav_{i}" for part in ("single", "formation", "obstacle", "terminal") for i in range(3)
    ]
    assert series_names(path, f"{E}/plots/command/attitude") == [
        f"{cmd} uav_{i}" for cmd in ("theta_cmd", "phi_cmd") for i in range(3)
    ]
    assert series_names(path, f"{E}/plots/command/delta_t") == [f"delta_t uav_{i}" for i in range(3)]
    assert series_names(path, f"{E}/plots/altitude") == ["uav_0", "uav_1", "uav_2", "h_target"]
    # time points: states at the reset and after each step, rewards and commands once per step
    for i in range(3):
        assert rows(ch, f"{E}/world/uav_{i}", "Transform3D:quaternion") == STEPS + 1
    for entity in ("world/trajectories", "world/formation"):
        assert rows(ch, f"{E}/{entity}", "LineStrips3D:strips") == STEPS + 1
    for entity in ("plots/distance", "plots/altitude", "plots/speed", "plots/obstacle_distance"):
        assert rows(ch, f"{E}/{entity}", "Scalars:scalars") == STEPS + 1
    for entity in ("plots/reward/total", "plots/reward/components", "plots/command/attitude", "plots/command/delta_t"):
        assert rows(ch, f"{E}/{entity}", "Scalars:scalars") == STEPS
        assert rows(ch, f"{E}/{entity}", "SeriesLines:names") == STEPS  # the style with the values


def test_file_recording_holds_every_episode_with_events(tmp_path):
    """Two episodes in one file: each under its prefix; obstacle contact and the termination logged."""
    path = tmp_path / "two.rrd"
    # a separation no UAV pair keeps: the episode ends at step 1 with its reason
    env = FormationEnv(render_mode="rerun", recording=path, episode_steps=STEPS, min_separation=1000.0)
    rec = env.recorder
    fly(env, seed=0, episodes=2)
    env.close()
    assert rec.episodes == ["episode_0", "episode_1"]
    verify(path)
    ch = chunks(path)
    for E in ("/episode_0", "/episode_1"):
        assert rows(ch, f"{E}/plots/reward/total", "Scalars:scalars") == 1  # terminated at step 1
        assert rows(ch, f"{E}/world/uav_0", "Transform3D:translation") == 2
    text = rerun_cli("rrd", "print", "-vvv", str(path)).stdout
    assert "terminated at step 1: UAVs" in text and "min_separation" in text
    assert "episode 1 starts" in text

    env = FormationEnv(
        render_mode="rerun",
        recording=tmp_path / "contact.rrd",
        episode_steps=3,
        num_obstacles=1,
        obstacle_radius=400.0,
        obstacle_box={"pn": [0, 0], "pe": [0, 0], "h": [200, 200]},
    )
    fly(env, seed=0)  # one huge obstacle around the start boxes: contact from step 1
    env.close()
    verify(tmp_path / "contact.rrd")
    text = rerun_cli("rrd", "print", "-vvv", str(tmp_path / "contact.rrd")).stdout
    for i in range(3):
        assert f"uav_{i} in contact with obstacle 0" in text
    assert "truncated after 3 steps" in text


def times(path, entity) -> list[float]:
    """The sim_time (s) of an entity's rows."""
    from rerun.chunk import RrdReader

    out = []
    for c in RrdReader(path).store().stream():
        if c.entity_path == entity:
            out += [t.total_seconds() for t in c.to_record_batch().column("sim_time").to_pylist()]
    return sorted(out)


def test_reward_components_of_any_reward_variant(tmp_path):
    """The recorder plots whatever components the env reports: the mission variant's names."""
    path = tmp_path / "mission.rrd"
    env = FormationEnv(render_mode="rerun", recording=path, episode_steps=3, reward__variant="mission")
    fly(env, seed=0)
    env.close()
    verify(path)
    assert series_names(path, "/episode_0/plots/reward/components") == [
        f"{part} uav_{i}"
        for part in ("slot", "formation", "altitude", "speed", "obstacle", "terminal")
        for i in range(3)
    ]


def test_recorder_needs_only_the_records(tmp_path):
    """Records built by hand are a recording: no env; components may change from step to step
    (missing ones are NaN), the time step is the record's."""
    states = np.zeros((2, 12))
    states[:, 2], states[:, 3], states[1, 1] = 100.0, 20.0, 50.0
    rec = RerunRecorder(None)
    rec.reset(
        EpisodeStart(
            ("a", "b"), states, 0.25, np.zeros((0, 3)), 10.0, np.array([1000.0, 0.0, 100.0]), 20.0, 50.0, 100.0, 20.0
        )
    )
    for k in (1, 2):
        parts = {"x": np.ones(2)} if k == 1 else {"x": np.ones(2), "y": np.zeros(2)}
        rec.step(StepRecord(k, states, np.full((2, 3), 0.1), np.ones(2), parts, np.zeros(2, bool), None, k == 2))
    path = rec.save(tmp_path / "hand.rrd")
    rec.close()
    verify(path)
    assert series_names(path, "/episode_0/plots/reward/components") == ["x a", "x b", "y a", "y b"]
    assert times(path, "/episode_0/plots/reward/total") == [0.25, 0.5]
    assert times(path, "/episode_0/world/b") == [0.0, 0.25, 0.5]


@pytest.mark.parametrize("control, dt", [("attitude", 0.5), ("surface", 0.1)])
def test_navigation_env_recording(control, dt, tmp_path):
    """UAVNavigationEnv is recorded through the same records, on its own agent step."""
    path = tmp_path / f"{control}.rrd"
    env = UAVNavigationEnv(control=control, backend="ode", render_mode="rerun", recording=path, episode_steps=4)
    env.reset(seed=0)
    action = np.array([0.05, 0.0, 0.6]) if control == "attitude" else np.array([0.0, 0.0, 0.0, 0.6])
    while True:
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            break
    env.close()
    verify(path)
    assert times(path, "/episode_0/plots/reward/total") == pytest.approx([dt * k for k in range(1, 5)])
    assert rows(chunks(path), "/episode_0/world/uav_0", "Transform3D:translation") == 5
    assert series_names(path, "/episode_0/plots/reward/components") == ["single uav_0"]


CONTAINER_KINDS = {1: "tabs", 2: "horizontal", 3: "vertical", 4: "grid"}


def blueprint_tree(path):
    """The blueprint stored in an .rrd file, from the viewport's root container down, ids left out:
    containers as (kind, name, shares, index of the active child, children), views as
    (class, name, origin, contents query); and the time panel's timeline."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    (store,) = reader.blueprints()
    by_path = {}
    for c in reader.stream(store=store):
        rb = c.to_record_batch()
        by_path.setdefault(c.entity_path.lstrip("/"), {}).update(
            {
                n: rb.column(n)[rb.num_rows - 1].as_py()
                for n in rb.schema.names
                if ":" in n and not n.startswith("rerun.")
            }
        )

    def node(p):
        cols = by_path[p]
        name = (cols.get("ViewBlueprint:display_name") or cols.get("ContainerBlueprint:display_name") or [None])[0]
        if p.startswith("view/"):
            return (
                cols["ViewBlueprint:class_identifier"][0],
                name,
                cols["ViewBlueprint:space_origin"][0],
                by_path[f"{p}/ViewContents"]["ViewContents:query"],
            )
        contents = cols["ContainerBlueprint:contents"]
        active = cols.get("ContainerBlueprint:active_tab")
        shares = cols.get("ContainerBlueprint:col_shares") or cols.get("ContainerBlueprint:row_shares")
        return (
            CONTAINER_KINDS[cols["ContainerBlueprint:container_kind"][0]],
            name,
            [round(s, 3) for s in shares] if shares else None,
            contents.index(active[0]) if active else None,
            [node(c) for c in contents],
        )

    root = uuid.UUID(bytes=bytes(by_path["viewport"]["ViewportBlueprint:root_container"][0]))
    return node(f"container/{root}"), by_path["time_panel"]["TimePanelBlueprint:timeline"]


def figure5_tab(E, title):
    """The expected tab of episode E: Figure 5's layout."""

    def ts(path, name):
        return "TimeSeries", name, f"{E}/plots/{path}", ["$origin/**"]

    return (
        "horizontal",
        title,
        [2.0, 1.2, 1.0],
        None,
        [
            (
                "vertical",
                None,
                [4.0, 1.0],
                None,
                [
                    ("3D", "3-D: x east, y north, z up (m)", f"{E}/world", ["$origin/**"]),
                    ("TextLog", "events", f"{E}/events", ["$origin/**"]),
                ],
            ),
            (
                "vertical",
                None,
                None,
                None,
                [
                    ts("distance", "inter-UAV distance (m)"),
                    ts("altitude", "altitude h (m)"),
                    ts("speed", "airspeed V (m/s)"),
                    ts("obstacle_distance", "nearest obstacle surface (m)"),
                ],
            ),
            (
                "vertical",
                None,
                None,
                None,
                [
                    ts("reward/total", "reward per UAV"),
                    ts("reward/components", "reward components"),
                    ts("command/attitude", "theta_cmd, phi_cmd (rad)"),
                    ts("command/delta_t", "throttle delta_t (0-1)"),
                ],
            ),
        ],
    )


def test_blueprint_one_tab_per_episode_like_figure5(tmp_path):
    """The blueprint in the file (built with rerun.blueprint): one Figure 5 tab per episode, named
    after the episode and its info, the last one active, on the sim_time timeline."""
    path = tmp_path / "three.rrd"
    env = FormationEnv(render_mode="rerun", recording=path, episode_steps=2)
    for k in range(3):
        env.recorder.episode_info = {"seed": 3} if k == 1 else {}
        fly(env, seed=k)
    env.close()
    verify(path)
    tree, timeline = blueprint_tree(path)
    titles = ["episode 0", "episode 1 seed 3", "episode 2"]
    assert tree == ("tabs", None, None, 2, [figure5_tab(f"episode_{k}", t) for k, t in enumerate(titles)])
    assert timeline == ["sim_time"]
    assert replay_blueprint([("episode_0", "episode 0")]).root_container.active_tab == 0


def test_recording_stream_argument_and_bad_argument():
    import rerun as rr

    stream = rr.RecordingStream("majppo_formation")
    mem = stream.memory_recording()
    env = FormationEnv(render_mode="rerun", recording=stream, episode_steps=2)
    fly(env, seed=1)
    env.close()
    stream.flush()
    assert mem.num_msgs() > 0
    with pytest.raises(TypeError, match="recording must be"):
        RerunRecorder(42)


def test_episodes_are_sent_in_batches(tmp_path):
    """A file recording sends finished episodes in batches (here: all by close()); batch_seconds=0
    sends each when it ends; rrd_bytes() sends the pending ones first."""
    env = FormationEnv(render_mode="rerun", recording=tmp_path / "batched.rrd", episode_steps=2)
    rec = env.recorder
    fly(env, seed=0, episodes=2)
    assert rec.episodes == [] and len(rec._pending) == 2
    env.close()
    assert rec.episodes == ["episode_0", "episode_1"]
    verify(tmp_path / "batched.rrd")
    assert rows(chunks(tmp_path / "batched.rrd"), "/episode_1/plots/reward/total", "Scalars:scalars") == 2

    env = FormationEnv(episode_steps=2)
    env.recorder = rec = RerunRecorder(None, batch_seconds=0.0)
    fly(env, seed=0)
    assert rec.episodes == ["episode_0"] and not rec._pending
    env.recorder = rec = RerunRecorder(None)
    fly(env, seed=0)
    assert rec.episodes == [] and rec.rrd_bytes() and rec.episodes == ["episode_0"]
    rec.close()


def test_recording_does_not_change_the_episode():
    a = FormationEnv(episode_steps=STEPS)
    b = FormationEnv(render_mode="rerun", episode_steps=STEPS)
    for env in (a, b):
        env.reset(seed=7)
    rng = np.random.default_rng(0)
    for _ in range(STEPS):
        act = {ag: rng.uniform([-0.5, -0.5, 0], [0.5, 0.5, 1]) for ag in a.possible_agents}
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        for ag in a.possible_agents:
            np.testing.assert_array_equal(oa[ag], ob[ag])
            assert ra[ag] == rb[ag]
    a.close()
    b.close()


def test_recording_overhead_reports_both_times():
    spec = importlib.util.spec_from_file_location("bench", Path(__file__).parents[1] / "tools/bench.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    d = bench.recording_overhead(episodes=1, repeats=1, details=True, episode_steps=4)
    assert d["plain_s"] > 0 and d["recorded_s"] > 0 and math.isfinite(d["ratio"])
    assert d["ratio"] == pytest.approx(d["recorded_s"] / d["plain_s"])


def test_wind_is_drawn_on_each_uav_and_airspeed_plotted_beside_ground_speed(tmp_path):
    path = tmp_path / "wind.rrd"
    env = FormationEnv(
        render_mode="rerun", recording=path, episode_steps=STEPS, wind__steady=[0.0, 10.0, 0.0], wind__gusts="light"
    )
    fly(env, seed=0)
    env.close()
    verify(path)
    ch = chunks(path)
    assert rows(ch, "/episode_0/world/wind", "Arrows3D:vectors") == STEPS + 1
    assert series_names(str(path), "/episode_0/plots/speed") == [
        "uav_0 ground speed", "uav_1 ground speed", "uav_2 ground speed",
        "uav_0 airspeed", "uav_1 airspeed", "uav_2 airspeed", "V_target",
    ]  # fmt: skip
    calm = tmp_path / "calm.rrd"
    env = FormationEnv(render_mode="rerun", recording=calm, episode_steps=STEPS)
    fly(env, seed=0)
    env.close()
    assert "/episode_0/world/wind" not in chunks(calm)
    assert series_names(str(calm), "/episode_0/plots/speed") == ["uav_0", "uav_1", "uav_2", "V_target"]
