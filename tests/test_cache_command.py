"""``flexarm cache``: the cache folder's parts and sizes; --prune removes exactly what this installation never
loads (kernels of another template or toolchain, designs computed by other code, other versions' folders);
--clear removes everything."""

from pathlib import Path

import pytest

from flexarm import __version__
from flexarm.cli import main
from flexarm.compiled import build


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    compiled = tmp_path / f"v{__version__}" / "compiled"
    compiled.mkdir(parents=True)
    current = build.current_kernel_stems()["eom_n2"]  # the digest this installation loads for n = 2
    stale = "closed_loop_eom_n2_0123456789abcdef"  # another template or numba built this one
    files = {}
    for stem in (current, stale):
        for suffix, size in ((".py", 3000), (".json", 200), (".rhs.o", 40_000), (".kernel.o", 35_000)):
            f = compiled / f"{stem}{suffix}"
            f.write_bytes(b"x" * size)
            files[f.name] = f
        part = compiled / f"{stem}+modal_damping.modal_damping.o"
        part.write_bytes(b"x" * 10_000)
        files[part.name] = part
    old_numba = compiled / "__pycache__" / "closed_loop_n2.kernel-1.py311.nbi"
    old_numba.parent.mkdir()
    old_numba.write_bytes(b"x" * 500)
    other = tmp_path / "v0.0.9" / "compiled" / "closed_loop_eom_n2_fedcba9876543210.rhs.o"
    other.parent.mkdir(parents=True)
    other.write_bytes(b"x" * 1000)
    (tmp_path / "designs").mkdir()
    from flexarm.records import JsonRecords

    JsonRecords(tmp_path / "designs").put("lqr-current", "k", 1)  # computed by this code
    (tmp_path / "designs" / "lqr-abc.json").write_text('{"key": "k", "value": 1}')  # by code before the field
    (tmp_path / "designs" / "lqg-old.json").write_text('{"key": "k", "value": 2, "code": "0ld"}')  # other code
    return tmp_path, current, stale, files, old_numba, other


def test_the_listing_names_each_part_with_its_size_and_what_is_unused(cache, capsys):
    root, *_ = cache
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert f"cache folder: {root}" in out
    kernels = next(line for line in out.splitlines() if "compiled kernels" in line)
    # 11 kernel files (2 x 4 + 2 parts + 1 old numba file) of 176.9 kB; the stale kernel, its part and the
    # numba file are never used: 6 files, 88.7 kB
    assert "11 files" in kernels and "176.9 kB" in kernels and "6 files, 88.7 kB never used" in kernels
    designs = next(line for line in out.splitlines() if "controller designs" in line)
    assert "3 files" in designs and "2 files, 63 bytes never used" in designs  # the old-format and other-code records
    assert "1.0 kB" in next(line for line in out.splitlines() if "other flexarm versions" in line)
    assert "--prune removes the 89.8 kB never used" in out


def test_prune_removes_only_what_this_installation_never_loads(cache, capsys):
    root, current, stale, files, old_numba, other = cache
    (root / "v2.0").mkdir()
    assert main(["cache", "--prune"]) == 0
    assert "removed 9 files (89.8 kB)" in capsys.readouterr().out
    kept = {name for name, f in files.items() if f.exists()}
    assert kept == {name for name in files if name.startswith(current)}
    assert not old_numba.exists() and not other.exists() and not (root / "v0.0.9").exists()
    assert sorted(f.name for f in (root / "designs").iterdir()) == ["lqr-current.json"]
    assert (root / "v2.0").is_dir()  # a version-like folder flexarm did not make stays, even empty


def test_clear_removes_everything_flexarm_keeps_and_nothing_else(cache, capsys):
    root, *_ = cache
    # FLEXARM_CACHE may point at a folder other programs use too: what flexarm did not make there stays
    (root / "notes.txt").write_text("not flexarm's")
    (root / "vscode-server").mkdir()
    (root / "vscode-server" / "state.json").write_text("{}")
    (root / "v2.0").mkdir()  # a version-like name that holds no kernels nor equations
    assert main(["cache", "--clear"]) == 0
    assert "removed 15 files (178.1 kB)" in capsys.readouterr().out
    assert sorted(p.name for p in root.iterdir()) == ["notes.txt", "v2.0", "vscode-server"]
    assert (root / "vscode-server" / "state.json").exists()


def test_prune_keeps_the_shared_kernel_and_the_two_mass_models_artefacts(tmp_path, monkeypatch):
    """The kernel every model shares (``closed_loop_kernel_<digest>``, both feature variants, its parts) and a
    plant's own equations module's artefacts (the two-mass model's) are this installation's; a kernel of another
    template or toolchain is stale."""
    monkeypatch.setenv("FLEXARM_CACHE", str(tmp_path))
    compiled = tmp_path / f"v{__version__}" / "compiled"
    compiled.mkdir(parents=True)
    stems = build.current_kernel_stems()
    current = [stems["kernel"], stems["kernel/-"], stems["two_mass_equations"], stems["two_mass_equations/-"]]
    names = [f"{stem}{suffix}" for stem in current for suffix in (".py", ".json", ".kernel.o", ".rhs.o")]
    names += [f"{stems['kernel']}+radau_advance.json", f"{stems['kernel']}+radau_advance.radau_advance.o"]
    stale = ["closed_loop_kernel_0123456789abcdef.kernel.o", "closed_loop_kernel_0123456789abcdef.json"]
    for name in names + stale:
        (compiled / name).write_bytes(b"x")
    assert sorted(f.name for f in build.stale_artefacts()) == sorted(stale)


def test_prune_and_clear_together_is_a_usage_error(cache, capsys):
    with pytest.raises(SystemExit) as info:
        main(["cache", "--prune", "--clear"])
    assert info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def _foreign(root):
    """Files someone else put inside flexarm's own cache folders, and a version-like folder of theirs."""
    files = {root / "designs" / "notes.txt": "mine", root / "designs" / "foreign.json": "[1, 2]",
             root / f"v{__version__}" / "README.txt": "mine", root / f"v{__version__}" / "compiled" / "k.txt": "k",
             root / "v9.9.9" / "compiled" / "k.txt": "k"}
    for f, text in files.items():
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return files


@pytest.mark.parametrize("how", ["--prune", "--clear"])
def test_files_flexarm_did_not_write_inside_its_folders_stay(cache, capsys, how):
    root, current, stale, files, old_numba, other = cache
    foreign = _foreign(root)
    assert main(["cache", how]) == 0
    assert all(f.read_text() == text for f, text in foreign.items())
    if how == "--clear":  # every file flexarm wrote is gone, and only those
        left = sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())
        assert left == sorted(str(f.relative_to(root)) for f in foreign)
        assert "removed 15 files (178.1 kB)" in capsys.readouterr().out


def _read_only(monkeypatch, root):
    """Make unlinking under ``root`` fail as on a read-only file system (root ignores permission bits)."""
    import errno
    import os

    unlink = os.unlink

    def refuse(path, *args, **kwargs):
        if str(path).startswith(str(root)):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return unlink(path, *args, **kwargs)

    monkeypatch.setattr(os, "unlink", refuse)


@pytest.mark.parametrize("how", ["--prune", "--clear"])
def test_a_read_only_cache_reports_what_was_really_removed(cache, capsys, monkeypatch, how):
    root, *_ = cache
    before = sorted(p for p in root.rglob("*"))
    _read_only(monkeypatch, root)
    assert main(["cache", how]) == 3
    captured = capsys.readouterr()
    assert "removed 0 files (0 bytes)" in captured.out
    failed = "15 files (178.1 kB)" if how == "--clear" else "9 files (89.8 kB)"
    assert f"flexarm: error: {failed} could not be removed: Read-only file system" in captured.err
    assert sorted(p for p in root.rglob("*")) == before


def test_an_unwritable_cache_does_not_claim_the_kernel_is_cached_there(tmp_path, monkeypatch):
    """The first-use message of a kernel build says where it is kept; the builds themselves (the model's equations
    and the kernel every model shares, announced together) are replaced by a stub (they take ~10 s) that records
    the message and the folder it was given."""
    import tempfile

    from flexarm.generated import load_equations

    blocked = tmp_path / "a-file"
    blocked.write_text("")
    said = []

    def stub(path, text, message, names):
        said.append((path, message))
        return {name: (b"", f"sym_{name}") for name in names}, []

    monkeypatch.setattr(build, "_build", stub)
    monkeypatch.setattr(build, "_load_objects", lambda objects, undefined: {name: 1 for name in objects})
    monkeypatch.setattr(build, "_LOADED", [])
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the private folders: not in the machine's /tmp
    monkeypatch.setattr(build, "_STATS", {"loaded": 0, "built": 0})
    eom = str(Path(load_equations(0).__file__).resolve())
    try:
        for cache in (blocked / "cache", tmp_path / "cache"):  # under a file (nothing can be made), writable
            monkeypatch.setenv("FLEXARM_CACHE", str(cache))
            build.forget_loaded()
            kernel = build._kernel_from_file(eom, "n = 0 modes")
            (path, message), (kernel_path, kernel_message) = said[-2:]
            del said[:]
            assert "the kernel shared by every run" in message and kernel_message is None  # one message for both
            assert path.name.startswith("closed_loop_eom_n0_") and kernel_path.name.startswith("closed_loop_kernel_")
            if cache.parent == blocked:
                assert "cached in" not in message
                assert f"not cached: {build.cache_dir()} cannot be written, so this process builds it in" in message
                assert kernel.path.parent == path.parent and str(path.parent) in message and not cache.exists()
                assert kernel.kernel_path.parent == kernel_path.parent != build.cache_dir()
                kernel.part("modal_damping")  # built beside the model's, in the folder this process removes at exit
                (part, message), = said[-1:]
                assert part.parent == path.parent and "cached in" not in message
                assert f"not cached: {build.cache_dir()} cannot be written, so this process builds it in" in message
            else:
                assert message.endswith(f"; cached in {build.cache_dir()})") and path.parent == build.cache_dir()
                assert kernel.kernel_path.parent == kernel_path.parent == build.cache_dir()
    finally:
        build.forget_loaded()  # no stub kernel for the tests after this one


def test_equations_derived_for_an_unwritable_cache_are_used_and_said_not_cached(tmp_path, monkeypatch, capsys):
    import tempfile

    from flexarm.generated import load_generated_module

    blocked = tmp_path / "a-file"
    blocked.write_text("")
    monkeypatch.setenv("FLEXARM_CACHE", str(blocked / "cache"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # its private folder: not in the machine's /tmp
    module = load_generated_module("eom_read_only_test", lambda: "ANSWER = 42\n", "a test module")
    assert module.ANSWER == 42
    err = capsys.readouterr().err
    assert "deriving a test module (first use; not cached:" in err and "cached in" not in err


#: A process on an unwritable cache: it derives equations (a one-line module), builds a kernel (numba's build
#: replaced by a stub, as above) and writes a module of numba functions cached beside it (compiled.modules, as a
#: stepped arm's readout: it used to fail with a traceback, NotADirectoryError) in private temporary folders, forks a child that exits as Python does (running
#: the exit handlers it inherited), and prints what is in the temporary folder before and after the child.
_UNWRITABLE_CACHE_RUN = """
import os, sys, tempfile
from pathlib import Path
from flexarm.compiled import build
from flexarm.generated import load_equations, load_generated_module

build._build = lambda path, text, message, names: ({name: (b"", "sym_" + name) for name in names}, [])
build._load_objects = lambda objects, undefined: {name: 1 for name in objects}
assert load_generated_module("eom_tmp_test", lambda: "ANSWER = 42\\n", "a test module").ANSWER == 42
kernel = build.kernel_for(load_equations(0))
from flexarm.compiled.modules import cached_module
assert cached_module("ANSWER = 43\\n", "lanes").ANSWER == 43  # (numba's cache lands beside it: a writable folder)
print(sorted(p.name.rsplit("-", 1)[0] for p in Path(tempfile.gettempdir()).iterdir()))
child = os.fork()
if child == 0:
    sys.exit(0)
os.waitpid(child, 0)
print(sorted(p.name.rsplit("-", 1)[0] for p in Path(tempfile.gettempdir()).iterdir()))
print(bool(kernel.record) and bool(kernel.kernel_record))  # (the parts are built from the folder)
"""


@pytest.mark.parametrize("how", ["under a file", "chmod"])
def test_a_run_on_an_unwritable_cache_leaves_the_temporary_folder_as_it_found_it(tmp_path, how):
    """The equations and kernels a process derives and builds for a cache folder it cannot write go to private
    temporary folders (``flexarm-generated-*``, ``flexarm-compiled-*``): they stay while it runs (its kernels'
    parts are built from the files there, and a forked worker's exit leaves them to its parent) and are removed
    when it ends; every run on a read-only cache used to leave two more in /tmp.  ``TMPDIR`` points at a folder
    of this test, so only this process's folders are seen.  A cache under a file cannot be made even by root,
    for whom a chmod'ed folder stays writable (CI)."""
    import os
    import subprocess
    import sys

    if how == "chmod":
        if os.geteuid() == 0:
            pytest.skip("root writes into a read-only folder")
        cache = tmp_path / "cache"
        cache.mkdir()
        cache.chmod(0o500)
    else:
        (tmp_path / "a-file").write_text("")
        cache = tmp_path / "a-file" / "cache"
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "FLEXARM_CACHE": str(cache), "TMPDIR": str(tmp),
           "PYTHONPATH": os.pathsep.join([str(Path(build.__file__).parents[2])] + sys.path)}
    try:
        done = subprocess.run([sys.executable, "-c", _UNWRITABLE_CACHE_RUN], env=env, capture_output=True,
                              text=True, timeout=120)
    finally:
        if how == "chmod":
            cache.chmod(0o700)
    assert done.returncode == 0, done.stderr
    # the model's, the kernel's, the compiled module's (a stepped arm's readout, the lanes) and the equations'
    while_running = ["flexarm-compiled"] * 3 + ["flexarm-generated"]
    assert done.stdout.splitlines() == [str(while_running), str(while_running), "True"]
    assert list(tmp.iterdir()) == []


def test_the_vector_envs_lane_modules_are_listed_and_cleared_and_a_foreign_file_beside_them_stays(cache, capsys):
    root, *_ = cache
    lanes = root / f"v{__version__}" / "compiled" / "lanes"
    (lanes / "__pycache__").mkdir(parents=True)
    module = lanes / "lanes_0b56406051862527.py"
    code = lanes / "__pycache__" / "lanes_0b56406051862527._equations-26.py311.1.nbc"
    temporary = lanes / ".lanes_0b56406051862527.py.ab12cd_9.tmp"  # a write cut short (fileio.atomic_open)
    foreign = lanes / "lanes_notes.txt"
    for f, size in ((module, 700), (code, 2000), (temporary, 300), (foreign, 5)):
        f.write_bytes(b"x" * size)
    assert main(["cache"]) == 0
    kernels = next(line for line in capsys.readouterr().out.splitlines() if "compiled kernels" in line)
    assert "14 files" in kernels and "179.9 kB" in kernels  # the fixture's 11 files, 176.9 kB, and these three
    assert main(["cache", "--clear"]) == 0
    assert "removed 18 files (181.1 kB)" in capsys.readouterr().out
    assert not module.exists() and not code.exists() and not temporary.exists()
    assert foreign.read_bytes() == b"x" * 5


def test_a_module_compiled_from_the_cache_keeps_its_code_there_listed_and_cleared(tmp_path, monkeypatch, capsys):
    """flexarm.compiled.modules: a template's module (the environments' compiled step, the lanes) is imported from
    the cache folder, so numba's cached machine code (cache=True) lands there, where `flexarm cache` lists and
    clears it, and never beside the installed package."""
    from flexarm.compiled.modules import cached_module
    from flexarm.envs._batch_observe import step_functions

    root = tmp_path / "cache"
    monkeypatch.setenv("FLEXARM_CACHE", str(root))
    text = (f"# {tmp_path}\nimport numba\n\n\n@numba.njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n")
    module = cached_module(text, "envstep")
    folder = root / f"v{__version__}" / "compiled" / "lanes"
    assert Path(module.__file__).parent == folder and Path(module.__file__).name.startswith("envstep_")
    assert module.twice(1.5) == 3.0  # compiled: numba writes its index and code beside the module
    code = list((folder / "__pycache__").glob("envstep_*.nb[ic]"))
    assert len(code) >= 2
    assert main(["cache"]) == 0
    listed = next(line for line in capsys.readouterr().out.splitlines() if "compiled kernels" in line)
    assert f"{1 + len(code)} files" in listed
    assert main(["cache", "--clear"]) == 0
    assert not Path(module.__file__).exists() and not any(p.exists() for p in code)
    # the environments' own step functions are such a module (loaded from the suite's cache, not the package)
    assert "compiled" in Path(step_functions().__file__).parts and Path(step_functions().__file__).name.startswith(
        "envstep_")
