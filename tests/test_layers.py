"""flexarm's modules stand on floors: the import graph, imports inside functions included, has no cycle.

The graph is read from the source (the AST of every module under src/flexarm, every ``import`` and
``from ... import`` wherever it stands: module level, inside functions, under ``if TYPE_CHECKING``), so an
import written inside a function to dodge a cycle counts like any other.  An edge goes to the most specific
module an import names (``from flexarm.plant import FlexibleArm`` -> flexarm.plant; ``from flexarm import
plant`` -> flexarm.plant; ``from flexarm.controllers import Servo`` -> flexarm.controllers, the package's
``__init__``).  The layer order itself is import-linter's contract in pyproject.toml (``lint-imports``);
this test proves the part a layers contract cannot: that no two modules of one layer import each other in a
ring, and it prints the ring when there is one.

    python3 tests/test_layers.py            # print every cycle (strongly connected set) of the graph
"""

from __future__ import annotations

import ast
import os
import sys
from pathlib import Path

import pytest
from source_trees import collector_paused, nodes_by_type, statements, tree  # noqa: F401 (a module fixture)

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "flexarm"


def modules(src: Path = SRC) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package (``__init__`` files name the package)."""
    out = {}
    for path in sorted((src / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The most specific known module that ``name`` (a dotted path, perhaps ending in an attribute) names."""
    while name:
        if name in known:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that ``module`` imports anywhere in its body."""
    is_package = path.name == "__init__.py"
    out = set()
    for node in statements(tree(path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    target = _resolve(alias.name, known)
                    if target:
                        out.add(target)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            if prefix.split(".")[0] != PACKAGE:
                continue
            for alias in node.names:
                target = _resolve(f"{prefix}.{alias.name}", known) if alias.name != "*" else None
                target = target or _resolve(prefix, known)
                if target:
                    out.add(target)
    out.discard(module)
    return out


def graph(src: Path = SRC) -> dict[str, set[str]]:
    """module -> the package's modules it imports (function-level imports included)."""
    known = modules(src)
    return {m: imports_of(m, p, known) for m, p in known.items()}


def strongly_connected(g: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected sets of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in sorted(g):
        if root in index:
            continue
        work = [(root, iter(sorted(g[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(g.get(child, ())))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    members = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        members.append(member)
                        if member == node:
                            break
                    if len(members) > 1:
                        out.append(sorted(members))
    return out


def a_cycle(g: dict[str, set[str]], members: list[str]) -> list[str]:
    """One closed path through a strongly connected set, to print (a -> b -> ... -> a)."""
    inside = set(members)
    start = members[0]
    previous = {start: None}
    queue = [start]
    while queue:  # breadth-first: the shortest ring back to the start
        node = queue.pop(0)
        for child in sorted(g[node] & inside):
            if child == start:
                path = [node]
                while previous[path[-1]] is not None:
                    path.append(previous[path[-1]])
                return [start] + path[::-1][1:] + [start] if len(path) > 1 else [start, node, start]
            if child not in previous:
                previous[child] = node
                queue.append(child)
    return members


def describe(g: dict[str, set[str]]) -> str:
    lines = []
    for members in strongly_connected(g):
        lines.append(f"{len(members)} modules in one cycle, e.g. " + " -> ".join(a_cycle(g, members)))
        lines.append("  " + ", ".join(members))
    return "\n".join(lines)


def test_the_import_graph_has_no_cycle():
    g = graph()
    assert len(g) > 100  # the walk found the package
    cycles = strongly_connected(g)
    assert not cycles, "\n" + describe(g)


def test_the_walk_counts_imports_inside_functions(tmp_path):
    pkg = tmp_path / PACKAGE
    (pkg / "low").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "low" / "__init__.py").write_text("")
    (pkg / "low" / "a.py").write_text("def f():\n    from ..high import g\n    return g\n")
    (pkg / "high.py").write_text("from .low.a import f\n\ndef g():\n    return f\n")
    g = graph(tmp_path)
    assert g[f"{PACKAGE}.low.a"] == {f"{PACKAGE}.high"}
    assert g[f"{PACKAGE}.high"] == {f"{PACKAGE}.low.a"}
    assert strongly_connected(g) == [[f"{PACKAGE}.high", f"{PACKAGE}.low.a"]]


def test_the_layer_contract_holds():
    """import-linter's layers contract of pyproject.toml (every subpackage on its floor; imports inside
    functions counted), as ``lint-imports`` checks it in .ci/run."""
    pytest.importorskip("importlinter")
    import subprocess

    proc = subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command; "
                           "sys.exit(lint_imports_command())"], cwd=SRC.parent, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(SRC)}, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "1 kept, 0 broken" in proc.stdout


def test_the_run_path_goes_one_way():
    """runner.run reaches the compiled kernel without re-entering the runner: once the run has left
    flexarm.runner for the modules below it, no call comes back up into flexarm.runner (a tracing check of
    every Python call of a short base run)."""
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    config = load_scenario("base", ["solver.t_end=0.2"])
    run(config)  # warm: the kernel is built or loaded once, outside the trace
    re_entered, reached = [], set()

    def module_of(frame):
        return frame.f_globals.get("__name__", "")

    def profile(frame, event, arg):
        if event != "call":
            return
        name = module_of(frame)
        if not name.startswith("flexarm."):
            return
        reached.add(name)
        if name != "flexarm.runner":
            return
        below = frame.f_back
        left = False
        while below is not None:  # a runner frame under a frame of another flexarm module: re-entered
            other = module_of(below)
            if other.startswith("flexarm.") and other != "flexarm.runner":
                left = True
            elif other == "flexarm.runner" and left:
                re_entered.append(frame.f_code.co_name)
                break
            below = below.f_back

    sys.setprofile(profile)
    try:
        result = run(config)
    finally:
        sys.setprofile(None)
    assert result.solver_stats["backend"] == "compiled"
    assert "flexarm.compiled.hybrid" in reached and "flexarm.plant" in reached
    assert not re_entered, f"the run re-entered the runner at {sorted(set(re_entered))}"


#: The registries that may tell plants apart by name (config.plant -> class; config.plant -> its settings).
PLANT_REGISTRIES = {"flexarm.plants", "flexarm.parameters.plant_settings"}
#: Drive names (axes.<axis>.drive): only the drives and the parameters that define them may compare with them.
DRIVE_NAMES = {"leadscrew", "leadscrew_friction", "free", "prescribed"}


def _switches(nodes):
    """(line, text) of every comparison of a ``.plant`` attribute with a string, every ``type(plant) is``, and
    every comparison with a drive name (``kind == "prescribed"``, ``drive != "free"``) among ``nodes`` (a module's
    nodes, e.g. ``ast.walk(tree)``): the string switches and type checks that the Plant protocol and the drive
    classes replace."""
    for node in nodes:
        if not isinstance(node, ast.Compare):
            continue
        sides = [node.left, *node.comparators]
        strings = {s.value for s in sides if isinstance(s, ast.Constant) and isinstance(s.value, str)}
        plant_attr = any(isinstance(s, ast.Attribute) and s.attr == "plant" for s in sides)
        type_of_plant = any(isinstance(s, ast.Call) and isinstance(s.func, ast.Name) and s.func.id == "type"
                            and s.args and "plant" in ast.unparse(s.args[0]) for s in sides)
        if (plant_attr and strings) or type_of_plant:
            yield "plant", node.lineno, ast.unparse(node)
        if strings & DRIVE_NAMES:
            yield "drive", node.lineno, ast.unparse(node)


def test_plants_and_drives_are_asked_not_switched_on():
    """No ``config.plant == "..."`` and no ``type(plant) is`` outside the two plant registries, and no
    comparison with a drive name outside flexarm.drives and flexarm.parameters: a plant is used through the
    Plant protocol (and its configuration through ``config.plant_settings``), a drive through its class."""
    found = []
    for module, path in modules().items():
        for what, line, text in _switches(nodes_by_type(path).get(ast.Compare, ())):
            if what == "plant" and module in PLANT_REGISTRIES:
                continue
            if what == "drive" and module.startswith(("flexarm.drives", "flexarm.parameters")):
                continue
            found.append(f"{module}:{line}: {text}")
    assert not found, "string switches or type checks on plants or drives:\n" + "\n".join(found)


def test_the_switch_finder_sees_the_switches_it_forbids():
    """The scan above finds what it is meant to (it would pass vacuously otherwise)."""
    source = ("if config.plant == 'two-mass': pass\nif type(plant) is not FlexibleArm: pass\n"
              "if kind == 'prescribed' and m is not None: pass\nx = 'free' if driven else 'driven'\n")
    assert [w for w, _, _ in _switches(ast.walk(ast.parse(source)))] == ["plant", "plant", "drive"]


def test_the_plant_registries_name_the_same_plants():
    """flexarm.plants (name -> class) and the configuration's plant settings (name -> sections, gain rule)
    cover the same plants, each class answering to its name, and ``plant`` accepts exactly those."""
    from flexarm.parameters.config import _TOP_SPECS
    from flexarm.parameters.plant_settings import PLANT_SETTINGS
    from flexarm.plants import PLANTS

    assert list(PLANTS) == list(PLANT_SETTINGS) == list(_TOP_SPECS["plant"].choices)
    assert all(cls.kind == name == PLANT_SETTINGS[name].name for name, cls in PLANTS.items())
    assert "two-mass" in PLANTS and "arm" in PLANTS


if __name__ == "__main__":
    g = graph()
    text = describe(g)
    print(text or "no cycle")
    sys.exit(1 if text else 0)


def test_the_operating_points_refusal_of_r_lives_with_the_operating_points():
    """``check_protrusion`` (an operating point's r outside (0, arm.L2]) is the operating-point module's: its one
    caller, ``holding_state``'s equilibrium, is there; it stood in flexarm.linear.linearize, whose operating
    points (``_operating_point``) are linearized beyond L2, as a run goes there."""
    from flexarm.linear import linearize, operating_point

    assert operating_point.check_protrusion.__module__ == "flexarm.linear.operating_point"
    assert not hasattr(linearize, "check_protrusion")
