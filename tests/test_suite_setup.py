"""How the suite itself runs (tests/conftest.py): its own cache folder, and one process when asked."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_suite_keeps_its_kernels_and_designs_out_of_the_users_cache():
    """Every cache flexarm writes (compiled kernels, generated equations, controller designs) lives under
    flexarm.provenance.cache_root(); during the suite that is pytest's cache folder of the checkout (or a
    temporary folder), never the user's FLEXARM_CACHE or ~/.cache/flexarm."""
    from flexarm.compiled.build import cache_dir as kernels
    from flexarm.design.design_cache import records
    from flexarm.provenance import cache_root as cache_dir

    folder = cache_dir().resolve()
    assert folder != (Path.home() / ".cache" / "flexarm").resolve()
    assert ".pytest_cache" in folder.parts or folder.name.startswith("flexarm-test-cache-"), folder
    assert kernels().resolve().is_relative_to(folder)
    designs = records()
    assert designs is None or designs.dir.resolve().is_relative_to(folder)


def test_the_documented_one_process_run_is_accepted():
    """`-p no:xdist` (the suite in one process) is not an error: the xdist options are not in addopts."""
    done = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:xdist", "--collect-only", "-q",
                           "tests/test_signals.py"], cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=str(ROOT / "src")))
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "test_signals.py" in done.stdout


def test_files_that_share_a_processs_work_are_one_unit_of_the_schedule():
    """With xdist, the files of a tests/conftest.py SHARED_WORK group go to one worker as one unit (their session
    fixtures and parsed trees made once), one after the other in the collection; other files stay units of their
    own, and a ``--dist`` other than loadfile keeps xdist's scheduler."""
    import types

    import pytest

    pytest.importorskip("xdist")
    import conftest

    def config(dist):
        return types.SimpleNamespace(option=types.SimpleNamespace(dist=dist, loadscopereorder=False),
                                     getvalue=lambda name: ["2*popen"])

    assert conftest.pytest_xdist_make_scheduler(config("load"), None) is None
    scheduler = conftest.pytest_xdist_make_scheduler(config("loadfile"), None)
    scope = scheduler._split_scope
    for group, files in conftest.SHARED_WORK.items():
        assert {scope(f"tests/{name}::test_x") for name in files} == {group}
        assert scope(f"tests/{files[0]}::Class::test_y[1]") == group
    assert scope("tests/test_signals.py::test_x") == "tests/test_signals.py"
    assert len({name for files in conftest.SHARED_WORK.values() for name in files}) == sum(
        len(files) for files in conftest.SHARED_WORK.values())  # no file in two groups
    for files in conftest.SHARED_WORK.values():
        assert all((ROOT / "tests" / name).is_file() for name in files)  # a renamed file is not silently ungrouped

    # the collection order: a group's files one after the other, where the first of them was
    items = [types.SimpleNamespace(path=Path(f"tests/{name}")) for name in
             ("test_a.py", "test_layers.py", "test_b.py", "test_kinematics.py", "test_imports_resolve.py",
              "test_c.py", "test_reproduce.py")]
    conftest.pytest_collection_modifyitems(None, None, items)
    assert [item.path.name for item in items] == [
        "test_reproduce.py", "test_a.py", "test_layers.py", "test_imports_resolve.py", "test_b.py",
        "test_kinematics.py", "test_c.py"]


def test_a_given_number_of_workers_schedules_a_file_per_worker_as_the_default_run_does():
    """``-n 2`` (no ``--dist``) schedules as ``pytest`` alone does on two cores: a file per worker in the costliest-first
    order (xdist's own default for ``-n N`` hands out tests in blocks); a ``--dist`` given is kept, a worker process
    and ``-p no:xdist`` are left alone, and no ``-n`` means one worker per core, at most 4."""
    import types

    import conftest

    def config(numprocesses, dist="no", worker=False, xdist=True):
        c = types.SimpleNamespace(option=types.SimpleNamespace(numprocesses=numprocesses, maxprocesses=None, dist=dist,
                                                               loadscopereorder=True),
                                  pluginmanager=types.SimpleNamespace(hasplugin=lambda name: xdist))
        if worker:
            c.workerinput = {}
        return c

    given = config(2)
    conftest.pytest_cmdline_main(given)
    assert (given.option.numprocesses, given.option.dist, given.option.loadscopereorder) == (2, "loadfile", False)
    default = config(None)
    conftest.pytest_cmdline_main(default)
    assert (default.option.numprocesses, default.option.maxprocesses, default.option.dist) == ("auto", 4, "loadfile")
    explicit = config(2, dist="load")
    conftest.pytest_cmdline_main(explicit)
    assert explicit.option.dist == "load" and explicit.option.loadscopereorder
    for untouched in (config(None, worker=True), config(None, xdist=False)):
        conftest.pytest_cmdline_main(untouched)
        assert untouched.option.numprocesses is None and untouched.option.dist == "no"


def test_ci_keeps_only_complete_kernel_artefacts_and_never_replaces_one(tmp_path):
    """.ci/keep_kernels.py (the kernels .ci/run keeps between CI runs): it copies the artefacts the target lacks, the
    records that mark an artefact complete after its data, and skips build locks, temporary files and links; a file
    the target has is left as it is."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("keep_kernels", ROOT / ".ci" / "keep_kernels.py")
    keep = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(keep)
    suite, kept = tmp_path / "suite", tmp_path / "kept"
    (suite / "lanes" / "__pycache__").mkdir(parents=True)
    for name in ("closed_loop_eom_n2_0123456789abcdef.json", "closed_loop_eom_n2_0123456789abcdef.kernel.o",
                 "closed_loop_eom_n2_0123456789abcdef.py", ".closed_loop_eom_n2_0123456789abcdef.lock",
                 ".closed_loop_eom_n0_fedcba9876543210.kernel.o.123.tmp", "lanes/lanes_0123456789abcdef.py",
                 "lanes/__pycache__/lanes_0123456789abcdef.f-1.py311.nbi",
                 "lanes/__pycache__/lanes_0123456789abcdef.f-1.py311.1.nbc",
                 # the kernel every model shares and its part (flexarm.compiled.build.assemble_kernel)
                 "closed_loop_kernel_0123456789abcdef.json", "closed_loop_kernel_0123456789abcdef.kernel.o",
                 "closed_loop_kernel_0123456789abcdef+radau_advance.radau_advance.o"):
        (suite / name).write_text(name)
    (suite / "link.o").symlink_to(suite / "closed_loop_eom_n2_0123456789abcdef.py")
    order = [str(p) for p in keep._files(suite)]
    assert order.index("closed_loop_eom_n2_0123456789abcdef.json") > order.index(
        "closed_loop_eom_n2_0123456789abcdef.kernel.o")
    assert order.index("closed_loop_kernel_0123456789abcdef.json") > order.index(
        "closed_loop_kernel_0123456789abcdef+radau_advance.radau_advance.o")
    assert order.index("lanes/__pycache__/lanes_0123456789abcdef.f-1.py311.nbi") > order.index(
        "lanes/__pycache__/lanes_0123456789abcdef.f-1.py311.1.nbc")
    assert keep.main(["save", str(kept), str(suite)]) == 0
    assert sorted(str(p.relative_to(kept)) for p in kept.rglob("*") if p.is_file()) == sorted(order)
    assert not any(p.name.startswith(".") or p.name == "link.o" for p in kept.rglob("*"))
    (kept / "closed_loop_eom_n2_0123456789abcdef.py").write_text("kept")
    fresh = tmp_path / "fresh"
    assert keep.copy_missing(kept, fresh) == len(order)
    assert keep.copy_missing(kept, fresh) == 0  # nothing missing: nothing copied, nothing replaced
    assert keep.copy_missing(suite, kept) == 0 and (kept / "closed_loop_eom_n2_0123456789abcdef.py").read_text() == "kept"
    assert keep.main(["restore"]) == 2


def test_ci_merges_numbas_index_so_a_kept_overload_is_loaded_not_compiled(tmp_path):
    """A function numba caches (cache=True, as the lanes' modules): the suite on another CPU, or calling it with
    other types, adds an overload to an index the kept folder already has; keep_kernels merges it (numba loads only
    what the index lists), so the next run from the kept folder loads that overload instead of compiling it."""
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("keep_kernels", ROOT / ".ci" / "keep_kernels.py")
    keep = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(keep)
    kept = tmp_path / "kept"

    def run(folder, value):
        """A run of the suite: the lanes folder restored from kept, f(value) called, the folder saved; whether f's
        overload came from numba's cache."""
        lanes = folder / "lanes"
        lanes.mkdir(parents=True)
        keep.main(["restore", str(kept), str(folder)])
        module = lanes / "lanes_0123456789abcdef.py"
        if not module.exists():
            module.write_text("import numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x + 1\n")
        name = "lanes_0123456789abcdef"  # numba's index is named by the module's name: the same in each run
        loader = importlib.util.spec_from_file_location(name, module)
        mod = importlib.util.module_from_spec(loader)
        sys.modules[name] = mod
        try:
            loader.loader.exec_module(mod)
            mod.f(value)
            hits = sum(mod.f.stats.cache_hits.values())
        finally:
            del sys.modules[name]
        keep.main(["save", str(kept), str(folder)])
        return hits

    assert run(tmp_path / "first", 1) == 0  # compiled for int64: kept with its index
    assert run(tmp_path / "second", 1.0) == 0  # compiled for float64: its entry merged into the kept index
    assert run(tmp_path / "third", 1.0) == 1  # loaded from the kept folder, not compiled again
    assert run(tmp_path / "fourth", 1) == 1


def test_the_rewritten_test_code_the_main_process_writes_for_the_workers_is_pytests_own(tmp_path, pytestconfig):
    """conftest.pytest_sessionstart writes each test module's rewritten code once for xdist's workers: what a worker
    reads back is the code pytest compiles from the module itself (asserts rewritten: the failure shows its
    operands), and a stale file (the module changed since) is not read."""
    import marshal

    import pytest
    from _pytest.assertion import rewrite

    import conftest

    state = pytestconfig.stash.get(rewrite.assertstate_key, None)
    if state is None or state.mode != "rewrite":
        pytest.skip("assertion rewriting is off (--assert=plain)")
    module = tmp_path / "test_sample.py"
    module.write_text("def test_sum():\n    a, b = 1, 2\n    assert a + b == 4, 'the sum'\n")
    before = list(conftest._REWRITTEN_FOR_WORKERS)
    try:
        conftest._write_rewritten(pytestconfig, [module], state)
        pyc = rewrite.get_cache_dir(module) / ("test_sample" + rewrite.PYC_TAIL)
        assert conftest._REWRITTEN_FOR_WORKERS[len(before):] == [pyc]
    finally:
        conftest._REWRITTEN_FOR_WORKERS[:] = before
    code = rewrite._read_pyc(module, pyc)
    fresh = marshal.loads(marshal.dumps(rewrite._rewrite_test(module, pytestconfig)[1]))  # as read from a file
    assert code is not None and marshal.dumps(code) == marshal.dumps(fresh)
    namespace = {}
    exec(code, namespace)
    with pytest.raises(AssertionError, match=r"the sum\nassert \(1 \+ 2\) == 4"):
        namespace["test_sum"]()
    module.write_text(module.read_text() + "\n# changed\n")
    assert rewrite._read_pyc(module, pyc) is None


def test_the_package_bytecode_the_main_process_writes_is_what_import_reads(tmp_path):
    """conftest.pytest_sessionstart writes the package's bytecode once where Python writes none: each module's file
    is where import looks (``__pycache__``), import reads it instead of compiling the source (its code is the
    source's), a changed source is compiled again rather than read from the stale file, and a file already there is
    never replaced; what it wrote, and the folders it made, are recorded for the session's end to remove."""
    import importlib.machinery
    import importlib.util
    import marshal

    import pytest

    import conftest

    package = tmp_path / "pkgx"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("VALUE = 1\n")
    (package / "sub" / "__init__.py").write_text("def f():\n    return 2\n")
    (package / "other.py").write_text("X = 3\n")
    theirs = importlib.util.cache_from_source(str(package / "other.py"))
    Path(theirs).parent.mkdir()
    Path(theirs).write_bytes(b"not mine")
    files, folders = list(conftest._PACKAGE_BYTECODE), list(conftest._PACKAGE_BYTECODE_FOLDERS)
    try:
        conftest._write_package_bytecode(package)
        wrote = conftest._PACKAGE_BYTECODE[len(files):]
        made = conftest._PACKAGE_BYTECODE_FOLDERS[len(folders):]
    finally:
        conftest._PACKAGE_BYTECODE[:], conftest._PACKAGE_BYTECODE_FOLDERS[:] = files, folders
    mine = [Path(importlib.util.cache_from_source(str(package / p))) for p in ("__init__.py", "sub/__init__.py")]
    assert wrote == mine and made == [mine[1].parent]
    assert Path(theirs).read_bytes() == b"not mine"

    def loader(source):
        """Python's loader of ``source``, unable to compile: it can only read the bytecode file."""
        found = importlib.machinery.SourceFileLoader("pkgx_sub", str(source))

        def refuse(*args, **kwargs):
            raise AssertionError("compiled the source")

        found.source_to_code = refuse
        return found

    source = package / "sub" / "__init__.py"
    code = loader(source).get_code("pkgx_sub")
    assert marshal.dumps(code) == marshal.dumps(compile(source.read_text(), str(source), "exec"))
    namespace = {}
    exec(code, namespace)
    assert namespace["f"]() == 2
    source.write_text("def f():\n    return 20\n")
    with pytest.raises(AssertionError, match="compiled the source"):
        loader(source).get_code("pkgx_sub")
