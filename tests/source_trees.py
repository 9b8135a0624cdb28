"""The syntax trees of source files, each parsed once per test process: the static tests of the import graph
(tests/test_layers.py, tests/test_imports_resolve.py) and of string switches (tests/test_layers.py) read every
module of the package, whose generated equations make one parse of it 2-4 s of CPU, and one ast.walk of every
node ~1 s more; the import scans walk the statements only (:func:`statements`).

The trees are ~1.2 million objects.  While they are alive every full pass of Python's cyclic garbage collector
walks them: the passes made while they were being built took 4-5 s of CPU in the scans, and every later test on
that worker paid for them too, in its own passes and in the five that pytest makes when the session ends (7.3 s
against 2.8 s on the other worker, in one run of the whole suite).  So the scans run with the collector paused
(:func:`collector_paused`, a module fixture of both files: a syntax tree holds no reference cycle, there is nothing
for it to find) and the trees are dropped when the last test of the group is done (:func:`release`, called by
tests/conftest.py), which frees them at once (reference counting)."""

from __future__ import annotations

import ast
import functools
from collections import defaultdict, deque
from pathlib import Path

import pytest

from flexarm.collector import paused


@functools.cache
def tree(path: Path) -> ast.Module:
    """``path``'s module as an AST (the file is read once; the tests do not change the package's files)."""
    return ast.parse(Path(path).read_text(encoding="utf-8"), filename=str(path))


@functools.cache
def nodes_by_type(path: Path) -> dict[type, list[ast.AST]]:
    """Every node of ``path``'s tree (:func:`tree`), by its AST class, each list in :func:`ast.walk`'s order: the
    scans that look at one kind of node in every module (comparisons in tests/test_layers.py, calls in
    tests/test_plant_interfaces.py) share one walk of each tree (~1.2 million nodes) instead of a walk each."""
    found = defaultdict(list)
    for node in ast.walk(tree(path)):
        found[type(node)].append(node)
    return dict(found)


def release() -> None:
    """Drop the parsed trees and their node lists (the next :func:`tree` parses again)."""
    nodes_by_type.cache_clear()
    tree.cache_clear()


@pytest.fixture(scope="module", autouse=True)
def collector_paused():
    """The cyclic garbage collector paused for a module of scans (imported by each file that scans), resumed after
    if it ran before (flexarm.collector.paused); what the tests made meanwhile is collected at its next pass as
    usual."""
    with paused():
        yield


def statements(node: ast.AST):
    """Every statement in ``node`` (itself included if it is one), in :func:`ast.walk`'s order, without entering
    expressions: a statement (an ``import`` among them) is only ever in the body of a module, a definition or a
    compound statement, never inside an expression, so the import scans see exactly the imports ``ast.walk``
    would, in the same order, while skipping the expression trees: ~63,000 of the package's ~1.2 million nodes
    (most are the generated equations'), 0.16 s of CPU against 1.85 s (tests/test_imports_resolve.py checks that
    the two walks find the same imports)."""
    todo = deque([node])
    while todo:
        node = todo.popleft()
        todo.extend(child for child in ast.iter_child_nodes(node) if not isinstance(child, ast.expr))
        if isinstance(node, ast.stmt):
            yield node
