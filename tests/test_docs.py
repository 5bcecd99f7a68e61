"""The documentation: its Python examples run, the README's headline table is the results', and
the pages list every scenario and configuration key. (CI builds the site: `mkdocs build --strict`.)"""

import dataclasses
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
# history.md records the code of past measurements as it was run (minutes each), not examples
PAGES = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name != "history.md")]
EXAMPLES = [
    pytest.param(page, k, block, id=f"{page.relative_to(ROOT)}#{k}")
    for page in PAGES
    for k, block in enumerate(re.findall(r"^```python\n(.*?)^```", page.read_text(), re.S | re.M))
]


@pytest.mark.parametrize("page, k, block", EXAMPLES)
def test_the_python_examples_run(page, k, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples name shipped files by name or by path, from any directory
    exec(compile(block, f"{page.name} example {k}", "exec"), {"__name__": "__docs__"})


def test_there_are_examples_on_the_pages_that_show_the_api():
    shown = {Path(p.values[0]).name for p in EXAMPLES}
    assert {"README.md", "environments.md", "vector-env.md", "training.md", "aircraft.md"} <= shown


# the README's headline rows: (label, results file, row) -> the study's own cell format
HEADLINE = [
    ("MAJPPO, a correction to the scripted baseline (`mission`, 500 iterations)", "mission", "mission"),
    ("MAJPPO, the same at 400 iterations (`mission_400`)", "algorithms", "mission_400"),
    ("MAIPPO, the same at 400 iterations", "algorithms", "maippo"),
    ("MAPPO, the same at 400 iterations", "algorithms", "mappo"),
    (
        "MAJPPO from scratch, trained on the compiled model, judged on JSBSim (`scratch`, 5.8 M env steps)",
        "scratch",
        "scratch",
    ),
    ("the same with Adam at 3e-4 before it was chosen over (`scratch_lr3e-4`)", "scratch_lr3e-4", "scratch"),
    ("scripted baseline (row `scripted`)", "mission", "scripted"),
    ("scripted baseline (row `scripted (AMD EPYC, 2 cores)`)", "mission", "scripted (AMD EPYC, 2 cores)"),
    ("MAJPPO from scratch, the paper's reward and observation (632 iterations)", "paper", "majppo"),
    ("scripted baseline, the paper's scenario", "paper", "scripted"),
]


def test_the_readme_headline_table_is_the_results():
    """The README holds no table a study writes; its one headline table is checked against the
    results JSONs here, so a study that changes them fails this test until the table follows."""
    from majppo.study.report import _fmt

    readme = (ROOT / "README.md").read_text()
    for label, grid, row in HEADLINE:
        r = json.loads((ROOT / "docs/results" / f"{grid}.json").read_text())["rows"][row]["test"]
        cells = [_fmt(m, r) for m in ("E_d", "E_h", "E_v", "collision", "success")]
        if len(r["seeds"]) == 1:  # one run: no interval
            cells = [c.split(" [")[0] for c in cells]
        line = "| " + " | ".join([label, str(len(r["seeds"]))] + cells) + " |"
        assert line in readme, line


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 300


def _keys(cls, prefix=""):
    for f in dataclasses.fields(cls):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default):
            yield from _keys(type(default), f"{prefix}{f.name}.")
        else:
            yield prefix + f.name


def test_every_scenario_and_configuration_key_is_documented():
    from jsbsim_env.task.scenario import Scenario
    from majppo.config import Config

    for cls, page in ((Scenario, "environments.md"), (Config, "training.md")):
        text = (ROOT / "docs" / page).read_text()
        missing = [k for k in _keys(cls) if f"| `{k}` |" not in text]
        assert not missing, f"docs/{page} has no row for {missing}"
