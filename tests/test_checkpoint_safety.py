"""A run directory from somewhere else runs no code of its author's: its checkpoint is read without
pickle's arbitrary objects (majppo.checkpoint) and its env.factory is imported only if it is the
project's, registered, or allowed on the command line (majppo.factories); the project's checkpoints,
older ones included, still evaluate."""

import os
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import torch

from majppo import cli, factories
from majppo.checkpoint import CheckpointError, load_checkpoint
from majppo.trainer import Trainer
from majppo_helpers import toy_config

ROOT = Path(__file__).parents[1]


class RunsCode:
    """What a malicious checkpoint carries: unpickling it calls os.system."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory):
    run = tmp_path_factory.mktemp("safety") / "toy"
    tr = Trainer(toy_config("train.iterations=1"), run, progress=False)
    tr.train()
    tr.close()
    return run


@pytest.fixture(autouse=True)
def no_allowed_factories(monkeypatch):
    """--allow-factory in an in-process command allows for this test only."""
    monkeypatch.setattr(factories, "_allowed", set())


def copy_run(toy_run, dest: Path, **changes) -> Path:
    """A copy of the toy run whose last.pt is its payload changed by `changes`, saved with torch.save
    as the trainer always has (the format of this project's checkpoints, old and new)."""
    shutil.copytree(toy_run, dest)
    ck = torch.load(toy_run / "checkpoints/last.pt", weights_only=False)
    for k, v in changes.items():
        ck[k] = v
    torch.save(ck, dest / "checkpoints/last.pt")
    return dest


def majppo(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "majppo", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *(env or [])])},
        timeout=300,
    )


def one_line_error(r) -> str:
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines[0]


def test_a_checkpoint_that_runs_code_is_refused_by_eval_replay_and_resume(toy_run, tmp_path):
    marker = tmp_path / "ran"
    run = copy_run(toy_run, tmp_path / "evil", extra=RunsCode(marker))
    ck = str(run / "checkpoints/last.pt")
    for args in (
        ["eval", "--run", str(run), "--episodes", "1"],
        ["replay", "--run", str(run), "--rrd", str(tmp_path / "r.rrd")],
        ["train", "--resume", "--out", str(run), "--no-progress"],
    ):
        line = one_line_error(majppo(*args))
        assert ck in line and "posix.system" in line and "--trust-checkpoint" in line, line
    assert not marker.exists()
    assert not (tmp_path / "r.rrd").exists()


def test_the_projects_checkpoints_old_and_new_evaluate_without_a_flag(toy_run, tmp_path, capsys):
    old = copy_run(toy_run, tmp_path / "old")  # torch.save of the trainer's payload: numpy arrays, EnvSpec
    for run in (toy_run, old):
        assert cli.main(["eval", "--run", str(run), "--episodes", "1"]) == 0
        assert "iteration 1" in capsys.readouterr().out
    ck = load_checkpoint(old / "checkpoints/last.pt")
    assert ck["iteration"] == 1 and ck["rng"]["numpy"][0] == "MT19937"


def test_a_foreign_object_loads_only_when_trusted(toy_run, tmp_path, capsys):
    run = copy_run(toy_run, tmp_path / "foreign", note=Fraction(1, 3))
    assert cli.main(["eval", "--run", str(run), "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "fractions.Fraction" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["eval", "--run", str(run), "--episodes", "1", "--trust-checkpoint"]) == 0
    with pytest.raises(CheckpointError, match="fractions.Fraction"):
        Trainer(toy_config("train.iterations=2"), run, resume=True, progress=False)
    tr = Trainer(toy_config("train.iterations=2"), run, resume=True, progress=False, trust_checkpoint=True)
    assert tr.iteration == 1  # and the refused attempt above left the run's lock free
    tr.close()


@pytest.mark.parametrize(
    "content, why",
    [
        (b"not a checkpoint", "not a readable checkpoint"),
        (None, "not a majppo checkpoint (it holds a list"),
        ({"iteration": 1}, "not a majppo checkpoint (no env_steps"),
    ],
)
def test_a_file_that_is_not_a_checkpoint_is_named(tmp_path, content, why):
    path = tmp_path / "x.pt"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        torch.save([1, 2] if content is None else content, path)
    with pytest.raises(CheckpointError, match=re.escape(why)) as e:
        load_checkpoint(path)
    assert str(e.value).startswith(str(path))


def test_a_checkpoint_written_with_pickle_protocol_4_names_what_it_holds(toy_run, tmp_path):
    ck = torch.load(toy_run / "checkpoints/last.pt", weights_only=False)
    ck["extra"] = RunsCode(tmp_path / "ran")
    torch.save(ck, tmp_path / "p4.pt", pickle_protocol=4)
    with pytest.raises(CheckpointError, match="posix.system"):
        load_checkpoint(tmp_path / "p4.pt")
    assert not (tmp_path / "ran").exists()


# ----------------------------------------------------------------------------- env.factory


def write_env_module(d: Path, marker: Path) -> None:
    """A module whose import leaves a marker (the code a stranger's factory would run) and whose
    attribute is a working env."""
    d.mkdir(exist_ok=True)
    (d / "stranger_env.py").write_text(
        f"from pathlib import Path\nPath({str(marker)!r}).touch()\nfrom majppo.toy import ToyFormationEnv as Env\n"
    )


def test_a_runs_factory_is_imported_only_if_allowed(toy_run, tmp_path):
    marker, mods = tmp_path / "imported", tmp_path / "mods"
    write_env_module(mods, marker)
    cfg = torch.load(toy_run / "checkpoints/last.pt", weights_only=False)["config"]
    cfg["env"]["factory"] = "stranger_env:Env"
    run = copy_run(toy_run, tmp_path / "stranger", config=cfg)
    line = one_line_error(majppo("eval", "--run", str(run), "--episodes", "1", env=[str(mods)]))
    assert "'stranger_env:Env'" in line and "--allow-factory stranger_env:Env" in line, line
    assert not marker.exists()
    r = majppo("eval", "--run", str(run), "--episodes", "1", "--allow-factory", "stranger_env:Env", env=[str(mods)])
    assert r.returncode == 0, r.stderr
    assert marker.exists()


def test_a_config_files_factory_needs_the_users_say_to_train(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("env:\n  factory: os:system\n")
    line = one_line_error(majppo("train", "--config", str(cfg), "--out", str(tmp_path / "r"), "--no-progress"))
    assert "'os:system'" in line
    assert not (tmp_path / "r").exists()


def test_project_envs_under_any_alias_and_entry_points_are_allowed(tmp_path, monkeypatch):
    factories.check("jsbsim_env.task.formation_env:FormationEnv")  # the same class as jsbsim_env:FormationEnv
    factories.check("majppo.toy:ToyFormationEnv")
    with pytest.raises(factories.FactoryNotAllowed, match="not one of the project's envs"):
        factories.check("majppo.checkpoint:load_checkpoint")  # project code, but not an env
    with pytest.raises(ImportError, match="no attribute 'Nope'"):
        factories.check("majppo.toy:Nope")
    with pytest.raises(factories.FactoryNotAllowed):
        factories.check("stranger_env:Env")
    # an installed package's entry point: a distribution on sys.path that registers one
    dist = tmp_path / "stranger-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: stranger\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[{factories.ENTRY_POINT_GROUP}]\nstranger = stranger_env:Env\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "stranger_env:Env" in factories.entry_point_factories()
    factories.check("stranger_env:Env")


def test_a_checkpoint_written_with_numpy_1_loads_with_numpy_2(toy_run, tmp_path):
    """numpy 1 pickles its arrays' reconstruction as numpy.core.multiarray._reconstruct, numpy 2 as
    numpy._core.multiarray._reconstruct: the allow-list has both names (the file is this project's
    checkpoint with the module renamed in its pickle, as numpy 1 writes it)."""
    import zipfile

    out = tmp_path / "numpy1.pt"
    with zipfile.ZipFile(toy_run / "checkpoints/last.pt") as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename.endswith("data.pkl"):
                other = {b"numpy._core.": b"numpy.core.", b"numpy.core.": b"numpy._core."}
                old = next(k for k in other if k + b"multiarray" in data)
                data = data.replace(old + b"multiarray", other[old] + b"multiarray")
            zout.writestr(info, data)
    assert load_checkpoint(out)["iteration"] == 1


def test_checkpoints_load_in_threads_at_once(toy_run):
    """The study loads checkpoints from --jobs threads: torch's safe_globals context, one process-wide
    list swapped in and out, ended one thread's allowance in the middle of another's load."""
    from concurrent.futures import ThreadPoolExecutor

    paths = [toy_run / "checkpoints/last.pt"] * 16
    with ThreadPoolExecutor(4) as pool:
        assert [ck["iteration"] for ck in pool.map(load_checkpoint, paths)] == [1] * 16
