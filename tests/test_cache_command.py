"""``flexarm cache``: the cache folder's parts and sizes; --prune removes exactly what this installation never
loads (kernels of another template or toolchain, designs computed by other code, other versions' folders);
--clear removes everything."""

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
    from flexarm.cache import JsonRecords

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


def test_prune_and_clear_together_is_a_usage_error(cache, capsys):
    with pytest.raises(SystemExit) as info:
        main(["cache", "--prune", "--clear"])
    assert info.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err
