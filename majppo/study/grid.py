"""A study's grid (``configs/study/*.yaml``): its keys, their validation, and what a run of a row is
(``run_key``, ``row_key``, ``same_run``), so a run directory is never taken for a run of another
configuration."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]  # the checkout: grids name their training configs from it
RESULTS = ROOT / "docs/results"  # the committed results, which the docs pages' tables show
TABLE = ("return", "E_d", "E_h", "E_v", "collision", "success")  # the formation columns, unless the grid names its own
SCENARIO = "jsbsim_env.task.scenario:Scenario"  # the scenario of the envs of jsbsim_env, with its defaults
CURVE_X = ("env_steps", "episodes")  # episodes: training episodes, the budget of episodes of one length
# per-run figures of the training episodes (metrics.csv), not evaluations: the paper's Figure 4 plots
# the training return, which its claim 1 calls higher and more stable for MAJPPO
TRAINING = ("episodes_to_success", "train_return", "train_return_drop")
TRAIN_WINDOW = 20  # iterations a training return is averaged over for train_return_drop
# a row's learning curves, by the grid key that defines each: the run's file each is read from
CURVES = {"curve": "eval.csv", "train_curve": "metrics.csv"}
LOWER_IS_BETTER = (
    "episodes_to_success",
    "train_return_drop",
    "E_d",
    "E_h",
    "E_v",
    "collision",
    "obstacle_contact",
    "crash",
    "final_distance",
    "min_distance",
)


class StudyError(ValueError):
    pass


def load_grid(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise StudyError(f"study grid not found: {path}")
    g = yaml.safe_load(path.read_text()) or {}
    known = {"name", "config", "seeds", "validation", "test", "baseline", "rows", "table", "compare", *CURVES}
    known |= {"runs", "extends", "evaluate", "part", "growth", "gap"}
    unknown = sorted(set(g) - known)
    if unknown:
        raise StudyError(f"{path}: unknown key {unknown[0]!r}; known keys: {sorted(known)}")
    for key in ("name", "config", "seeds", "rows"):
        if key not in g:
            raise StudyError(f"{path}: missing key {key!r}")
    if not isinstance(g["rows"], dict) or not g["rows"]:
        raise StudyError(f"{path}: rows must be a mapping of row name to a list of overrides")
    for row, sets in g["rows"].items():
        if not isinstance(sets, list) or not all(isinstance(s, str) and "=" in s for s in sets):
            raise StudyError(f"{path}: rows.{row} must be a list of 'section.key=value' overrides")
    if not (isinstance(g["seeds"], list) and g["seeds"] and all(isinstance(s, int) and s >= 0 for s in g["seeds"])):
        raise StudyError(f"{path}: seeds must be a non-empty list of integers >= 0")
    g.setdefault("validation", {"seed": 5000, "episodes": 50})
    g.setdefault("test", {"seed": 1000, "episodes": 100})
    g.setdefault("baseline", True)
    g.setdefault("table", list(TABLE))
    g.setdefault("compare", [])
    g.setdefault("runs", g["name"])
    if not (isinstance(g["runs"], str) and g["runs"] and "/" not in g["runs"] and g["runs"] not in (".", "..")):
        raise StudyError(f"{path}: runs must be a directory name, got {g['runs']!r}")
    g["curve"] = {"y": "return", "x": "env_steps", **(g.get("curve") or {})}
    if set(g["curve"]) != {"x", "y"} or g["curve"]["x"] not in CURVE_X or not isinstance(g["curve"]["y"], str):
        raise StudyError(f"{path}: curve must be {{y: EVAL_COLUMN, x: {' | '.join(CURVE_X)}}}")
    if (t := g.get("train_curve")) is not None:
        if isinstance(t, dict):
            t = g["train_curve"] = {"y": "return", "x": "env_steps", "window": TRAIN_WINDOW, **t}
        if not (
            isinstance(t, dict)
            and set(t) == {"x", "y", "window"}
            and t["x"] in CURVE_X
            and isinstance(t["y"], str)
            and isinstance(t["window"], int)
            and t["window"] >= 1
        ):
            raise StudyError(
                f"{path}: train_curve must be {{y: METRICS_COLUMN, x: {' | '.join(CURVE_X)}, window: ITERATIONS >= 1}}"
            )
    g.setdefault("train_curve", None)
    g.setdefault("part", "test")
    if g["part"] not in ("validation", "test"):
        raise StudyError(f"{path}: part must be validation (a grid that chooses a setting) or test, got {g['part']!r}")
    g.setdefault("growth", [])
    if not (isinstance(g["growth"], list) and all(isinstance(m, str) for m in g["growth"])):
        raise StudyError(f"{path}: growth must be a list of metric names, drawn against the rows' env steps")
    g.setdefault("gap", False)
    if not isinstance(g["gap"], bool) or (g["gap"] and g["runs"] == g["name"]):
        raise StudyError(
            f"{path}: gap: true needs runs: GRID, the grid whose evaluations of the same runs it is set against"
        )
    if not (isinstance(g["table"], list) and g["table"] and all(isinstance(c, str) for c in g["table"])):
        raise StudyError(f"{path}: table must be a non-empty list of metric names")
    for pair in g["compare"]:
        if not (isinstance(pair, list) and len(pair) == 2 and all(r in g["rows"] or r == "scripted" for r in pair)):
            raise StudyError(f"{path}: compare must be a list of [row, row] pairs of the grid's rows, got {pair!r}")
    g["evaluate"] = {"name": "", "set": [], **(g.get("evaluate") or {})}
    ev = g["evaluate"]
    if not (
        set(ev) == {"name", "set"}
        and isinstance(ev["name"], str)
        and re.fullmatch(r"[A-Za-z0-9_]*", ev["name"])
        and isinstance(ev["set"], list)
        and all(isinstance(s, str) and s.startswith("env.") and "=" in s for s in ev["set"])
        and bool(ev["name"]) == bool(ev["set"])
    ):
        raise StudyError(f"{path}: evaluate must be {{name: WORD, set: [env.KEY=VALUE, ...]}}")
    g.setdefault("extends", {})
    if not isinstance(g["extends"], dict):
        raise StudyError(f"{path}: extends must be a mapping of row to the row it continues")
    for row, base in g["extends"].items():
        if row not in g["rows"] or base not in g["rows"] or row == base:
            raise StudyError(f"{path}: extends.{row}: expected two different rows of the grid, got {row!r}: {base!r}")
    for key in ("validation", "test"):
        ep = g[key]
        if not (isinstance(ep, dict) and set(ep) == {"seed", "episodes"} and ep["episodes"] >= 1):
            raise StudyError(f"{path}: {key} must be {{seed: S, episodes: E >= 1}}")
    from ..config import load_config  # every row must be a valid config before anything runs

    for row, sets in g["rows"].items():
        try:
            load_config(ROOT / g["config"] if not Path(g["config"]).is_absolute() else g["config"], sets)
        except (ValueError, OSError) as e:
            raise StudyError(f"rows.{row}: {e}") from None
    for row, base in g["extends"].items():
        why = _not_an_extension(g, row, base)
        if why:
            raise StudyError(f"{path}: extends.{row}: {why}")
    return g


def _not_an_extension(grid: dict, row: str, base: str) -> str | None:
    """Why the runs of `row` cannot continue those of `base` (None: they can)."""
    from ..algos import lr_scale
    from ..config import config_from_dict

    specs = [_resolved(json.loads(run_key(grid, grid["rows"][r]))) for r in (base, row)]  # copies: cached
    cfgs = [config_from_dict(sp["config"]) for sp in specs]
    for sp in specs:
        sp["config"]["train"].pop("iterations")
        sp["config"]["ppo"].pop("lr_decay")
    if specs[0] != specs[1]:
        return f"differs from {base} in more than train.iterations and ppo.lr_decay"
    done, more = (c.train.iterations for c in cfgs)
    if more <= done:
        return f"must train longer than {base} ({more} <= {done} iterations)"
    if any(lr_scale(cfgs[0], it) != lr_scale(cfgs[1], it) for it in range(1, done + 1)):
        return f"its learning rate differs from {base}'s within {base}'s {done} iterations (ppo.lr_decay)"
    return None


def run_key(grid: dict, sets: list[str]) -> str:
    """What a run of the grid is, as the text of its study.key: its resolved training config
    (workers aside: they do not change the results) and, for the envs of jsbsim_env, the resolved
    scenario, so that a run trained before the config or the scenario file changed is never taken
    for one of the new grid (``same_run``)."""
    return json.dumps(_run_spec(str(ROOT / grid["config"]), tuple(sets)), sort_keys=True, indent=1, default=str)


@functools.cache  # one env built per row and process, not per row and seed
def _run_spec(config_path: str, sets: tuple[str, ...]) -> dict:
    from ..config import load_config
    from ..rollout import EnvFactory

    config = load_config(config_path, list(sets))
    cfg = config.to_dict()
    cfg["train"].pop("workers", None)
    what = {"config": cfg}
    if cfg["env"]["factory"].startswith("jsbsim_env:"):  # the scenario file's contents count too
        env = EnvFactory.from_config(config.env)()
        what["scenario"] = dataclasses.asdict(env.scenario)
        env.close()
    return json.loads(json.dumps(what, default=str))


@functools.cache
def _defaults() -> dict:
    from ..config import Config
    from ..factories import resolve

    Scenario = resolve(SCENARIO)  # by name: majppo has no import of jsbsim_env
    return json.loads(
        json.dumps({"config": Config().to_dict(), "scenario": dataclasses.asdict(Scenario())}, default=str)
    )


def _resolved(spec: dict) -> dict:
    """A run's spec without the env's overrides where its resolved scenario is in it: they are in
    the scenario, and whether a value came from the scenario file or an override is no difference."""
    if "scenario" not in spec:
        return spec
    config = {**spec["config"], "env": {k: v for k, v in spec["config"]["env"].items() if k != "overrides"}}
    return {**spec, "config": config}


def row_key(grid: dict, sets: list[str]) -> str:
    """A digest of the runs a row with overrides `sets` makes: their resolved spec without the values
    equal to the code's defaults, so that a key the code added since (at its default, what the code
    did before it) leaves it unchanged. The results JSON keeps it per row (``earlier_row``)."""
    spec = _non_default(_resolved(json.loads(run_key(grid, sets))), _defaults())
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()


def _non_default(spec, default):
    """`spec` without the keys the code has whose value is their default: two specs are the same run
    if these agree, so a key added to the code since a spec was written, at its default (the option a
    new key introduces defaults to what the code did before it), changes nothing, and a key the code
    no longer has still counts."""
    if not isinstance(spec, dict):
        return spec
    default = default if isinstance(default, dict) else {}
    return {k: _non_default(v, default.get(k)) for k, v in spec.items() if k not in default or v != default[k]}


def same_test(earlier: dict | None, grid: dict) -> bool:
    """Whether an earlier results JSON judged its runs on the grid's held-out episodes, in its env."""
    unchanged = {"name": "", "set": []}  # what a JSON written before the grids' evaluate key judged in
    return bool(earlier) and (earlier["grid"]["test"], earlier["grid"].get("evaluate", unchanged)) == (
        grid["test"],
        grid.get("evaluate", unchanged),  # a grid of load_grid's has it; one made by hand may not
    )


def same_run(key_path: Path, grid: dict, sets: list[str]) -> bool:
    """Whether the study.key at `key_path` describes a run of the grid's row with overrides `sets`."""
    text, now = key_path.read_text().strip(), json.loads(run_key(grid, sets))
    if len(text) == 64 and not text.strip("0123456789abcdef"):  # the digest earlier versions wrote
        return text == hashlib.sha256(json.dumps(now, sort_keys=True).encode()).hexdigest()
    try:
        stored = json.loads(text)
    except ValueError:
        return False  # not a key this study wrote
    return _non_default(_resolved(stored), _defaults()) == _non_default(_resolved(now), _defaults())


def check_run_dir(grid: dict, row: str, run_dir: Path) -> None:
    """A StudyError if `run_dir` holds a run of another configuration than the grid's row."""
    key = run_dir / "study.key"
    if key.exists():
        if not same_run(key, grid, grid["rows"][row]):
            raise StudyError(
                f"{run_dir}: holds a run of another configuration (the grid, its training config or its "
                "scenario changed since): move it away or use another --out"
            )
    elif (run_dir / "checkpoints").exists() or (run_dir / "test.json").exists():
        raise StudyError(
            f"{run_dir}: holds a run this study did not start (no study.key): move it away or use another --out"
        )
