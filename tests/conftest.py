"""Shared helpers for the physics tests, the suite's own cache folder, and one BLAS thread per worker."""

import gc
import os
import sys
import tempfile

# One BLAS/LAPACK thread per process (unless set): the suite already runs a worker per core, and the tests'
# matrices are small (<= 130 rows), where a second thread only spins — scipy.linalg.eigh of the 64-element FEM
# beam takes 1.5 ms of CPU on one thread and 35 ms on two (two shared cores); test_validation_command.py 25.8 ->
# 14.9 s CPU, test_reproduce/design/lqr_lqg/stability/validation_docs 66 -> 59 s, measured one after the other.
# Set before NumPy is imported (OpenBLAS reads it once); xdist's workers and every subprocess of a test inherit
# it.  The answers do not change (the kernel fingerprint's exact record holds with either).
for _variable in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

# Ctrl-C as a user's terminal delivers it.  A shell starts a background job (`pytest ... &`, nohup, some CI runners)
# with SIGINT ignored, which every process it starts inherits across exec: the Ctrl-C tests (exit 130, "interrupted")
# would then fail and their interrupted commands run to the end instead (a full reproduce, ~50 s of CPU, measured
# on the shared machine).  Python's own handler here makes the workers and the commands the tests start begin with
# the default disposition again, as in a terminal.
import signal  # noqa: E402

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from flexarm.collector import paused  # noqa: E402
from flexarm.parameters import config_from_dict  # noqa: E402


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """With pytest-xdist loaded and no ``-n`` given: one worker per usable core, at most 4 (``-n auto
    --maxprocesses=4``); with or without ``-n``, unless a ``--dist`` is given, a test file per worker
    (``--dist=loadfile``), so that a file's module-scoped fixtures (the reproduce study, built kernels) are made once
    and ``-n 2`` schedules as the README's command does on two cores (xdist's own default for ``-n N`` is
    ``--dist=load``: tests handed out in contiguous blocks, which put the first 13 of the costliest files below on
    one worker one after the other, ~45 s of wall time before the other worker ran out, in two runs of the whole
    suite).  Set here rather than in ``addopts``, which would make ``-p no:xdist`` an error (unknown option);
    ``-p no:xdist`` or ``-n 0`` runs the suite in one process.  (Runs before xdist's own hook, which turns ``auto``
    into a number of workers and ``--dist`` back to ``no`` for ``-n 0``; not in a worker, which xdist starts with
    ``numprocesses = None`` and must not distribute again.)"""
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return
    if config.option.numprocesses is None:
        config.option.numprocesses = "auto"
        config.option.maxprocesses = config.option.maxprocesses or 4
    if config.option.dist == "no":
        config.option.dist = "loadfile"
        # files in the order pytest_collection_modifyitems gives them (the costliest first), not xdist's default
        # of the files with the most tests first, which handed out the few-test, costly files (identification,
        # FMU, derivations) last: one worker ran them for minutes while the other had nothing left to do
        config.option.loadscopereorder = False


#: The suite's costliest files, run first, so that the cheap ones fill both workers at the end instead of one long
#: file running alone (their tests' time in one cold run of the whole suite, setup and the kernels they build
#: included, on the shared 2-core machine: test_reproduce.py 14 % of the suite's CPU, the next three 5-9 % each).
#: In the cold suite (load 4-10) the two workers then finished 18 s apart and were idle ~2 % of the wall time,
#: against ~3.5 % with xdist's default order (load 11-13).  Any order is correct (the files are independent);
#: this one only balances the workers.  The other files follow in collection order.  The first two start together,
#: one per worker, and build different kernels side by side: the reproduce study those of the report's lean loops
#: (n = 0, 2, the two-mass model), the force-element tests the every-feature case-1 (their first tests: the study
#: reaches its case-1 run after its own three builds) and n = 2, 3 kernels the study needs later.  (With the fresh
#: derivations second instead, which build none, the force-element tests waited for the study to build those
#: kernels one after the other: 130 s and 163 s of wall time with 0.1 and 20 s of CPU in their first tests, in one
#: cold run of the whole suite at load 5-7.)
COSTLIEST_FIRST = (
    "test_reproduce.py", "test_compiled_force_elements.py", "test_generated_code.py", "test_fuzz_cli.py",
    "test_compiled_paths.py", "test_identification_base_arm.py", "test_fmu_export.py", "test_simulator_events.py",
    "test_case1_derivation.py", "test_energy_conservation.py", "test_validation_convergence.py", "test_plan.py",
    "test_run_folders.py", "test_compiled_stops.py", "test_compiled_radau.py",
    # files of 5-9 s of CPU that come late in collection order: the last file a worker ran in a whole warm run
    # (load 5-20) was test_validation_command (8.5 s of CPU), which ended 3.6 s after the other worker's last
    "test_validation_command.py", "test_file_safety.py", "test_sweep_dask.py", "test_step_size_docs.py",
    "test_stop_criteria.py",
)


#: Files that share work their process does once (a session fixture, a per-process cache) and so run on one worker,
#: as one unit of xdist's schedule, instead of each worker doing that work again: the import-graph tests parse every
#: module of the package (tests/source_trees.py: 7 s of CPU in each file's first test when they ran on two
#: workers), and so do the plug-in interface scans (test_plant_interfaces.py: its two scans parsed and walked every
#: module again, each), and the figure, data and viewer tests read the same short runs (the short_runs and viewer_runs session
#: fixtures below: four arm runs and a case-1 reference-path run).  Group name -> files.
SHARED_WORK = {
    "source trees": ("test_layers.py", "test_imports_resolve.py", "test_plant_interfaces.py"),
    "short runs": ("test_kinematics.py", "test_labelled_data.py", "test_figure_labels.py", "test_run_figure_pixels.py",
                   "test_animation.py", "test_viewer_browser.py"),
}
_GROUP_OF = {name: group for group, names in SHARED_WORK.items() for name in names}


def pytest_collection_modifyitems(session, config, items):
    """The costliest files first (:data:`COSTLIEST_FIRST`), each file's tests in their own order, and the files of a
    :data:`SHARED_WORK` group one after the other, where its first file was."""
    rank = {name: i for i, name in enumerate(COSTLIEST_FIRST)}
    order = {id(item): i for i, item in enumerate(items)}
    first_of_group = {}
    for i, item in enumerate(items):
        first_of_group.setdefault(_GROUP_OF.get(item.path.name), i)

    def key(item):
        group = _GROUP_OF.get(item.path.name)
        where = first_of_group[group] if group else order[id(item)]
        return rank.get(item.path.name, len(rank)), where, order[id(item)]

    items.sort(key=key)


def pytest_runtest_teardown(item, nextitem):
    """After the last test of the source-tree group in this process: its parsed trees dropped (tests/source_trees.py:
    ~1.2 million objects that every later pass of the garbage collector would walk)."""
    group = _GROUP_OF.get(item.path.name)
    if group == "source trees" and (nextitem is None or _GROUP_OF.get(nextitem.path.name) != group):
        trees = sys.modules.get("source_trees")
        if trees is not None:
            trees.release()


@pytest.hookimpl(hookwrapper=True)
def pytest_collection(session):
    """Collection (every test module imported: NumPy, SciPy, SymPy, numba, Matplotlib, Dask, the package...) with
    Python's cyclic garbage collector paused, then one pass of it and what is left frozen (``gc.freeze``): the
    modules, classes, functions and test items live as long as the process, and every later full pass walked them
    again (~0.12 s each, ~40 passes per worker in a run of the whole suite, pytest's five at the session's end
    among them).  ``flexarm`` does the same for its own imports (flexarm.collector, cli.py).  Nothing a test makes
    is frozen: the tests' garbage is collected as before, by passes ten times rarer than Python's default (a pass
    of the youngest generation after 7000 new objects instead of 700: the tests' objects mostly die by reference
    counting before that, and the rarer young passes make rarer full ones).  On test_compiled_paths,
    test_energy_conservation, test_simulator_events, test_parameters and test_reproduce in one process (-n 0) the
    collector's CPU was 4.2 s with Python's defaults, 3.0 s frozen, 2.1 s frozen with the threshold 7000.  The
    whole suite (the README's command, two workers, warm kernel caches), with this, the source trees' pause
    (tests/source_trees.py) and test_fuzz_cli's 5 s wall-time limit, in two interleaved pairs on the shared
    machine (load 0.7-2.2): 364 -> 321 and 411 -> 360 s of CPU, 4:06 -> 2:56 and 3:42 -> 3:16 of wall time."""
    with paused():
        yield
    if gc.isenabled():  # (it ran before collection)
        gc.collect()  # collection's own cyclic garbage freed (and finalized) now, not frozen
        gc.freeze()
        gc.set_threshold(7000, *gc.get_threshold()[1:])


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """xdist's file-per-worker schedule (``--dist loadfile``, the default of :func:`pytest_cmdline_main`) with the
    files of each :data:`SHARED_WORK` group as one unit; any other ``--dist`` keeps xdist's own scheduler."""
    if config.option.dist != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class SharedWorkScheduling(LoadFileScheduling):
        def _split_scope(self, nodeid):
            scope = super()._split_scope(nodeid)
            return _GROUP_OF.get(scope.rsplit("/", 1)[-1], scope)

    return SharedWorkScheduling(config, log)


#: The test modules (conftest.py first) whose rewritten code the main process writes for xdist's workers
#: (:func:`pytest_sessionstart`); each is removed at the end if this process wrote it where Python was told to write
#: no bytecode.
_REWRITTEN_FOR_WORKERS = []


def _test_modules(config):
    """This folder's files that pytest rewrites and the run's arguments name (the folder or a file of it)."""
    import fnmatch
    from pathlib import Path

    here = Path(__file__).parent  # as pytest imports this folder's modules (the code's file names are theirs)
    patterns = config.getini("python_files")
    files = sorted(p for p in here.glob("*.py") if any(fnmatch.fnmatch(p.name, pat) for pat in patterns))
    named = set()
    for arg in config.args:
        path = Path(str(arg).split("::")[0]).resolve()
        if path.is_dir() and (path == here.resolve() or path in here.resolve().parents):
            named.update(files)
        else:
            named.update(p for p in files if p.resolve() == path)
    return ([here / "conftest.py"] if named else []) + [p for p in files if p in named]


def _write_rewritten(config, files, state):
    """pytest's rewritten code of each of ``files`` (its asserts rewritten, compiled) written where a worker's import
    finds it (``__pycache__/<name>.<pytest tag>.pyc``, atomically: pytest's own reader and writer), unless a valid
    one is there."""
    from _pytest.assertion import rewrite

    for fn in files:
        cache = rewrite.get_cache_dir(fn)
        pyc = cache / (fn.name[:-3] + rewrite.PYC_TAIL)
        if rewrite._read_pyc(fn, pyc) is not None or not rewrite.try_makedirs(cache):
            continue
        stat, code = rewrite._rewrite_test(fn, config)
        if rewrite._write_pyc(state, code, stat, pyc):
            _REWRITTEN_FOR_WORKERS.append(pyc)


#: The package's bytecode files the main process wrote (:func:`_write_package_bytecode`) and the ``__pycache__``
#: folders it made for them, removed at the end (:func:`pytest_sessionfinish`).
_PACKAGE_BYTECODE = []
_PACKAGE_BYTECODE_FOLDERS = []


def _write_package_bytecode(package) -> None:
    """The bytecode of every module under ``package`` (a folder) written where Python's import looks for it
    (``importlib.util.cache_from_source``: ``__pycache__/<name>.<tag>.pyc``), by ``py_compile`` (atomically, a
    timestamp pyc: import checks it against the source's mtime and size, as any pyc, and compiles the source when
    it does not match), where no file of that name is (none is ever replaced).  Each written file and each
    ``__pycache__`` folder made for one is recorded, for :func:`pytest_sessionfinish` to remove."""
    import importlib.util
    import py_compile
    from pathlib import Path

    for source in sorted(Path(package).rglob("*.py")):
        pyc = Path(importlib.util.cache_from_source(str(source)))
        if pyc.exists():
            continue
        made = not pyc.parent.exists()
        try:
            py_compile.compile(str(source), cfile=str(pyc), doraise=True,
                               invalidation_mode=py_compile.PycInvalidationMode.TIMESTAMP)
        except (py_compile.PyCompileError, OSError):  # pragma: no cover - the importers compile it themselves
            continue
        if made:
            _PACKAGE_BYTECODE_FOLDERS.append(pyc.parent)
        _PACKAGE_BYTECODE.append(pyc)


def pytest_sessionstart(session):
    """With xdist's workers, each imports every test module to collect it, and pytest rewrites each module's asserts
    as it imports it (~8 s of CPU for the suite's ~140 modules, half of a worker's collection) unless it finds the
    rewritten code cached; where Python writes no bytecode (PYTHONDONTWRITEBYTECODE, a fresh clone's first run)
    every worker rewrites every module.  This process (xdist's controller, idle until the workers report) writes
    the rewritten code once instead, in a thread, from the last module to the first, while the workers start and
    collect from the first: a worker rewrites only the modules it reaches first.  The code is pytest's own
    (its private rewrite functions; any failure leaves the workers to rewrite as before) and is read by pytest's
    own check (source size and mtime), so a worker runs what it would have compiled itself.

    Where Python writes no bytecode, every process of the run compiled flexarm's own modules from their source
    too (~1.1 s of CPU for the whole package; each xdist worker, each ``python -m flexarm`` a test starts, each
    sweep, Dask or identification worker process, for the modules it imports): this process (with or without
    xdist) then writes the package's bytecode once, first (while the workers start), in the same thread
    (:func:`_write_package_bytecode`), and every later process reads it.  test_interrupts, test_sweep,
    test_file_safety and test_sweep_dask in one process (-n 0), with the package's bytecode written beforehand
    and without: 34.3 -> 30.1 and 32.4 -> 28.6 s of CPU."""
    config = session.config
    if hasattr(config, "workerinput") or getattr(config.option, "collectonly", False):
        return
    import threading

    files, state = [], None
    if getattr(config.option, "numprocesses", None) and getattr(config.option, "dist", "no") != "no":
        try:
            from _pytest.assertion.rewrite import assertstate_key

            state = config.stash[assertstate_key]
            files = _test_modules(config) if state.mode == "rewrite" else []
        except Exception:  # pragma: no cover - another pytest: the workers rewrite as before
            files = []
    files = files[:1] + files[:0:-1]  # conftest.py (imported before collection), then the last module first
    package = sys.dont_write_bytecode and sys.modules.get("flexarm")  # (conftest imports it)
    if not files and not package:
        return

    def write():
        if package:
            from pathlib import Path

            _write_package_bytecode(Path(package.__file__).parent)
        try:
            if files:
                _write_rewritten(config, files, state)
        except Exception:  # pragma: no cover - another pytest: the workers rewrite what is not written
            pass

    thread = threading.Thread(target=write, name="write the test modules' and the package's bytecode", daemon=True)
    thread.start()
    config.stash[_REWRITER] = thread


_REWRITER = pytest.StashKey()


def pytest_sessionfinish(session):
    """The rewritten code and the package's bytecode :func:`pytest_sessionstart` wrote are removed where Python was
    told to write no bytecode (pytest and Python would have written none), with the rewritten code's
    ``__pycache__`` folder if it is left empty and the package's ``__pycache__`` folders this process made."""
    thread = session.config.stash.get(_REWRITER, None)
    if thread is None:
        return
    thread.join()
    if not sys.dont_write_bytecode:
        return
    for pyc in _REWRITTEN_FOR_WORKERS + _PACKAGE_BYTECODE:
        try:
            pyc.unlink()
        except OSError:
            pass
    for folder in {pyc.parent for pyc in _REWRITTEN_FOR_WORKERS} | set(_PACKAGE_BYTECODE_FOLDERS):
        try:
            folder.rmdir()
        except OSError:  # not empty: another process's bytecode
            pass


def pytest_configure(config):
    """The suite keeps its compiled kernels and controller designs in a cache of its own, never in the user's
    (``FLEXARM_CACHE`` or ``~/.cache/flexarm``): in pytest's cache folder (``.pytest_cache/d/flexarm`` of the
    checkout, ignored by git), kept between runs because building the kernels takes ~80 s of CPU (n = 0…4,
    case 1 and their parts) and would otherwise be paid by every run.  ``pytest --cache-clear`` empties it;
    without the cache plugin (``-p no:cacheprovider``) a temporary folder is used, built afresh.  Set here, in
    the main process, before any test runs, it is inherited by xdist's workers and by every subprocess the
    tests start; tests that prove cold builds set a folder of their own."""
    cache = getattr(config, "cache", None)
    folder = cache.mkdir("flexarm") if cache is not None else tempfile.mkdtemp(prefix="flexarm-test-cache-")
    os.environ["FLEXARM_CACHE"] = str(folder)


# One kernel variant of the models only the tests' own process runs: its closed loops of the n = 3, 4 and
# case-1 equations get the kernel with every feature group (flexarm.compiled.build.FEATURES) even where the
# library would choose the lean one (the report's loops, a user's run).  The lean kernel leaves out only code
# those loops never execute, so both give the same bits (tests/test_compiled_features.py proves it on the base
# run); the suite builds the full kernels of these models for its force-element and identification tests
# anyway, and their lean builds (the reproduce study's n = 3 and case-1 runs, the convergence study's n = 4)
# took 36.5 s of CPU of the 178.5 s of kernel builds in one cold run of the whole suite (their records).  n = 0,
# 1, 2 and the two-mass model keep the library's choice: processes the tests start (`flexarm run rigid`, `flexarm
# run base`, test_fuzz_cli's worker, test_sweep's n = 1 sweep workers) run lean loops of those models, so their
# lean kernels are built in any case, and are built here first, outside those processes' time limits, as before
# (with n = 1 forced too, a sweep worker built the lean n = 1 kernel itself).
def _one_variant(equations) -> bool:
    """Whether the suite's process runs the every-feature kernel of ``equations`` for every loop."""
    return getattr(equations, "CASE", 2) == 1 or getattr(equations, "N_MODES", None) in (3, 4)


@pytest.fixture(scope="session", autouse=True)
def _one_kernel_variant():
    try:
        from flexarm.compiled import build, loop
    except ImportError:  # pragma: no cover - numba is part of the test extra
        yield
        return
    library_choice = loop.CompiledLoop._features

    def features(self, event_codes=()):
        if _one_variant(self.plant.kernel_equations):
            return build.ALL_FEATURES
        return library_choice(self, event_codes)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(loop.CompiledLoop, "_features", features)
        yield


#: The variables this file sets for the suite's processes (its cache folder, one BLAS thread): a test that starts a
#: command in a minimal environment of its own (a user's PATH and HOME only) passes these on
#: (:func:`minimal_environment`), so that the command neither builds kernels into the user's cache nor spins a
#: second BLAS thread.
SUITE_VARIABLES = ("FLEXARM_CACHE", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def minimal_environment(**variables) -> dict:
    """``variables`` and the suite's own (:data:`SUITE_VARIABLES`), nothing else of this process's environment."""
    return {**{name: os.environ[name] for name in SUITE_VARIABLES if name in os.environ}, **variables}


def locked(value):
    """An axis clamped at ``value`` (prescribed constant)."""
    return {"drive": "prescribed", "motion": {"profile": "constant", "value": value}}


@pytest.fixture
def make_config():
    def _make(**sections):
        return config_from_dict(sections)

    return _make


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# Short runs written as `flexarm run` writes them, shared by the kinematics, labelled-data, animation and
# viewer tests (0.5 s; the arm's first bending period is ~25 ms at r = 2 m, so 5 ms samples resolve it).
SHORT_RUN = ["solver.t_end=0.5", "solver.output_step=0.005"]


@pytest.fixture(scope="session")
def short_runs(tmp_path_factory):
    """Folders of short runs: ``base``, ``fast``, ``rigid`` (the arm) and ``two-mass``, as ``flexarm run`` writes them
    (CSV only, no figures)."""
    from flexarm.reporting.summary import write_run_outputs
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    root = tmp_path_factory.mktemp("short_runs")
    folders = {}
    for name in ("base", "fast", "rigid", "two-mass"):
        config = load_scenario(name, SHORT_RUN)
        write_run_outputs(run(config), config, root / name, figures=False)
        folders[name] = root / name
    return folders


# A short case-1 run (both beams flexible) on the reference path: the compiled case-1 kernel costs ~25 s of CPU
# to build the first time (and another worker may be building it), and the viewers need only samples of a real
# run (tip columns from the model).  30 ms at 2 ms samples, loose tolerances (~4 s CPU): the step's first bending
# swing of both beams.
CASE1_RUN = ["solver.t_end=0.03", "solver.output_step=0.002", "solver.backend=reference", "solver.rtol=1e-5",
             "solver.atol=1e-8"]
# A case-2 run whose reference moves (trapezoid profile): the viewers draw the moving reference tip.
MOVING_REFERENCE_RUN = ["solver.t_end=0.5", "solver.output_step=0.005", "reference.profile=trapezoid"]


@pytest.fixture(scope="session")
def viewer_runs(tmp_path_factory):
    """Folders of ``case1`` (base-case1, :data:`CASE1_RUN`) and ``trapezoid`` (base, :data:`MOVING_REFERENCE_RUN`)
    as ``flexarm run`` writes them (CSV only, no figures), for the viewer and animation tests."""
    from flexarm.reporting.summary import write_run_outputs
    from flexarm.runner import run
    from flexarm.scenarios import load_scenario

    root = tmp_path_factory.mktemp("viewer_runs")
    folders = {}
    for label, name, overrides in (("case1", "base-case1", CASE1_RUN), ("trapezoid", "base", MOVING_REFERENCE_RUN)):
        config = load_scenario(name, overrides)
        write_run_outputs(run(config), config, root / label, figures=False)
        folders[label] = root / label
    return folders


#: The resolution of flexarm's PNG figures in the files that check what their figures are (the files written, the
#: captions, the report's embedded images, what a Ctrl-C leaves), never their pixels or their size in bytes
#: (:func:`coarse_figures`): a third of flexarm.presentation.figures.PNG_DPI (110).
COARSE_DPI = 40


@pytest.fixture(scope="module")
def coarse_figures():
    """flexarm's figures drawn and written at :data:`COARSE_DPI` for the module (``pytestmark =
    pytest.mark.usefixtures("coarse_figures")``, before its module fixtures): the same figures (their size in inches,
    text and layout), fewer pixels to draw and encode.  ``flexarm analyze frequencies --count 2`` in one process:
    0.66-0.76 -> 0.45-0.53 s of CPU (110 -> 30 dpi); a short base run with its figures 0.36-0.43 -> 0.34 s."""
    from flexarm.presentation import figures

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(figures, "PNG_DPI", COARSE_DPI)
        yield
