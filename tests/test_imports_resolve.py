"""Every import of a flexarm module names a module that exists.

import-linter (``lint-imports``, the layers contract) checks the direction of the imports it can resolve and
passes silently over an import of a module that does not exist: a renamed or moved module whose old name is still
imported inside a function (where the import runs only when that function is called) would break a user's run,
not CI. This test reads every module's AST, imports inside functions and under ``if TYPE_CHECKING`` included, and
asks that ``import flexarm.X`` and ``from flexarm.X import Y`` (absolute or relative) name a module of the
package, and that ``from flexarm.X import Y`` finds Y as a module or as a name the module X binds at its top level (read from its source, nothing imported).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

from source_trees import collector_paused, statements, tree  # noqa: F401 (a module fixture)

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "flexarm"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _tree(path: Path) -> ast.Module:
    """Each module's AST, parsed once per process (the generated equations are megabytes of source), shared with
    tests/test_layers.py."""
    return tree(path)


def _imports(module: str, path: Path):
    """(line, imported module, names imported from it or None) for every flexarm import in ``module``."""
    tree = _tree(path)
    is_package = path.name == "__init__.py"
    for node in statements(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    yield node.lineno, alias.name, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == PACKAGE:
                yield node.lineno, target, [a.name for a in node.names]


@functools.lru_cache(maxsize=None)
def _defined_names(path: Path) -> set[str] | None:
    """Names bound at a module's top level (definitions, assignments, imports, ``if``/``try`` bodies included);
    None when the module can define names the AST does not show (a star import or a module ``__getattr__``)."""
    names: set[str] = set()
    body = list(_tree(path).body)
    while body:
        node = body.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            if node.name == "__getattr__":
                return None
            names.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                if alias.name == "*":
                    return None
                names.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
        elif isinstance(node, (ast.If, ast.Try, ast.With, ast.For)):
            body.extend(node.body)
            body.extend(getattr(node, "orelse", []))
            body.extend(getattr(node, "finalbody", []))
            for handler in getattr(node, "handlers", []):
                body.extend(handler.body)
    return names


def test_the_scan_sees_the_imports():
    """The scan is not empty: the package imports itself hundreds of times (a broken scan would pass anything)."""
    known = _modules()
    count = sum(1 for m, p in known.items() for _ in _imports(m, p))
    assert count > 300, count


def test_the_statement_walk_finds_every_import_the_full_walk_finds():
    """The scans walk statements only (source_trees.statements): imports in every place a statement can be (a
    function in a class, decorated, async, try/except/else/finally, with, match, loops and their else, a conditional
    under TYPE_CHECKING) are found, the same nodes in the same order as ast.walk.  (Not compared on the whole
    package: one ast.walk of it is the ~2 s of CPU the statement walk saves.)"""
    source = (
        "import a\nif TYPE_CHECKING:\n    from b import c\nclass K:\n    import d\n    def f(self, x=lambda: 1):\n"
        "        @deco\n        def g():\n            from .e import h\n        async def k():\n"
        "            async with m:\n                import n\n            async for _ in o:\n                import p\n"
        "try:\n    import q\nexcept E:\n    import r\nelse:\n    import s\nfinally:\n    import t\n"
        "with u:\n    for _ in v:\n        while w:\n            import x\n        else:\n            import y\n"
        "match z:\n    case [1, *_]:\n        import aa\n    case _:\n        from . import bb\n"
    )

    def found(walk, tree):
        return [ast.dump(n) for n in walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]

    synthetic = ast.parse(source)
    assert len(found(ast.walk, synthetic)) == 14
    assert found(statements, synthetic) == found(ast.walk, synthetic)


def test_every_imported_flexarm_module_exists():
    known = _modules()
    missing = []
    for module, path in known.items():
        for line, target, names in _imports(module, path):
            if target not in known:
                missing.append(f"{path.relative_to(SRC)}:{line}: {target} is not a module of the package")
                continue
            for name in names or ():
                if name == "*" or f"{target}.{name}" in known:
                    continue
                defined = _defined_names(known[target])
                if defined is not None and name not in defined:
                    missing.append(f"{path.relative_to(SRC)}:{line}: {target} has no {name}")
    assert not missing, "\n".join(missing)
