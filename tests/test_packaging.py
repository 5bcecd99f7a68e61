"""The repository as a package: one version, a license, package data, and a wheel that works outside
the checkout."""

from pathlib import Path

import pytest

import majppo

ROOT = Path(__file__).resolve().parents[1]


def test_one_version_and_a_license():
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "majppo.__version__"}
    assert project["project"]["license"] == "MIT" and project["project"]["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "Copyright (c) the majppo-jsbsim authors" in text
    assert majppo.__version__.count(".") == 2


def test_shipped_configs_are_found_by_name(tmp_path, monkeypatch):
    import re

    from jsbsim_env import ScenarioError, load_scenario
    from jsbsim_env.resources import shipped_scenarios
    from majppo.resources import config_file, shipped_configs

    assert shipped_scenarios() == sorted(p.stem for p in (ROOT / "configs/scenario").glob("*.yaml"))
    assert shipped_configs() == sorted(p.stem for p in (ROOT / "configs/train").glob("*.yaml"))
    named = set(re.findall(r"configs/(scenario|train)/(\w+)\.yaml", (ROOT / "README.md").read_text()))
    assert named and all(n in (shipped_scenarios() if kind == "scenario" else shipped_configs()) for kind, n in named)
    monkeypatch.chdir(tmp_path)  # a name, not a path relative to the checkout
    assert load_scenario("tracking") == load_scenario(ROOT / "configs/scenario/tracking.yaml")
    assert load_scenario("tracking").reward.variant == "tracking"
    assert load_scenario("configs/scenario/tracking.yaml") == load_scenario("tracking")  # the README's path
    assert config_file("configs/train/quick.yaml") == config_file("quick") and config_file("quick").is_file()
    assert config_file("elsewhere/quick.yaml") is None  # a path of the user's own is never redirected
    with pytest.raises(ScenarioError, match=f"shipped scenarios: {', '.join(shipped_scenarios())}"):
        load_scenario("trackin")


def test_train_accepts_a_shipped_config_name(tmp_path, monkeypatch, capsys):
    from majppo import cli
    from majppo.resources import shipped_configs
    from majppo_helpers import TOY

    monkeypatch.chdir(tmp_path)
    sets = [a for kv in TOY + ["train.iterations=1", "train.eval_episodes=0"] for a in ("--set", kv)]
    assert cli.main(["train", "--config", "toy", "--out", "run", "--no-progress", *sets]) == 0
    assert (tmp_path / "run/checkpoints/last.pt").exists()
    assert cli.main(["train", "--config", "toyy", "--out", "run2", "--no-progress"]) == 2
    assert (
        f"--config toyy: no such file, nor a shipped configuration ({', '.join(shipped_configs())})"
        in capsys.readouterr().err
    )


def test_wheel_build_is_quiet_and_ships_the_data(wheel):
    import zipfile

    path, output = wheel
    assert "Warning" not in output and "warning" not in output, output
    names = zipfile.ZipFile(path).namelist()
    for f in [
        "jsbsim_env/aircraft/aerosonde/aerosonde.xml",
        "jsbsim_env/aircraft/aerosonde/Systems/attitude-autopilot.xml",
        *(f"jsbsim_env/scenarios/{p.name}" for p in (ROOT / "configs/scenario").glob("*.yaml")),
        *(f"majppo/configs/{p.name}" for p in (ROOT / "configs/train").glob("*.yaml")),
        # every module of the packages' subpackages (pyproject lists each package: a missing one is left out)
        *(str(p.relative_to(ROOT)) for pkg in ("jsbsim_env", "majppo") for p in (ROOT / pkg).rglob("*.py")),
    ]:
        assert f in names, f
    dist_info = f"majppo-{majppo.__version__}.dist-info"
    assert f"{dist_info}/licenses/LICENSE" in names
    assert f"Version: {majppo.__version__}" in zipfile.ZipFile(path).read(f"{dist_info}/METADATA").decode()


# Run in the fresh venv: every shipped scenario by name, whole episodes of the zero policy.
_ENV_SCRIPT = """
import jsbsim_env, majppo
from jsbsim_env import FormationEnv
from jsbsim_env.baselines.policies import ZeroPolicy
from jsbsim_env.resources import shipped_scenarios
for name in shipped_scenarios():
    env = FormationEnv(name)
    obs, _ = env.reset(seed=0)
    policy, done, steps = ZeroPolicy(env), False, 0
    while not done:
        obs, rew, term, trunc, info = env.step(policy(obs))
        done, steps = any(term.values()) or any(trunc.values()), steps + 1
    env.close()
    print(name, env.scenario.reward.variant, steps)
print(jsbsim_env.__file__)
print(majppo.__file__)
"""


@pytest.mark.slow
def test_installed_wheel_runs_every_shipped_scenario_and_training_config(wheel, tmp_path):
    """The wheel in a fresh venv outside the checkout: FormationEnv on every shipped scenario and one
    iteration of ``majppo train`` on every shipped training config, each found by name."""
    import os
    import subprocess
    import sys
    import sysconfig

    from jsbsim_env.resources import shipped_scenarios
    from majppo.resources import shipped_configs

    # The dependencies (torch, jsbsim, ...) without a download: this environment's site-packages become
    # the fresh venv's user site (PYTHONUSERBASE; a venv with system site packages reads one). It comes
    # before the venv's own site-packages on sys.path, but it holds no majppo or jsbsim_env directory
    # (the checkout's editable install is a meta path finder, consulted last): the wheel's are imported.
    deps = sysconfig.get_path("purelib", f"{os.name}_user", vars={"userbase": sys.prefix})
    if not Path(deps, "torch").is_dir():
        pytest.skip(f"the dependencies are not in {deps}")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    r = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q", str(wheel[0])],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0 and "arning" not in r.stdout + r.stderr, r.stdout + r.stderr
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(tmp_path), "PYTHONUSERBASE": sys.prefix}
    if "TMPDIR" in os.environ:
        env["TMPDIR"] = os.environ["TMPDIR"]
    out = subprocess.run(
        [str(py), "-c", _ENV_SCRIPT], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split("\n")
    assert [ln.split()[0] for ln in lines[:-3]] == shipped_scenarios() and lines[:-3]
    assert all(ln.endswith(" 50") for ln in lines[:-3])  # whole episodes (crashes never happen at trim)
    assert all(p.startswith(purelib) for p in lines[-3:-1]), lines  # the wheel, not the checkout
    for name in shipped_configs():
        run = tmp_path / f"run-{name}"
        r = subprocess.run(
            [
                str(venv / "bin" / "majppo"),
                "train",
                "--config",
                name,
                "--out",
                str(run),
                "--no-progress",
                "--workers",
                "1",
                "--set",
                "train.iterations=1",
                "--set",
                "train.episodes_per_iteration=2",
                "--set",
                "train.eval_episodes=1",
            ],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert r.returncode == 0, (name, r.stdout, r.stderr)
        assert (run / "checkpoints/last.pt").is_file() and "done: 1 iterations" in r.stdout, name


def test_the_repository_stands_on_its_own():
    """No file points to documents outside the repository; the paper is cited by title and DOI and the
    decisions where it is ambiguous live in docs/decisions.md."""
    import re

    outside = re.compile(r"\.\./shared\b|\bshared[/\\](notes|paper|hooks)\b")
    skip = {".git", ".venv", "build", "dist", "runs"}
    for f in ROOT.rglob("*"):
        if f.suffix in (".py", ".md", ".yaml", ".sh") and not skip & set(f.relative_to(ROOT).parts):
            assert not outside.search(f.read_text()), f
    readme, decisions = (ROOT / "README.md").read_text(), (ROOT / "docs/decisions.md").read_text()
    for text in (readme, decisions):
        assert "10.3390/s20164546" in text and "Sensors 2020, 20(16), 4546" in text
    assert "docs/decisions.md" in readme and "eq. (14)" in decisions
