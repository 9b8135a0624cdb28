"""The syntax trees of source files, each parsed once per test process: the static tests of the import graph
(tests/test_layers.py, tests/test_imports_resolve.py) and of string switches (tests/test_layers.py) read every
module of the package, whose generated equations make one parse of it 2-4 s of CPU."""

from __future__ import annotations

import ast
import functools
from pathlib import Path


@functools.cache
def tree(path: Path) -> ast.Module:
    """``path``'s module as an AST (the file is read once; the tests do not change the package's files)."""
    return ast.parse(Path(path).read_text(encoding="utf-8"), filename=str(path))
