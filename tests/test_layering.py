"""The packages' layering (docs/architecture.md), read from the source with ``ast``: which room of
jsbsim_env may import which, and no import circle in jsbsim_env or majppo. Every import counts, those
inside functions too (a function-level import is still a dependency, only a later one)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("jsbsim_env", "majppo")

# Who may import what inside jsbsim_env: the modules under a prefix import only modules under the
# prefixes listed (their own included). Modules not under a prefix (the package's __init__, the
# composition root) may import anything, circles excepted.
SHARED = ("jsbsim_env.geometry", "jsbsim_env.resources")  # leaf modules of every room
RULES = {
    "jsbsim_env.geometry": (),
    "jsbsim_env.resources": (),
    "jsbsim_env.simulation": ("jsbsim_env.simulation", *SHARED),
    "jsbsim_env.task.step_record": (),  # the records the task emits and recording reads
    "jsbsim_env.task.render": ("jsbsim_env.task", "jsbsim_env.recording"),  # the one way to recording
    "jsbsim_env.task": ("jsbsim_env.task", "jsbsim_env.simulation", *SHARED),
    "jsbsim_env.recording": ("jsbsim_env.recording", "jsbsim_env.task.step_record", "jsbsim_env.geometry"),
    "jsbsim_env.baselines": ("jsbsim_env.baselines", "jsbsim_env.simulation", *SHARED),
    "jsbsim_env.validation": ("jsbsim_env.validation", "jsbsim_env.simulation", *SHARED),
}


def module_files() -> dict[str, Path]:
    """{dotted module name: file} of the packages (a package is its __init__.py)."""
    out = {}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = f
    return out


def import_graph(files: dict[str, Path]) -> dict[str, set[str]]:
    """{module: the modules of the packages it imports}. ``from P import name`` is an import of P.name
    when that is a module, else of P; the parent packages a name passes through are not counted
    (importing them is Python's, and their __init__ is the composition root)."""
    graph = {}
    for mod, f in files.items():
        package = mod if f.name == "__init__.py" else mod.rpartition(".")[0]
        deps = set()
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(base + ([node.module] if node.module else []))
                else:
                    base = node.module
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base for a in node.names]
            else:
                continue
            deps.update(t for t in targets if t in files and t != mod)
        graph[mod] = deps
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of the graph (its modules, the first repeated at the end), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m):
        state[m] = 1
        path.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                return path[path.index(d) :] + [d]
            if d not in state and (c := visit(d)):
                return c
        path.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


def rule_of(mod: str):
    """The most specific rule over `mod` (its prefix, allowed prefixes), or None."""
    keys = [k for k in RULES if mod == k or mod.startswith(k + ".")]
    return max(keys, key=len) if keys else None


def under(mod: str, prefix: str) -> bool:
    return mod == prefix or mod.startswith(prefix + ".")


def violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for mod, deps in sorted(graph.items()):
        if mod.startswith("majppo"):
            bad += [
                f"{mod} imports {d} (majppo names the envs by import path only)" for d in deps if under(d, "jsbsim_env")
            ]
            continue
        bad += [f"{mod} imports {d} (jsbsim_env does not import the trainer)" for d in deps if under(d, "majppo")]
        key = rule_of(mod)
        if key is None:
            continue
        bad += [
            f"{mod} imports {d}: the rule of {key} allows {', '.join(RULES[key]) or 'nothing of the package'}"
            for d in sorted(deps)
            if under(d, "jsbsim_env") and not any(under(d, p) for p in RULES[key])
        ]
    return bad


@pytest.fixture(scope="module")
def graph():
    return import_graph(module_files())


def test_the_graph_is_read(graph):
    """The graph holds the modules and the imports the rules are about (a parse that found nothing
    would pass every rule)."""
    assert {"jsbsim_env.simulation.uav", "jsbsim_env.task.core", "jsbsim_env.recording", "majppo.rollout"} <= set(graph)
    assert "jsbsim_env.simulation.backend" in graph["jsbsim_env.simulation.jsbsim_backend"]
    assert "jsbsim_env.simulation.jsbsim_backend" in graph["jsbsim_env.simulation.uav"]  # a function-level import
    assert "jsbsim_env.task.metrics" in graph["jsbsim_env.task.core"]  # from . import metrics
    assert "jsbsim_env.task.step_record" in graph["jsbsim_env.recording"]
    assert "majppo.ray_backend" in graph["majppo.backends"]


def test_rooms_import_only_what_their_layer_allows(graph):
    """simulation imports no task, baselines, recording or validation; recording only the step records
    and geometry (not the envs); the task no baselines (its prior comes by name, jsbsim_env.task.priors);
    baselines and validation only the simulation; jsbsim_env and majppo not each other."""
    assert violations(graph) == []


def test_no_import_circle(graph):
    assert find_cycle(graph) is None


def test_the_checks_find_what_they_look_for():
    """The circle finder and the rules on a graph with a circle and the imports the layering forbids."""
    g = {
        "jsbsim_env.simulation.uav": {"jsbsim_env.simulation.jsbsim_backend", "jsbsim_env.task.scenario"},
        "jsbsim_env.simulation.jsbsim_backend": {"jsbsim_env.simulation.uav"},
        "jsbsim_env.task.core": {"jsbsim_env.baselines.policies", "jsbsim_env.task.step_record"},
        "jsbsim_env.recording.episode": {"jsbsim_env.task.formation_env", "jsbsim_env.task.step_record"},
        "majppo.replay": {"jsbsim_env.baselines.policies"},
    }
    cycle = find_cycle(g)
    assert cycle is not None and cycle[0] == cycle[-1]
    assert set(cycle) == {"jsbsim_env.simulation.uav", "jsbsim_env.simulation.jsbsim_backend"}
    assert violations(g) == [
        "jsbsim_env.recording.episode imports jsbsim_env.task.formation_env: the rule of jsbsim_env.recording allows "
        "jsbsim_env.recording, jsbsim_env.task.step_record, jsbsim_env.geometry",
        "jsbsim_env.simulation.uav imports jsbsim_env.task.scenario: the rule of jsbsim_env.simulation allows "
        "jsbsim_env.simulation, jsbsim_env.geometry, jsbsim_env.resources",
        "jsbsim_env.task.core imports jsbsim_env.baselines.policies: the rule of jsbsim_env.task allows "
        "jsbsim_env.task, jsbsim_env.simulation, jsbsim_env.geometry, jsbsim_env.resources",
        "majppo.replay imports jsbsim_env.baselines.policies (majppo names the envs by import path only)",
    ]
