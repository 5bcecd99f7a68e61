"""majppo study (majppo.study): a grid of runs trained, evaluated and tabulated with rliable CIs; finished runs
skipped, interrupted ones resumed; bad grids named."""

import hashlib
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from jsbsim_env import load_scenario
from majppo import study
from majppo.config import load_config
from majppo.machine import machine_name
from majppo.study import cli as study_cli
from majppo.study import grid as study_grid
from majppo.study import report as study_report
from majppo.study import runs as study_runs
from majppo.study import summary as study_summary
from majppo.trainer import Trainer
from majppo_helpers import read_rows

ROOT = Path(__file__).parents[1]

TOY = [
    "train.iterations=3",
    "train.checkpoint_every=1",
    "train.episodes_per_iteration=4",
    "train.eval_episodes=2",
    "ppo.minibatch_size=40",
]


def write_grid(tmp_path, **changes) -> Path:
    grid = {
        "name": "toy",
        "config": "configs/train/toy.yaml",
        "seeds": [1, 2],
        "validation": {"seed": 500, "episodes": 2},
        "test": {"seed": 1000, "episodes": 3},
        "baseline": False,
        "rows": {"a": TOY, "b": TOY + ["algo.xi=1.0"]},
    }
    grid.update(changes)
    path = tmp_path / "grid.yaml"
    path.write_text(yaml.safe_dump(grid))
    return path


def test_study_trains_evaluates_tabulates_and_skips_what_is_done(tmp_path, monkeypatch):
    grid = write_grid(tmp_path)
    out, res = tmp_path / "runs", tmp_path / "results"
    # an interrupted run: seed 1 of row a stopped after 2 of its 3 iterations
    cfg = load_config(ROOT / "configs/train/toy.yaml", TOY + ["train.seed=1"])
    part = Trainer(cfg, out / "toy/a/seed_1", progress=False)
    part.train(stop_after=2)
    part.close()
    (out / "toy/a/seed_1/study.key").write_text(study.run_key(yaml.safe_load(grid.read_text()), TOY))
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "2"]) == 0
    r = json.loads((res / "toy.json").read_text())
    assert set(r["rows"]) == {"a", "b"}
    for row in r["rows"].values():
        for part_name in ("validation", "test"):
            s = row[part_name]
            assert s["seeds"] == [1, 2]
            for m in ("return", "E_d"):
                lo, hi = s[m]["ci95"]
                assert len(s[m]["per_seed"]) == 2 and lo <= s[m]["mean"] <= hi
                assert np.isclose(s[m]["mean"], np.mean(s[m]["per_seed"]))
            assert np.isfinite(s["return_iqm"])
    episodes = json.loads((out / "toy/a/seed_2/test.json").read_text())["episodes"]
    assert len(episodes["return"]) == 3
    # the resumed run is the run it would have been uninterrupted
    full = Trainer(cfg, tmp_path / "full", progress=False)
    full.train()
    assert read_rows(out / "toy/a/seed_1/metrics.csv") == read_rows(tmp_path / "full/metrics.csv")
    table = (res / "toy.md").read_text()
    assert table.startswith("| row | seeds | return") and "| a | 2 |" in table and "rliable" in table
    assert (res / "toy_curves.png").stat().st_size > 10_000
    assert not (res / "toy_train_curves.png").exists()  # the grid names no train_curve
    x, y = study.learning_curves(["a"], out / "toy")["a"]
    assert y.shape == (2, 4) and (np.diff(x) > 0).all()  # the initial policy and 3 checkpoints, both seeds
    assert study.learning_curves(["a"], out / "toy", seeds=[2])["a"][1].shape == (1, 4)  # the table's seeds
    partial = out / "toy/a/seed_9"  # a run still training: its curve is not drawn
    partial.mkdir()
    (partial / "eval.csv").write_text((out / "toy/a/seed_1/eval.csv").read_text())
    assert study.learning_curves(["a"], out / "toy")["a"][1].shape == (2, 4)
    partial.joinpath("eval.csv").unlink()
    partial.rmdir()
    # started again: nothing is trained or evaluated anew
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.suffix in (".csv", ".json", ".pt")}
    updated = []
    monkeypatch.setattr(study_report, "update_docs", lambda name, table: updated.append(name))
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    assert stamps == {p: p.stat().st_mtime_ns for p in stamps}
    assert json.loads((res / "toy.json").read_text())["rows"] == r["rows"]
    assert updated == []  # results elsewhere than docs/results: a probe, the docs pages' tables stay
    monkeypatch.setattr(study_cli, "RESULTS", res)
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    assert updated == ["toy"]
    # another grid shares the runs of its rows of the same name (runs: toy)
    shared = tmp_path / "shared.yaml"
    shared.write_text(yaml.safe_dump({**yaml.safe_load(grid.read_text()), "name": "toy2", "runs": "toy"}))
    assert study.main([str(shared), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy2.json").read_text())["rows"] == r["rows"]
    assert stamps == {p: p.stat().st_mtime_ns for p in stamps} and not (out / "toy2").exists()
    # tabulating alone (--no-train) makes no directory for a run never started
    more = write_grid(tmp_path, rows={"a": TOY, "b": TOY + ["algo.xi=1.0"], "c": TOY + ["ppo.lr=5e-4"]})
    assert study.main([str(more), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    assert not (out / "toy/c").exists()
    assert set(json.loads((res / "toy.json").read_text())["rows"]) == {"a", "b"}
    # a fresh clone (no runs): the rows keep the last results' figures, under a new name too, unless
    # their configuration changed
    fresh = tmp_path / "fresh"
    assert all("key" in row and len(row["curve"]["y"]) == 2 for row in r["rows"].values())
    assert study.main([str(grid), "--out", str(fresh), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy.json").read_text())["rows"] == r["rows"] and not fresh.exists()
    elsewhere = json.loads((res / "toy.json").read_text())  # row a measured on another machine
    elsewhere["rows"]["a"]["machine"] = {"cpu": "Other CPU", "cores": 64, "python": "3.11"}
    (res / "toy.json").write_text(json.dumps(elsewhere))
    assert study.main([str(grid), "--out", str(fresh), "--results", str(res), "--no-train"]) == 0
    here = machine_name(r["machine"])
    assert f"machines: Other CPU, 64 cores (a); {here} (b)." in (res / "toy.md").read_text()
    renamed = write_grid(tmp_path, rows={"a_renamed": TOY, "b": TOY + ["algo.xi=0.5"]})
    assert study.main([str(renamed), "--out", str(fresh), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy.json").read_text())["rows"] == {"a_renamed": elsewhere["rows"]["a"]}
    assert (res / "toy_curves.png").stat().st_size > 10_000  # the kept row's curve
    more_validation = write_grid(tmp_path, rows={"a_renamed": TOY}, validation={"seed": 500, "episodes": 5})
    assert study.main([str(more_validation), "--out", str(fresh), "--results", str(res), "--no-train"]) == 0
    kept = json.loads((res / "toy.json").read_text())["rows"]["a_renamed"]  # the other episodes' figures go
    assert kept["validation"] == {} and kept["test"] == elsewhere["rows"]["a"]["test"]
    other_episodes = write_grid(tmp_path, test={"seed": 2000, "episodes": 3})  # nothing to keep: nothing written
    assert study.main([str(other_episodes), "--out", str(fresh), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy.json").read_text())["rows"] == {"a_renamed": kept}


def test_seeds_trained_in_other_sessions_are_tabulated_with_the_runs_here(tmp_path):
    """A session's runs may be gone by the next (another machine): the seeds run here join the
    figures the last results JSON holds for the row's other seeds, as if all had run here."""
    grid = write_grid(tmp_path, rows={"a": TOY}, train_curve={"window": 1})
    both, res = tmp_path / "both", tmp_path / "res"
    assert study.main([str(grid), "--out", str(both), "--results", str(tmp_path / "whole")]) == 0
    whole = json.loads((tmp_path / "whole/toy.json").read_text())["rows"]["a"]
    first = tmp_path / "first/toy/a"  # session 1: seed 1 alone, tabulated
    first.mkdir(parents=True)
    shutil.copytree(both / "toy/a/seed_1", first / "seed_1")
    assert study.main([str(grid), "--out", str(tmp_path / "first"), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy.json").read_text())["rows"]["a"]["test"]["seeds"] == [1]
    second = tmp_path / "second/toy/a"  # session 2, on a machine whose runs of session 1 are gone
    second.mkdir(parents=True)
    shutil.copytree(both / "toy/a/seed_2", second / "seed_2")
    results = json.loads((res / "toy.json").read_text())
    results["machine"] = results["rows"]["a"]["machine"] = {**results["machine"], "cpu": "Other CPU"}
    (res / "toy.json").write_text(json.dumps(results))
    assert study.main([str(grid), "--out", str(tmp_path / "second"), "--results", str(res), "--no-train"]) == 0
    merged = json.loads((res / "toy.json").read_text())["rows"]["a"]
    for part in ("validation", "test"):
        assert merged[part]["seeds"] == [1, 2]
        for m in ("return", "E_d", "success"):
            assert merged[part][m] == whole[part][m]  # per-seed figures, mean and CI
        assert "return_iqm" not in merged[part]  # the episodes of seed 1 are not in the JSON
    for name in ("wall_time", "env_steps", "training", "curve", "train_curve", "key"):
        assert merged[name] == whole[name], name
    assert set(merged["seed_machines"]) == {"1", "2"} and merged["seed_machines"]["1"]["cpu"] == "Other CPU"
    here, other = machine_name(whole["machine"]), machine_name({**whole["machine"], "cpu": "Other CPU"})
    assert f"machines: {other} (a seed 1); {here} (a seed 2)." in (res / "toy.md").read_text()
    # tabulated again with neither run here: the merged figures stay as they are
    assert study.main([str(grid), "--out", str(tmp_path / "none"), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "toy.json").read_text())["rows"]["a"] == merged


def test_a_grid_that_shares_the_runs_of_another_keeps_the_figures_that_ones_results_hold(tmp_path, capsys):
    """A new grid over another's rows (configs/study/algorithms.yaml over mission.yaml's) tabulates
    their seeds whose runs are gone from the other grid's results JSON; only the rows whose seeds
    are among its own."""
    grid = write_grid(tmp_path, seeds=[1], rows={"a": TOY})
    res = tmp_path / "res"
    assert study.main([str(grid), "--out", str(tmp_path / "runs"), "--results", str(res)]) == 0
    toy = json.loads((res / "toy.json").read_text())["rows"]["a"]
    for name, seeds in (("wide", [1, 2]), ("narrow", [2])):
        other = write_grid(tmp_path, name=name, runs="toy", seeds=seeds, rows={"a": TOY, "b": TOY + ["algo.xi=1.0"]})
        assert study.main([str(other), "--out", str(tmp_path / "gone"), "--results", str(res), "--no-train"]) == 0
    assert json.loads((res / "wide.json").read_text())["rows"] == {"a": toy}  # b: never run
    assert "the earlier results' figures (1 seeds, no runs here)" in capsys.readouterr().err
    assert not (res / "narrow.json").exists()  # seed 1 is not the grid's: nothing to tabulate


def test_a_summary_of_the_runs_here_alone_stays_whole_when_the_earlier_one_adds_no_seed():
    fresh = {
        "return": {"per_seed": [-3.0, -2.0], "mean": -2.5, "ci95": [-3.0, -2.0]},
        "return_iqm": -2.4,
        "seeds": [2, 3],
    }
    kept = {"return": {"per_seed": [-9.0], "mean": -9.0, "ci95": [-9.0, -9.0]}, "seeds": [3]}
    assert study.merge_summaries(kept, fresh, study.Stats()) == fresh  # the IQM of the episodes too
    assert study.merge_summaries({}, fresh, study.Stats()) == fresh  # the earlier ones on other episodes
    merged = study.merge_summaries({**kept, "seeds": [1]}, fresh, study.Stats())
    assert merged["seeds"] == [1, 2, 3] and merged["return"]["per_seed"] == [-9.0, -3.0, -2.0]
    assert "return_iqm" not in merged


def test_a_baseline_flown_otherwise_on_another_machine_keeps_its_row():
    grid = {"test": {"seed": 1000, "episodes": 3}, "validation": {"seed": 500, "episodes": 2}}
    intel = {"cpu": "Intel", "cores": 2, "python": "3.11"}
    amd = {"cpu": "AMD", "cores": 2, "python": "3.11", "cpu_id": "family 25 model 1 stepping 1"}
    row = {"test": {"E_d": {"per_seed": [707.0]}}, "validation": {"E_d": {"per_seed": [650.0]}}, "machine": intel}
    earlier = {"grid": grid, "machine": intel, "rows": {"a": {}, "scripted": row}}
    here = {"test": {"E_d": {"per_seed": [692.0]}}, "validation": {}, "machine": amd}
    assert study.other_baselines(earlier, grid, here) == {"scripted (Intel, 2 cores)": row}
    assert study.other_baselines(earlier, grid, {**here, "test": row["test"]}) == {}  # the same bits: one row
    other_test = {**grid, "test": {"seed": 2000, "episodes": 3}}
    assert study.other_baselines(earlier, other_test, here) == {}
    kept = study.other_baselines(earlier, {**grid, "validation": {"seed": 9, "episodes": 2}}, here)
    assert kept["scripted (Intel, 2 cores)"]["validation"] == {}


def test_a_run_of_another_configuration_is_never_taken_for_the_grids(tmp_path, capsys):
    grid = write_grid(tmp_path, rows={"a": TOY}, seeds=[1])
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    changed = write_grid(tmp_path, rows={"a": TOY + ["ppo.lr=5e-4"]}, seeds=[1])
    capsys.readouterr()
    assert study.main([str(changed), "--out", str(out), "--results", str(res)]) == 2
    err = capsys.readouterr().err
    assert "toy/a/seed_1: holds a run of another configuration" in err and len(err.strip().splitlines()) == 1
    # nor when only another row is asked for: every finished run of the grid is tabulated
    both = write_grid(tmp_path, rows={"a": TOY + ["ppo.lr=5e-4"], "b": TOY}, seeds=[1])
    assert study.main([str(both), "--rows", "b", "--out", str(out), "--results", str(res), "--no-train"]) == 2
    assert "toy/a/seed_1: holds a run of another configuration" in capsys.readouterr().err
    # a run directory the study did not start is not adopted either
    cfg = load_config(ROOT / "configs/train/toy.yaml", TOY + ["train.seed=1"])
    Trainer(cfg, tmp_path / "other/toy/a/seed_1", progress=False).close()
    (tmp_path / "other/toy/a/seed_1/test.json").write_text("{}")
    assert study.main([str(grid), "--out", str(tmp_path / "other"), "--results", str(res)]) == 2
    assert "no study.key" in capsys.readouterr().err


def test_a_key_written_before_an_option_existed_matches_while_the_option_keeps_its_default(tmp_path):
    grid = yaml.safe_load(write_grid(tmp_path, rows={"a": TOY}).read_text())
    key = tmp_path / "study.key"
    spec = json.loads(study.run_key(grid, TOY))
    assert spec["config"]["ppo"]["clip"] == study_grid._defaults()["config"]["ppo"]["clip"]
    del spec["config"]["ppo"]["clip"]  # as if ppo.clip had been added to the code since
    key.write_text(json.dumps(spec))
    assert study.same_run(key, grid, TOY)
    assert not study.same_run(key, grid, TOY + ["ppo.clip=0.3"])  # the new option set otherwise
    spec["config"]["ppo"]["clip"], spec["config"]["ppo"]["gone"] = 0.2, 1  # a key the code lost
    key.write_text(json.dumps(spec))
    assert not study.same_run(key, grid, TOY)
    key.write_text(
        hashlib.sha256(json.dumps(json.loads(study.run_key(grid, TOY)), sort_keys=True).encode()).hexdigest()
    )
    assert study.same_run(key, grid, TOY) and not study.same_run(key, grid, TOY + ["ppo.lr=5e-4"])  # an old digest
    key.write_text("not a key")
    assert not study.same_run(key, grid, TOY)
    # the results JSON's row key: the same without a key at its default, another with another value
    spec = study_grid._resolved(json.loads(study.run_key(grid, TOY)))
    defaults = study_grid._defaults()
    clipless = json.loads(json.dumps(spec))
    del clipless["config"]["ppo"]["clip"]
    assert study_grid._non_default(clipless, defaults) == study_grid._non_default(spec, defaults)
    assert study.row_key(grid, TOY) != study.row_key(grid, TOY + ["ppo.clip=0.3"])


def test_docs_block_is_replaced_between_its_markers(tmp_path):
    page, other = tmp_path / "results.md", tmp_path / "paper.md"
    page.write_text("intro\n<!-- study:x -->\nold table\n<!-- /study:x -->\nrest\n")
    other.write_text("no block here\n")
    assert study.update_docs("x", "| new |", tmp_path) == [page]
    assert page.read_text() == "intro\n<!-- study:x -->\n| new |\n<!-- /study:x -->\nrest\n"
    assert other.read_text() == "no block here\n"
    assert study.update_docs("y", "| new |", tmp_path) == []


def test_the_study_never_writes_the_readme():
    """The README holds no study block (its figures would go stale); every grid's block is on a page."""
    readme = (ROOT / "README.md").read_text()
    assert "<!-- study:" not in readme
    for grid in sorted((ROOT / "configs/study").glob("*.yaml")):
        name = yaml.safe_load(grid.read_text())["name"]
        if name in ("trained_in", "main"):  # no table of their own: tools/conditions.py flies their runs
            continue
        pages = [p.name for p in study.DOCS.glob("*.md") if f"<!-- study:{name} -->" in p.read_text()]
        assert len(pages) == 1, (name, pages)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"rows": {"a": ["ppo.lrr=1"]}}, "rows.a: ppo.lrr: unknown key"),
        ({"rows": {"a": "ppo.lr=1"}}, "rows.a must be a list"),
        ({"seeds": []}, "seeds must be a non-empty list"),
        ({"test": {"seed": 1}}, "test must be {seed: S, episodes: E >= 1}"),
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"runs": "../elsewhere"}, "runs must be a directory name"),
        ({"curve": {"y": "return", "x": "time"}}, "curve must be {y: EVAL_COLUMN, x: env_steps | episodes}"),
        ({"table": []}, "table must be a non-empty list"),
        ({"train_curve": {"window": 0}}, "train_curve must be {y: METRICS_COLUMN, x: env_steps | episodes, window:"),
        ({"train_curve": True}, "train_curve must be {y: METRICS_COLUMN"),
        ({"part": "held_out"}, "part must be validation"),
        ({"growth": "E_d"}, "growth must be a list of metric names"),
        ({"gap": True}, "gap: true needs runs: GRID"),
        ({"gap": "yes", "runs": "other"}, "gap: true needs runs: GRID"),
    ],
)
def test_bad_grids_are_named(tmp_path, changes, message, capsys):
    assert study.main([str(write_grid(tmp_path, **changes)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_the_study_is_a_majppo_command(tmp_path, capsys):
    """``majppo study`` takes the study's arguments and keeps its conventions (one-line errors, exit 2)."""
    from majppo import cli

    assert cli.main(["study", str(tmp_path / "none.yaml")]) == 2
    assert capsys.readouterr().err == f"error: study grid not found: {tmp_path / 'none.yaml'}\n"
    grid = write_grid(tmp_path)
    assert cli.main(["study", str(grid), "--rows", "z", "--out", str(tmp_path / "o")]) == 2
    assert "--rows: unknown row 'z'" in capsys.readouterr().err


@pytest.mark.slow
def test_a_signal_stops_the_study_with_its_runs_checkpointed_and_a_rerun_finishes_them(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    rows = {
        "a": [
            "train.iterations=40",
            "train.checkpoint_every=1",
            "train.episodes_per_iteration=4",
            "ppo.minibatch_size=40",
        ]
    }
    grid = write_grid(tmp_path, rows=rows, seeds=[1, 2])
    out, res = tmp_path / "runs", tmp_path / "results"
    cmd = [sys.executable, "-m", "majppo.cli", "study", str(grid), "--out", str(out), "--results", str(res)]
    cmd += ["--jobs", "1"]  # seed 2 waits for seed 1
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    ckpt = out / "toy/a/seed_1/checkpoints/last.pt"
    deadline = time.monotonic() + 300
    while not ckpt.exists() and time.monotonic() < deadline:  # liveness bound, not a speed claim
        time.sleep(0.2)
    assert ckpt.exists()
    p.send_signal(signal.SIGTERM)
    assert p.wait(timeout=120) == 130
    assert "run the study again" in p.stderr.read()

    def cmdline(pid):
        try:
            return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="ignore")
        except OSError:  # gone meanwhile
            return ""

    assert not [d for d in os.listdir("/proc") if d.isdigit() and str(out) in cmdline(d)]  # the run stopped too
    assert not (res / "toy.json").exists()  # nothing tabulated from a partial study
    assert not (out / "toy/a/seed_2").exists()  # and nothing started after the signal
    rows_done = len(read_rows(out / "toy/a/seed_1/metrics.csv"))
    assert 1 <= rows_done < 40
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    cfg = load_config(ROOT / "configs/train/toy.yaml", rows["a"] + ["train.seed=1"])
    full = Trainer(cfg, tmp_path / "full", progress=False)
    full.train()
    assert read_rows(out / "toy/a/seed_1/metrics.csv") == read_rows(tmp_path / "full/metrics.csv")


def test_comparisons_count_lower_errors_as_better_and_are_tabulated():
    def row(**per_seed):
        return {
            "test": {
                m: {"per_seed": v, "mean": float(np.mean(v)), "ci95": [min(v), max(v)]} for m, v in per_seed.items()
            }
            | {"seeds": [1]}
        }

    results = {  # one seed a row: the bootstrap is exact without its 20,000 resamples (tests/test_stats.py)
        "grid": {"table": ["return", "E_d"], "compare": [["a", "b"], ["b", "a"]], "test": {"seed": 1, "episodes": 2}},
        "machine": {"cpu": "x", "cores": 2},
        "rows": {
            "a": row(**{"return": [5.0], "E_d": [100.0]}),
            "b": row(**{"return": [1.0], "E_d": [300.0]}),
        },
    }
    c = study.comparisons(results)
    assert c["a > b"]["return"]["p"] == 1.0 and c["a > b"]["E_d"]["p"] == 1.0  # a's formation error is lower
    assert c["b > a"]["E_d"]["p"] == 0.0
    results["comparisons"] = {"test": c}
    table = study.markdown(results)
    assert "| a > b | 1.00 [1.00, 1.00] | 1.00 [1.00, 1.00] |" in table and "probability of improvement" in table


def test_figures_of_an_earlier_results_json_are_reused_for_the_same_inputs_only(monkeypatch):
    monkeypatch.setattr(study_summary, "STATS", {"reps": 500, "seed": 0})  # what is reused, not its precision
    runs = {s: {"test": {"E_d": [100.0 + s, 104.0 + s], "return": [-float(s), 1.0]}} for s in (1, 2, 3)}
    fresh = study.Stats()
    results = {"grid": {"table": ["E_d"], "compare": [["a", "b"]]}, "stats": study_summary.STATS}
    results["rows"] = {"a": {"test": study.summarize(runs, "test", fresh)}}
    other = {s: {"test": {"E_d": [90.0 * s], "return": [0.0]}} for s in (1, 2)}
    results["rows"]["b"] = {"test": study.summarize(other, "test", fresh)}
    results["comparisons"] = {"test": study.comparisons(results, "test", fresh)}
    earlier = json.loads(json.dumps(results))  # as the study writes and reads it

    def computed(*args, **kw):
        raise AssertionError("recomputed a figure the earlier results hold")

    monkeypatch.setattr(study_summary, "interval", computed)
    monkeypatch.setattr(study_summary, "improvement", computed)
    known = study.Stats(earlier)
    assert study.summarize(runs, "test", known) == results["rows"]["a"]["test"]
    assert study.comparisons(results, "test", known) == results["comparisons"]["test"]
    with pytest.raises(AssertionError, match="recomputed"):  # other values are computed
        known.interval([1.0, 2.0, 4.0])
    with pytest.raises(AssertionError, match="recomputed"):  # and so is everything under other settings
        study.Stats({**earlier, "stats": {"reps": 20000, "seed": 0}}).interval(
            results["rows"]["a"]["test"]["E_d"]["per_seed"]
        )


def test_bootstraps_computed_side_by_side_are_those_computed_one_by_one(monkeypatch):
    monkeypatch.setattr(study_summary, "STATS", {"reps": 300, "seed": 0})  # the processes get the settings of the call
    runs = {s: {"test": {"E_d": [100.0 + s, 104.0 * s], "return": [-float(s), 1.0]}} for s in (1, 2, 3)}
    other = {s: {"test": {"E_d": [90.0 * s], "return": [0.5 * s]}} for s in (1, 2)}
    results = {"grid": {"table": ["E_d", "return"], "compare": [["a", "b"]]}}

    def tables(stats):
        results["rows"] = {"a": {"test": study.summarize(runs, "test", stats)}}
        results["rows"]["b"] = {"test": study.summarize(other, "test", stats)}
        return json.dumps({**results, "comparisons": study.comparisons(results, "test", stats)})

    one_by_one = tables(study.Stats())
    side_by_side = study.Stats()
    side_by_side.collect()
    first = json.loads(tables(side_by_side))  # a first pass asks, answers nothing
    assert np.isnan(first["rows"]["a"]["test"]["E_d"]["mean"]) and np.isnan(first["comparisons"]["a > b"]["E_d"]["p"])
    assert len(side_by_side.pending["intervals"]) == 4 and len(side_by_side.pending["improvements"]) == 2
    side_by_side.compute(jobs=2)
    assert tables(side_by_side) == one_by_one
    # a's per-seed E_d 102.5, 155, 207.5 against b's 90, 180: a lower in 2 of the 6 pairs
    assert json.loads(one_by_one)["comparisons"]["a > b"]["E_d"]["p"] == pytest.approx(1 / 3)


def test_compare_must_name_the_grids_rows(tmp_path, capsys):
    assert study.main([str(write_grid(tmp_path, compare=[["a", "z"]])), "--out", str(tmp_path / "o")]) == 2
    assert "compare must be a list of [row, row] pairs" in capsys.readouterr().err


def test_an_extends_row_continues_its_base_runs_and_equals_a_run_trained_from_the_start(tmp_path, capsys):
    longer = TOY + ["train.iterations=5", "ppo.lr_decay=0.4"]  # the last 2 iterations at 2/3 and 1/3 of lr
    grid = write_grid(tmp_path, seeds=[1], rows={"a": TOY, "a5": longer, "fresh": longer}, train_curve={"window": 1})
    grid.write_text(grid.read_text() + "extends: {a5: a}\n")
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--rows", "a", "--jobs", "1"]) == 0
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "2"]) == 0
    assert "a5 seed 1: continues a's run from its iteration 3" in capsys.readouterr().err
    a5, fresh = out / "toy/a5/seed_1", out / "toy/fresh/seed_1"
    assert read_rows(a5 / "metrics.csv") == read_rows(fresh / "metrics.csv") and len(read_rows(a5 / "metrics.csv")) == 5
    assert read_rows(a5 / "eval.csv") == read_rows(fresh / "eval.csv")
    lr = load_config(ROOT / "configs/train/toy.yaml").ppo.lr
    assert [float(r["lr"]) for r in read_rows(fresh / "metrics.csv")] == pytest.approx([lr, lr, lr, lr * 2 / 3, lr / 3])
    for part in ("validation", "test"):
        assert (
            json.loads((a5 / f"{part}.json").read_text())["episodes"]
            == json.loads((fresh / f"{part}.json").read_text())["episodes"]
        )
    assert len(read_rows(out / "toy/a/seed_1/metrics.csv")) == 3  # the base run is left as it was
    # the base's runs gone and its curve not kept (an earlier JSON's): the head of its extension's
    results = json.loads((res / "toy.json").read_text())
    curve = results["rows"]["a"].pop("curve")
    assert len(curve["x"]) == study.eval_points(load_config(ROOT / "configs/train/toy.yaml", TOY)) == 4
    train_curve = results["rows"]["a"].pop("train_curve")
    assert len(train_curve["x"]) == 3 and len(results["rows"]["a5"]["train_curve"]["x"]) == 5  # its iterations
    (res / "toy.json").write_text(json.dumps(results))
    shutil.rmtree(out / "toy/a")
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    kept = json.loads((res / "toy.json").read_text())["rows"]["a"]
    assert kept["curve"] == curve and kept["train_curve"] == train_curve


@pytest.mark.parametrize(
    "rows, message",
    [
        ({"a": TOY, "b": TOY + ["train.iterations=5", "ppo.lr=0.01"]}, "differs from a in more than train.iterations"),
        ({"a": TOY, "b": TOY + ["train.iterations=5", "ppo.lr_decay=0.6"]}, "learning rate differs from a's within"),
        ({"a": TOY, "b": TOY + ["train.iterations=2"]}, r"must train longer than a \(2 <= 3 iterations\)"),
        ({"a": TOY, "c": TOY}, "expected two different rows of the grid"),
    ],
)
def test_bad_extends_are_named(tmp_path, capsys, rows, message):
    grid = write_grid(tmp_path, rows=rows)
    grid.write_text(grid.read_text() + "extends: {b: a}\n")
    assert study.main([str(grid), "--out", str(tmp_path / "runs"), "--no-train"]) == 2
    assert re.search(message, capsys.readouterr().err)


def test_a_run_is_its_resolved_scenario_whether_a_value_came_from_the_file_or_an_override(tmp_path):
    """A default moved into the scenario file leaves the runs that set it by an override (and those
    that pin the old value) the runs they were."""
    grid = yaml.safe_load(write_grid(tmp_path, config="configs/train/mission.yaml", rows={"a": []}).read_text())
    key = tmp_path / "study.key"
    key.write_text(study.run_key(grid, []))
    own = load_scenario(ROOT / "configs/scenario/mission.yaml").reward.mission.slot_schedule
    other = {"arrive": "depart", "depart": "arrive"}[own]
    same = f"env.overrides.reward__mission__slot_schedule={own}"  # the scenario file's own value
    assert study.same_run(key, grid, [same])
    assert not study.same_run(key, grid, [f"env.overrides.reward__mission__slot_schedule={other}"])
    key.write_text(study.run_key(grid, [same]))
    assert study.same_run(key, grid, [])


@pytest.mark.parametrize("path", sorted((ROOT / "configs/study").glob("*.yaml")), ids=lambda p: p.name)
def test_every_grid_of_the_project_loads(path):
    grid = study.load_grid(path)
    assert grid["rows"] and (ROOT / grid["config"]).is_file()


def test_grids_that_share_runs_evaluate_them_on_the_same_episodes():
    # else each grid would evaluate the runs of the other again, on its own episodes
    by_runs = {}
    for path in sorted((ROOT / "configs/study").glob("*.yaml")):
        grid = study.load_grid(path)
        by_runs.setdefault(grid["runs"], []).append((path.name, grid["validation"], grid["test"]))
    assert len(by_runs["mission"]) > 1
    for runs, grids in by_runs.items():
        assert len({json.dumps(g[1:], sort_keys=True) for g in grids}) == 1, (runs, grids)


def test_an_evaluation_on_other_episodes_than_the_grids_is_made_again(tmp_path):
    grid = write_grid(tmp_path, seeds=[1], rows={"a": TOY})
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    run = out / "toy/a/seed_1"
    test_written = (run / "test.json").stat().st_mtime_ns
    wider = write_grid(tmp_path, seeds=[1], rows={"a": TOY}, validation={"seed": 500, "episodes": 4})
    assert study.finished(run) is not None  # evaluated, but not on the wider grid's episodes
    assert study.finished(run, study.load_grid(wider)) is None
    assert study.main([str(wider), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    validation = json.loads((run / "validation.json").read_text())
    assert validation["seeds"] == [500, 501, 502, 503] and len(validation["episodes"]["return"]) == 4
    assert (run / "test.json").stat().st_mtime_ns == test_written  # its episodes did not change
    row = json.loads((res / "toy.json").read_text())["rows"]["a"]
    assert row["validation"]["return"]["per_seed"] == [np.mean(validation["episodes"]["return"])]


def test_the_baseline_is_flown_again_when_the_grids_episodes_change(tmp_path):
    data = yaml.safe_load((ROOT / "configs/train/mission.yaml").read_text())
    data["env"]["overrides"]["episode_steps"] = 3  # short episodes: what is tested is which ones
    config = tmp_path / "mission_short.yaml"
    config.write_text(yaml.safe_dump(data))
    grid = study.load_grid(write_grid(tmp_path, config=str(config), baseline=True))
    out = tmp_path / "runs"
    first = study.scripted_baseline(grid, out)
    assert len(first["validation"]["return"]) == 2 and len(first["test"]["return"]) == 3
    test_written = (out / "scripted/test.json").stat().st_mtime_ns
    wider = study.load_grid(
        write_grid(tmp_path, config=str(config), baseline=True, validation={"seed": 500, "episodes": 3})
    )
    again = study.scripted_baseline(wider, out)
    assert json.loads((out / "scripted/validation.json").read_text())["seeds"] == [500, 501, 502]
    assert again["validation"]["return"][:2] == first["validation"]["return"]  # the same episodes first
    assert len(again["validation"]["return"]) == 3
    assert (out / "scripted/test.json").stat().st_mtime_ns == test_written  # its episodes did not change


def test_the_training_returns_height_and_fall_back_are_the_runs_figures(tmp_path):
    returns = [-100.0] * 10 + [0.0] * 20 + [-50.0] * 20  # mean -40; best 20 iterations 0, last 20 -50
    with open(tmp_path / "metrics.csv", "w") as f:
        f.write("iteration,return\n" + "".join(f"{i + 1},{r}\n" for i, r in enumerate(returns)))
    assert study.training_return(study_runs._metrics(tmp_path)) == {"train_return": -40.0, "train_return_drop": 50.0}
    with open(tmp_path / "metrics.csv", "w") as f:  # shorter than the window: no fall back to measure
        f.write("iteration,return\n1,-3.0\n2,-1.0\n")
    short = study.training_return(study_runs._metrics(tmp_path))
    assert short["train_return"] == -2.0 and np.isnan(short["train_return_drop"])
    # the one that falls back less is the better
    rows = {
        r: {"training": {"train_return_drop": {"per_seed": [d], "mean": d, "ci95": [d, d]}}}
        for r, d in (("a", 5.0), ("b", 50.0))
    }
    results = {"grid": {"table": ["train_return_drop"], "compare": [["a", "b"]]}, "rows": rows}
    assert study.comparisons(results)["a > b"]["train_return_drop"]["p"] == 1.0


def test_the_training_curve_is_the_block_means_of_the_runs_metrics(tmp_path):
    """train_curve: the paper's Figure 4 plots the training return; a metrics.csv column's means over
    blocks of `window` iterations, at each block's last, a block shorter than the window left out."""
    four = TOY + ["train.iterations=4"]
    grid = write_grid(tmp_path, rows={"a": four}, train_curve={"x": "episodes", "window": 2})
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "2"]) == 0
    curve = json.loads((res / "toy.json").read_text())["rows"]["a"]["train_curve"]
    returns = [[float(r["return"]) for r in read_rows(out / f"toy/a/seed_{s}/metrics.csv")] for s in (1, 2)]
    assert curve["of"] == ["return", "episodes", 2] and curve["x"] == [8, 16]  # 4 episodes an iteration
    assert np.allclose(curve["y"], [[np.mean(r[:2]), np.mean(r[2:])] for r in returns])
    assert (res / "toy_train_curves.png").stat().st_size > 10_000
    x, y = study.learning_curves(["a"], out / "toy", "E_d", "env_steps", [1], "metrics.csv", 3)["a"]
    e_d = [float(r["E_d"]) for r in read_rows(out / "toy/a/seed_1/metrics.csv")]
    steps = [float(r["env_steps"]) for r in read_rows(out / "toy/a/seed_1/metrics.csv")]
    assert np.allclose(y, [[np.mean(e_d[:3])]]) and x.tolist() == [steps[2]]
    assert study.learning_curves(["a"], out / "toy", "return", "env_steps", None, "metrics.csv", 5) == {}


def test_a_grid_judges_its_runs_in_the_env_its_evaluate_key_names(tmp_path):
    # the same runs judged in the env they trained in and in another (longer episodes): both kept
    grid = write_grid(tmp_path, seeds=[1], rows={"a": TOY})
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    first = study.load_grid(grid)
    other = write_grid(
        tmp_path, seeds=[1], rows={"a": TOY}, evaluate={"name": "long", "set": ["env.overrides.episode_len=30"]}
    )
    assert study.main([str(other), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    run = out / "toy/a/seed_1"
    trained_in = json.loads((run / "test.json").read_text())["episodes"]
    judged_in = json.loads((run / "test-long.json").read_text())["episodes"]
    assert max(trained_in["ep_len"]) <= 20 < max(judged_in["ep_len"]) <= 30
    row = json.loads((res / "toy.json").read_text())["rows"]["a"]
    assert row["test"]["ep_len"]["per_seed"] == [np.mean(judged_in["ep_len"])]
    assert study.finished(run, first)["test"] == trained_in  # the first is kept


@pytest.mark.parametrize(
    "evaluate",
    [{"name": "jsbsim"}, {"name": "a b", "set": ["env.backend=jsbsim"]}, {"name": "x", "set": ["ppo.lr=1"]}, {"x": 1}],
)
def test_a_bad_evaluate_key_is_named(tmp_path, evaluate):
    with pytest.raises(study.StudyError, match="evaluate must be"):
        study.load_grid(write_grid(tmp_path, evaluate=evaluate))


def test_a_run_continues_a_base_without_evaluations_during_training(tmp_path, capsys):
    # train.eval_episodes = 0 (the scratch config's): the base run has no eval.csv to copy
    quiet = TOY + ["train.eval_episodes=0"]
    grid = write_grid(tmp_path, seeds=[1], rows={"a": quiet, "a4": quiet + ["train.iterations=4"]})
    grid.write_text(grid.read_text() + "extends: {a4: a}\n")
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "1"]) == 0
    assert "a4 seed 1: continues a's run from its iteration 3" in capsys.readouterr().err
    a4 = out / "toy/a4/seed_1"
    assert len(read_rows(a4 / "metrics.csv")) == 4 and not (a4 / "eval.csv").exists()
    assert not (res / "toy_curves.png").exists()  # no evaluation curve to draw: no empty figure


def test_progress_shows_the_training_bar_one_run_at_a_time(tmp_path, capfd):
    grid = write_grid(tmp_path, seeds=[1], rows={"a": TOY})
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--progress", "--jobs", "2"]) == 2
    assert "--progress: one run at a time, with --jobs 1" in capfd.readouterr().err
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--progress", "--jobs", "1"]) == 0
    err = capfd.readouterr().err
    assert re.search(r"train: 100%\|.*\| 3/3 \[.*<.*steps=0\.00M sps=\d+ ret=-?[\d.]+", err), err
    assert "train:" not in (out / "toy/a/seed_1/study.log").read_text()


def test_an_extends_row_trains_to_its_budget_from_the_config_file(tmp_path, capsys):
    # the extension names no train.iterations: its budget is the config file's (30), not the copied
    # base run's config.yaml (2)
    base = [s for s in TOY if not s.startswith("train.iterations")] + ["train.eval_episodes=0"]
    grid = write_grid(tmp_path, seeds=[1], rows={"a_short": base + ["train.iterations=2"], "b_full": base})
    grid.write_text(grid.read_text() + "extends: {b_full: a_short}\n")  # the rows in order: the base first
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "1"]) == 0
    assert "b_full seed 1: continues a_short's run from its iteration 2" in capsys.readouterr().err
    iterations = load_config(ROOT / "configs/train/toy.yaml").train.iterations
    assert len(read_rows(out / "toy/b_full/seed_1/metrics.csv")) == iterations > 2


def test_the_rows_of_a_chain_run_in_one_job_each_after_the_row_it_extends():
    extends = {"b": "a", "c": "b", "d": "a"}
    assert study_cli.chains(["c", "x", "b", "a"], extends) == [["a", "b", "c"], ["x"]]
    assert study_cli.chains(["a", "d", "b"], extends) == [["a", "d", "b"]]
    assert study_cli.chains(["c"], extends) == [["c"]]  # its base not asked for: from its finished run, if any


def test_an_extends_row_trained_beside_its_base_waits_for_it(tmp_path, capsys):
    # two jobs for one seed's chain: the extension starts from its base's finished run, never from
    # the start beside it
    quiet = TOY + ["train.eval_episodes=0"]
    grid = write_grid(tmp_path, seeds=[1], rows={"a": quiet, "a4": quiet + ["train.iterations=4"]})
    grid.write_text(grid.read_text() + "extends: {a4: a}\n")
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "2"]) == 0
    err = capsys.readouterr().err
    assert "a4 seed 1: continues a's run from its iteration 3" in err and "a4 seed 1: training in" not in err


def test_the_gap_is_the_same_runs_figures_in_one_env_less_the_other(tmp_path):
    grid = write_grid(tmp_path, seeds=[1, 2], rows={"a": TOY})
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res)]) == 0
    longer = {"name": "long", "set": ["env.overrides.episode_len=30"]}
    other = write_grid(tmp_path, name="toy_long", runs="toy", seeds=[1, 2], rows={"a": TOY}, evaluate=longer, gap=True)
    assert study.main([str(other), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    gap = json.loads((res / "toy_long.json").read_text())["gap"]
    assert gap["of"] == ["long", "training env"] and gap["test"]["a"]["seeds"] == [1, 2]
    for s in (1, 2):
        run = out / f"toy/a/seed_{s}"
        long, short = (json.loads((run / f).read_text())["episodes"]["E_d"] for f in ("test-long.json", "test.json"))
        assert gap["test"]["a"]["E_d"]["per_seed"][s - 1] == pytest.approx(np.mean(long) - np.mean(short))
    assert np.mean(gap["test"]["a"]["E_d"]["per_seed"]) > 0  # the longer episodes sum more formation error
    assert "| gap: long less training env | seeds |" in (res / "toy_long.md").read_text()


def test_growth_draws_the_rows_figures_against_their_env_steps_and_part_picks_the_tables_episodes(tmp_path):
    quiet = TOY + ["train.eval_episodes=0"]
    rows = {"a": quiet, "a4": quiet + ["train.iterations=4"]}
    grid = write_grid(tmp_path, seeds=[1], rows=rows, growth=["E_d", "success"], part="validation")
    grid.write_text(grid.read_text() + "extends: {a4: a}\n")
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--jobs", "1"]) == 0
    assert (res / "toy_growth.png").stat().st_size > 10_000
    assert "(seeds 500-501, deterministic actions)" in (res / "toy.md").read_text()  # the validation episodes
    alone = write_grid(tmp_path, seeds=[1], rows={"a": quiet}, growth=["E_d"])
    assert study.main([str(alone), "--out", str(out), "--results", str(res), "--no-train"]) == 0
    assert not (res / "toy_growth.png").exists()  # one budget: no growth to draw
    assert "(seeds 1000-1002, deterministic actions)" in (res / "toy.md").read_text()


def test_a_row_starts_from_the_checkpoint_of_a_longer_run_that_passed_through_it(tmp_path, capsys):
    # the longer run trained first (a choice decided at the full budget): its shorter rows start
    # from its checkpoint within their budget and train the rest, the run trained from the start
    every2 = TOY + ["train.checkpoint_every=2"]
    rows = {"a": every2, "a5": every2 + ["train.iterations=5"], "fresh": every2}
    grid = write_grid(tmp_path, seeds=[1], rows=rows, train_curve={"window": 1})
    grid.write_text(grid.read_text() + "extends: {a5: a}\n")
    out, res = tmp_path / "runs", tmp_path / "results"
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--rows", "a5", "fresh"]) == 0
    assert study.main([str(grid), "--out", str(out), "--results", str(res), "--rows", "a"]) == 0
    err = capsys.readouterr().err
    assert "a seed 1: starts from the checkpoint of a5's run at iteration 2" in err
    a, fresh = out / "toy/a/seed_1", out / "toy/fresh/seed_1"
    assert read_rows(a / "metrics.csv") == read_rows(fresh / "metrics.csv") and len(read_rows(a / "metrics.csv")) == 3
    for part in ("validation", "test"):
        assert (
            json.loads((a / f"{part}.json").read_text())["episodes"]
            == json.loads((fresh / f"{part}.json").read_text())["episodes"]
        )
    assert len(read_rows(out / "toy/a5/seed_1/metrics.csv")) == 5  # the longer run is left as it was
