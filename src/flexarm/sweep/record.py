"""The resumable record of a sweep: what ran, with which configuration fingerprint, and what it gave.

The record is the source of truth of a results folder; the tables and the dataset are rebuilt from it.

``DIR/records.jsonl``
    One JSON line per finished run (completed or failed), appended by the coordinating process as each
    result arrives, whatever engine computed it: ``run_id`` (the fingerprint of the resolved
    configuration, :func:`flexarm.sweep.spec.run_id`), ``status``, ``error``/``error_kind``, the metrics, the
    metric settings, the model fingerprint (:func:`flexarm.provenance.model_fingerprint`: a digest
    of the code that computes a run), the flexarm version, the worker (pid, host, engine) and the run's wall
    time.  Each line goes to the file in one ``write`` on a descriptor opened with ``O_APPEND``: a process
    killed at any instant (SIGKILL included) leaves only whole lines, since written data are in the
    kernel's page cache; the file is also fsynced every :data:`FSYNC_INTERVAL` s and at the end, so that a
    machine crash loses at most that much.  A torn last line (power loss) is skipped on reading and its run
    recomputed.  A run recorded twice (``--retry-failed``) counts by its last line.

    With ``save_timeseries``, a run's folder ``DIR/runs/<run_id>/`` is announced before its first file is
    written: a line ``{"flexarm_sweep_saving": 1, "saving": <run_id>, "folder": "runs/<run_id>", "files":
    ["run.json", "timeseries.csv"], ...}``, written and fsynced before the folder is touched (it has no
    ``run_id`` key, so readers of finished runs, an earlier flexarm's too, skip it).  It is the proof that the
    folder's files are this folder's sweep's own: a sweep killed in the middle of a save (after the samples,
    before run.json; inside an atomic write, whose temporary stays) leaves a folder that the next sweep redoes
    (:meth:`RunStore.begin_save`), removing only the announced files and their atomic-write temporaries; a
    folder that holds anything else, or a link, is refused (:meth:`RunStore.check_run_folder`).
``DIR/sweep.json``
    The plan (the spec, every point with its run id and overrides, or its configuration for
    :func:`flexarm.sweep.run_configs`), versions, and the state (below).
``DIR/.lock``
    Held (``flock``) by the process writing the folder: a second sweep into the same folder is refused
    instead of interleaving two record streams.  The kernel releases it when the process dies.  It holds the
    writer's pid and host, and the files it writes in the folder (:data:`FOLDER_FILES`): the next writer
    removes the atomic-write temporaries of those that a killed writer left (``.sweep.json.<random>.tmp``).

**Reuse.**  A recorded run is reused when its record version, run id, metric settings and model
fingerprint match (a failed run too: a deterministic failure is a result; ``retry_failed`` recomputes it;
a run without its time series is recomputed when ``save_timeseries`` is asked for).

**State.**  sweep.json's ``state`` is written so that it never contradicts the table beside it, whenever
the process is killed: ``"running"`` at the start (with the writer's pid and host: a "running" whose
process is gone is reported by :func:`sweep_state` as interrupted); ``"interrupted"`` just *before* the
tables are written at the end; ``"finished"`` only *after* metrics.csv, metrics.json and sweep.nc are in
place, when every run is recorded.  So a SIGKILL between the table writes leaves "interrupted" (re-run:
nothing is computed, the tables are rewritten), never "running" beside a complete table, and "finished"
always means the tables hold every point.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from functools import lru_cache
from pathlib import Path

from ..version import __version__
from ..errors import ParameterError
from ..fileio import atomic_temporary_of, atomic_write_text
from ..interrupts import deferred
from ..input_files import read_lines, read_text
from ..json_values import jsonable
from ..provenance import package_versions
from ..results import TIMESERIES_FILES, check_save_folder
from .spec import SweepError

#: The samples file of a sweep's saved run (CSV: no extra needed).
TIMESERIES_FILE = TIMESERIES_FILES["csv"]
#: The files a sweep saves in a run's folder (--save-timeseries), as flexarm run writes them.
SAVED_FILES = ("run.json", TIMESERIES_FILE)
#: The files a sweep writes, each atomically (a temporary ``.<name>.<random>.tmp`` renamed over it), in its results
#: folder itself: this module, :mod:`.tables`, :mod:`.dataset`, :mod:`.summary`.  The folder's lock file records
#: them (after ``writes: ``), so that the next sweep removes the temporaries a killed one left of these, and no
#: other file.
FOLDER_FILES = ("sweep.json", "metrics.csv", "metrics.json", "sweep.nc", "summary.csv", "summary.json",
                "distributions.png")
_LOCK_WRITES = "writes: "
_LOCK_MAX_BYTES = 4096

__all__ = [
    "FSYNC_INTERVAL",
    "JOURNAL",
    "RECORD_VERSION",
    "RunStore",
    "model_fingerprint",
    "read_records",
    "sweep_state",
    "write_sweep_json",
]

RECORD_VERSION = 2
JOURNAL = "records.jsonl"
#: Largest journal read back, bytes. A record is ~1.7 kB of JSON (more with warnings; a retried run appends
#: another), so 10^6 runs (MAX_POINTS) make a journal of a few GB; it is read line by line, so what is held is the
#: records (~2.5 kB each, shared parts once), not the file.  (2 GiB, before, held 10^6 runs of 1.7 kB only just.)
MAX_JOURNAL_BYTES = 64 << 30
#: Most bytes of one journal line read (a record is a few kB): a longer line, e.g. the tail of NUL bytes a crash
#: can leave, is cut there and skipped as a torn line, not read whole into memory.
MAX_RECORD_BYTES = 16 << 20
MAX_SWEEP_JSON_BYTES = 512 << 20
#: Seconds between fsyncs of the journal while a sweep runs (a kill loses nothing; a machine crash this much).
FSYNC_INTERVAL = 2.0


_PRIVATE_FDS: set = set()  # descriptors a forked worker must close (the lock and the journal)


def close_private_descriptors() -> None:
    """Close, in a forked worker, the descriptors of the folder lock and the journal it inherited: a worker
    holding the lock's descriptor would keep the folder locked after its coordinator died."""
    for fd in list(_PRIVATE_FDS):
        try:
            os.close(fd)
        except OSError:
            pass
    _PRIVATE_FDS.clear()


def model_fingerprint() -> str:
    """Digest of the code that computes a run (records of other code are recomputed, never mixed in)."""
    from ..provenance import model_fingerprint as fingerprint

    return fingerprint()


#: The key of a journal line that announces a run folder's save (module docstring); its value, 1, is the line's
#: format.
SAVING = "flexarm_sweep_saving"
#: The folder of the runs' folders (``save_timeseries``), inside the results folder.
RUNS = "runs"


#: The parts of a record that repeat from record to record (the same in every run of a sweep): each distinct
#: value of these is kept once in the coordinating process, every record holding the same object.
SHARED_PARTS = ("metric_settings", "model", "flexarm", "worker")
#: Longest string value of a record that is interned (status, error kind, "inf"/"nan", host, engine, run id:
#: repeated words, not the messages).
_INTERNED_VALUE_CHARS = 16


def _compact(obj):
    """:func:`flexarm.json_values.jsonable` of a record's part, its keys (and short string values) interned
    (:func:`_interned`).

    A record's dicts then share their key strings with every other record's (~45 metric names, each a new
    string per record otherwise: a worker's record arrives pickled).
    """
    obj = jsonable(obj)
    if type(obj) is dict:
        return _interned(obj)
    if type(obj) is str and len(obj) <= _INTERNED_VALUE_CHARS:
        return sys.intern(obj)
    return obj


def _interned(obj: dict) -> dict:
    """A copy of plain-JSON dict ``obj`` (a journal line's ``json.loads``, or :func:`_compact`'s jsonable) with its
    keys, and its string values of at most :data:`_INTERNED_VALUE_CHARS`, interned (in nested dicts and in lists
    too): the same strings, one object each (``json.loads`` and a pickled record make each key a new string)."""
    out = {}
    for key, value in obj.items():
        kind = type(value)
        if kind is dict:
            value = _interned(value)
        elif kind is str:
            if len(value) <= _INTERNED_VALUE_CHARS:
                value = sys.intern(value)
        elif kind is list and value:
            value = [_interned(v) if type(v) is dict else
                     sys.intern(v) if type(v) is str and len(v) <= _INTERNED_VALUE_CHARS else v for v in value]
        out[sys.intern(key)] = value
    return out


class _SharedParts:
    """The one copy of each distinct value of a record's repeated parts (:data:`SHARED_PARTS`).

    Values are the same when their JSON texts are (so 1, 1.0 and true stay apart, and key order counts): a
    record holding the shared object writes exactly the bytes its own copy would.
    """

    def __init__(self):
        self._known: dict = {}

    def shared(self, value):
        """The kept object equal (as JSON) to ``value``; ``value`` itself, kept, when it is the first such."""
        kind = type(value)
        if kind is str:  # (a string's JSON text is the same when the string is: no dumps)
            return self._known.setdefault((str, value), value)
        if kind is not dict and kind is not list:
            return value
        try:
            key = json.dumps(value, allow_nan=False, separators=(",", ":"))
        except (TypeError, ValueError):  # not plain JSON: left as it is
            return value
        return self._known.setdefault((dict, key), value)

    def share(self, record: dict) -> dict:
        """``record`` with its repeated parts replaced, in place, by the kept objects."""
        for name in SHARED_PARTS:
            if name in record:
                record[name] = self.shared(record[name])
        return record


def _parse_journal(lines, parts: _SharedParts | None = None) -> tuple[dict, dict]:
    """(run_id -> its last record, run_id -> the files its last save announcement names) of a journal's
    ``lines`` (bytes each, as :func:`flexarm.input_files.read_lines` gives them).

    The records' keys are interned and their repeated parts shared (``parts``, a new one by default).
    """
    parts = parts if parts is not None else _SharedParts()
    records: dict = {}
    saving: dict = {}
    for line in lines:
        try:
            rec = json.loads(line)
        except ValueError:  # a torn last line (machine crash mid-write): that run is recomputed
            continue
        if not isinstance(rec, dict):
            continue
        if isinstance(rec.get("run_id"), str):
            rec = parts.share(_interned(rec))
            records[rec["run_id"]] = rec
        elif rec.get(SAVING) == 1 and isinstance(rec.get("saving"), str) and isinstance(rec.get("files"), list):
            saving[rec["saving"]] = {f for f in rec["files"] if isinstance(f, str) and f and "/" not in f}
    return records, saving


def _read_journal(directory, parts: _SharedParts | None = None) -> tuple[dict, dict]:
    """:func:`_parse_journal` of ``DIR/records.jsonl`` (empty if there is none); SweepError as :func:`read_records`."""
    path = Path(directory) / JOURNAL
    if not os.path.lexists(path):
        return {}, {}
    try:
        return _parse_journal(read_lines(path, "sweep journal", MAX_JOURNAL_BYTES, MAX_RECORD_BYTES), parts)
    except ParameterError as exc:
        raise SweepError([str(exc)]) from None


def read_records(directory) -> dict:
    """run_id -> the last record of that run in ``DIR/records.jsonl`` (empty if there is none).

    Raises
    ------
    SweepError
        If the journal is not a regular file (a pipe would block the read) or is beyond
        :data:`MAX_JOURNAL_BYTES`.
    """
    return _read_journal(directory)[0]


def _read_sweep_json(directory) -> dict:
    """DIR/sweep.json (a regular file within :data:`MAX_SWEEP_JSON_BYTES`); ValueError if there is none that
    reads."""
    return json.loads(read_text(Path(directory) / "sweep.json", "sweep record", MAX_SWEEP_JSON_BYTES))


def read_config(directory, run_id: str):
    """The :class:`~flexarm.parameters.RunConfig` that run ``run_id`` of a results folder ran: rebuilt from
    sweep.json (its scenario and the point's overrides, checked against the run id) or, for
    :func:`flexarm.sweep.run_configs`, the configuration kept there.

    Raises
    ------
    SweepError
        If the folder has no such run, or the configuration rebuilt today has another fingerprint (the
        scenario file or the parameter defaults changed since).
    """
    from ..parameters import config_from_dict
    from .spec import run_id as fingerprint

    directory = Path(directory)
    try:
        doc = _read_sweep_json(directory)
    except (OSError, ValueError):
        raise SweepError([f"{directory} holds no sweep (no readable sweep.json)"]) from None
    point = next((p for p in doc.get("points", []) if p.get("run_id") == run_id), None)
    if point is None:
        raise SweepError([f"{directory} has no run {run_id!r}"])
    if "config" in point:
        config = config_from_dict(point["config"])
    else:
        from ..scenarios import load_scenario

        config = load_scenario(doc["spec"]["scenario"], list(point.get("overrides", [])))
    if fingerprint(config) != run_id:
        raise SweepError([f"run {run_id} of {directory}: its configuration rebuilt from sweep.json now has the id "
                          f"{fingerprint(config)} (the scenario or the defaults changed since it ran)"])
    return config


class RunStore:
    """The record of one results folder, open for a sweep (see the module docstring).

    Parameters
    ----------
    directory : Path
    model : str
        Model fingerprint of this code.
    settings : dict
        Metric settings (``MetricSettings.to_dict()``) the records must have been computed with.
    directory_name : str
        How the caller gave ``directory``, for the remedy of the folder's refusals (``… or choose another
        directory``): the keyword by default; ``flexarm sweep`` passes ``"--out"``.
    """

    def __init__(self, directory, model: str, settings: dict, *, directory_name: str = "directory"):
        self.directory = Path(directory)
        self.directory_name = directory_name
        self.model = model
        self.settings = settings
        # the one copy of the parts every record repeats (the store's settings, model and version first: every
        # record appended holds these objects, and a journal's record equal to them too)
        self._parts = _SharedParts()
        self._settings_doc = self._parts.shared(_compact(settings))
        self._model_doc = self._parts.shared(_compact(model))
        self._version_doc = self._parts.shared(_compact(__version__))
        self._fd = None
        self._lock_fd = None
        self._last_sync = time.monotonic()
        self.existing: dict = {}
        #: run id -> the files announced for its folder (by this sweep or an earlier one into this folder)
        self.saving: dict = {}

    # ----------------------------------------------------------------- opening
    def open(self) -> None:
        """Create the folder, take its lock, read the existing records and open the journal for appending."""
        # (a Ctrl-C between the lock's flock and its descriptor's record kept the folder locked by this process;
        # one between the folder's creation and the lock left it behind, not known as this store's)
        with deferred():
            self.directory.mkdir(parents=True, exist_ok=True)
            self._lock()
        self.existing, self.saving = _read_journal(self.directory, self._parts)
        path = self.directory / JOURNAL
        self._fd = self._open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        _PRIVATE_FDS.add(self._fd)
        # a torn last line (crash mid-write) would glue onto the next record: end it first
        size = os.fstat(self._fd).st_size
        if size:
            with open(path, "rb") as fh:
                fh.seek(size - 1)
                if fh.read(1) != b"\n":
                    os.write(self._fd, b"\n")

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no folder lock
            return
        fd = self._open(self.directory / ".lock", os.O_RDWR | os.O_CREAT)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            other = (os.pread(fd, 200, 0).decode(errors="replace").strip() or "?").splitlines()[0]
            os.close(fd)
            # (flexarm compare, tune and the analyses write their runs as sweeps do: "another flexarm sweep"
            # told a user who ran compare twice of a sweep nobody started)
            raise SweepError([f"{self.directory} is being written by another flexarm command ({other}); wait for it "
                              f"to finish or choose another {self.directory_name}"]) from None
        previous = os.pread(fd, _LOCK_MAX_BYTES, 0).decode(errors="replace").splitlines()
        if len(previous) == 2 and previous[0].startswith("pid ") and previous[1].startswith(_LOCK_WRITES):
            # the last holder recorded which files it writes here: the temporaries of those that its death (a
            # SIGKILL inside an atomic write) left are provably its own
            self._remove_temporaries(set(previous[1][len(_LOCK_WRITES):].split()) & set(FOLDER_FILES))
        os.ftruncate(fd, 0)
        text = f"pid {os.getpid()} on {socket.gethostname()}\n{_LOCK_WRITES}{' '.join(FOLDER_FILES)}\n"
        os.pwrite(fd, text.encode(), 0)
        os.fsync(fd)  # on disk before the first of those files is written
        self._lock_fd = fd
        _PRIVATE_FDS.add(fd)

    def _remove_temporaries(self, names: set) -> None:
        """Remove the atomic-write temporaries (regular files, never a link) of the files ``names`` in the folder."""
        for entry in _entries(self.directory):
            if entry.is_file(follow_symlinks=False) and atomic_temporary_of(entry.name) in names:
                os.unlink(entry.path)

    def _open(self, path: Path, flags: int) -> int:
        """A descriptor of the folder's own file ``path``, never through a link (a linked ``.lock`` or journal
        would make the sweep truncate or append to whatever it points at)."""
        try:
            fd = os.open(path, flags | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0), 0o644)
        except OSError as exc:
            what = "is a symbolic link (flexarm does not follow it)" if path.is_symlink() else \
                f"cannot be opened ({exc.strerror or exc})"
            raise SweepError([f"{path} {what}: remove it or choose another {self.directory_name}"]) from None
        import stat

        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise SweepError([f"{path} is not a regular file: remove it or choose another {self.directory_name}"])
        return fd

    @property
    def opened(self) -> bool:
        """Whether this store holds the folder's lock or its journal (:meth:`open` got that far)."""
        return self._lock_fd is not None or self._fd is not None

    def close(self) -> None:
        """fsync and close the journal, release the lock."""
        if self._fd is not None:
            os.fsync(self._fd)
            os.close(self._fd)
            _PRIVATE_FDS.discard(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # closing the descriptor releases the flock
            _PRIVATE_FDS.discard(self._lock_fd)
            self._lock_fd = None

    # ----------------------------------------------------------------- records
    def reusable(self, run_id: str, save_timeseries: bool, retry_failed: bool) -> dict | None:
        """The finished record of ``run_id`` if it can be reused (see the module docstring), else None."""
        rec = self.existing.get(run_id)
        if rec is None:
            return None
        if (rec.get("flexarm_sweep_run") != RECORD_VERSION or rec.get("metric_settings") != self.settings
                or rec.get("model") != self.model):
            return None
        if retry_failed and rec.get("status") != "completed":
            return None
        if (save_timeseries and rec.get("error_kind") not in ("exception", "timeout", "worker-died")
                and not (self.directory / "runs" / run_id / "run.json").is_file()):
            return None
        return rec

    # ----------------------------------------------------------------- run folders
    def check_run_folder(self, run_id: str) -> Path:
        """The folder of run ``run_id`` (``DIR/runs/<run_id>``) if a save may write it; else a one-line refusal.

        It may be missing or empty; a folder of a finished save (its ``run.json`` lists its files, as
        :meth:`flexarm.results.SimulationResult.save` checks); or one a save of this results folder announced
        (module docstring) that holds only the announced files and their atomic-write temporaries, each a
        regular file: what a sweep killed during the save left.

        Parameters
        ----------
        run_id : str
            The run's id (its configuration's fingerprint).

        Returns
        -------
        Path
            ``DIR/runs/<run_id>``.

        Raises
        ------
        SweepError
            The folder is a link or not a folder, or holds an entry this results folder's sweeps did not write
            (named in the message, left as it is).
        """
        runs = self.directory / RUNS
        folder = runs / run_id
        if os.path.lexists(runs) and (runs.is_symlink() or not runs.is_dir()):
            folder = runs  # (a file there: the save's mkdir was a NotADirectoryError traceback)
        elif not os.path.lexists(folder):
            return folder
        if folder.is_symlink() or not folder.is_dir():
            what = "a symbolic link" if folder.is_symlink() else "not a folder"
            raise SweepError([f"{folder} is {what}: flexarm saves runs only in folders it makes there, never through "
                              "a link nor over a file; move it away and run the same sweep again to resume"])
        announced = self.saving.get(run_id)
        if announced is None:  # no announcement (a save of an earlier flexarm): a finished save only
            try:
                check_save_folder(folder, list(SAVED_FILES))
            except ParameterError as exc:
                raise SweepError([str(exc)]) from None
            return folder
        foreign = [e.name for e in _entries(folder) if not _announced(e, announced)]
        if foreign:
            shown = ", ".join(repr(n) for n in foreign[:3]) + (", …" if len(foreign) > 3 else "")
            raise SweepError([f"{folder} holds {shown}, which this folder's sweep did not write there (it wrote only "
                              f"{', '.join(sorted(announced))}, as its journal records): flexarm removes or replaces "
                              "only files it can prove it wrote; move that away and run the same sweep again to "
                              "resume"])
        return folder

    def begin_save(self, run_id: str) -> Path:
        """Announce the save of run ``run_id`` (a journal line, fsynced) and make its folder ready for it.

        The folder is checked (:meth:`check_run_folder`); the line is on disk before the folder is touched.  In a
        folder an earlier save announced, what that save wrote is then removed, ``run.json`` first (a folder
        without it holds no finished run, never an old record beside new samples): a killed save's samples and
        atomic-write temporaries, or a whole earlier save that is computed again (``retry_failed``, other model
        code).  A folder of an earlier flexarm (no announcement) is left to the save, which replaces its files.

        Parameters
        ----------
        run_id : str
            The run's id.

        Returns
        -------
        Path
            The run's folder, ``DIR/runs/<run_id>``, for :meth:`flexarm.results.SimulationResult.save`.
        """
        folder = self.check_run_folder(run_id)
        files = list(SAVED_FILES)
        self._write_line({SAVING: 1, "saving": run_id, "folder": f"{RUNS}/{run_id}", "files": files,
                          "pid": os.getpid(), "host": socket.gethostname()})
        os.fsync(self._fd)  # the proof reaches the disk before any file it covers
        announced = self.saving.get(run_id)
        if announced is not None and folder.is_dir():
            ours = [e for e in _entries(folder) if _announced(e, announced)]
            for entry in sorted(ours, key=lambda e: e.name != "run.json"):
                os.unlink(entry.path)
        self.saving[run_id] = set(files)
        return folder

    def _write_line(self, doc: dict) -> None:
        """Append ``doc`` to the journal as one line, in one write."""
        line = (json.dumps(doc, allow_nan=False, separators=(",", ":")) + "\n").encode("utf-8")
        view = memoryview(line)
        while view:  # a regular file takes the whole line in one write; loop only for the pathological case
            view = view[os.write(self._fd, view):]

    def append(self, record: dict) -> dict:
        """Add ``record`` to the journal (one line, one write); returns the record as stored.

        The stored record's keys are interned and its repeated parts (:data:`SHARED_PARTS`: the metric
        settings, model fingerprint, version, worker) are objects shared with the other records, the line
        written being the same; so treat a stored record as read-only.
        """
        # (the shared parts put in after: their places in the line, after the record's own keys, unchanged)
        record = _compact({"flexarm_sweep_run": RECORD_VERSION, **record, "metric_settings": None, "model": None,
                           "flexarm": None})
        record["metric_settings"] = self._settings_doc
        record["model"] = self._model_doc
        record["flexarm"] = self._version_doc
        if "worker" in record:
            record["worker"] = self._parts.shared(record["worker"])
        self._write_line(record)
        now = time.monotonic()
        if now - self._last_sync > FSYNC_INTERVAL:
            os.fsync(self._fd)
            self._last_sync = now
        return record


def _entries(folder: Path) -> list:
    """The entries of ``folder``, sorted by name."""
    with os.scandir(folder) as it:
        return sorted(it, key=lambda e: e.name)


def _announced(entry, announced: set) -> bool:
    """Whether folder entry ``entry`` is a regular file (not a link) named in ``announced``, or the temporary of an
    atomic write of one of them."""
    return entry.is_file(follow_symlinks=False) and (entry.name in announced
                                                     or atomic_temporary_of(entry.name) in announced)


# --------------------------------------------------------------------- sweep.json


@lru_cache(maxsize=1)
def _versions() -> dict:
    return package_versions()  # importlib.metadata: tens of ms; once per process


def write_sweep_json(directory, plan, state: str, outcome=None, extra: dict | None = None) -> None:
    """Write ``DIR/sweep.json`` (atomically) with ``state`` and, if given, the outcome's counts."""
    doc = {"flexarm_sweep": 2, "state": state, "kind": plan.kind, "spec": plan.spec,
           "shape": {"list_dim": plan.list_dim, "list_size": plan.list_size, "grid": jsonable(plan.grid)},
           "versions": _versions(), "writer": {"pid": os.getpid(), "host": socket.gethostname()},
           "written_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if outcome is not None:
        doc["outcome"] = outcome.summary()
    doc.update(jsonable(extra or {}))
    # The points last, one per line: json's indented output is its pure-Python encoder, which took most of
    # a sweep's bookkeeping time for thousands of points; a point per line is as readable.
    head = json.dumps(doc, indent=1, allow_nan=False)  # ends with "\n}"
    points = "".join(f"{',' if k else ''}\n  {json.dumps(point, allow_nan=False)}"
                     for k, point in enumerate(plan.point_docs()))
    text = f'{head[:-2]},\n "points": [{points}\n ]\n}}\n'
    atomic_write_text(Path(directory) / "sweep.json", text)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - someone else's process
        return True
    return True


def sweep_state(directory) -> dict:
    """The truthful state of a results folder: sweep.json's state, corrected for a writer that died.

    Returns a dict with ``state`` ("running", "interrupted", "finished" or "missing"), ``points``, ``recorded``
    (points with a record) and ``note``.
    """
    directory = Path(directory)
    try:
        doc = _read_sweep_json(directory)
    except (OSError, ValueError):
        return {"state": "missing", "points": 0, "recorded": 0, "note": "no sweep.json"}
    records = read_records(directory)
    points = doc.get("points", [])
    recorded = sum(1 for p in points if p.get("run_id") in records)
    state, note = doc.get("state", "missing"), ""
    writer = doc.get("writer", {})
    if state == "running" and writer.get("host") == socket.gethostname() and not _alive(int(writer.get("pid", 0))):
        state, note = "interrupted", f"its process (pid {writer.get('pid')}) is no longer running; re-run to resume"
    return {"state": state, "points": len(points), "recorded": recorded, "note": note}
