"""Export the arm as a Functional Mock-up Unit (FMI 2.0 or 3.0; co-simulation, model exchange or both).

    from flexarm.scenarios import load_scenario
    from flexarm.export.fmu import export_fmu
    info = export_fmu(load_scenario("base"), "arm.fmu", fmi_version=2, kinds=("cs", "me"))

The FMU holds no Python: C sources generated from flexarm's derivation (the equations the compiled kernel runs,
:mod:`.ccode`), the plant part of the compiled kernel's right-hand side — the drives, prescribed motions, force
elements (elastic end stops, modal damping) and the solve of the free block — translated from the kernel's own
code (:mod:`.kernel_c`) with the kernel's tables of the configuration, and a small C runtime (the bundled linear
controller, continuous or sampled, and DOP853 for co-simulation with the kernel's step-size rule; ``c/``),
compiled now with the system C compiler (``$CC``, else cc, gcc or clang) into ``binaries/<platform>/``, the
sources in ``sources/`` (FMI 3: with ``buildDescription.xml``) so that the FMU can be rebuilt elsewhere.  What it
cannot represent is refused (:class:`ExportRefused`, the reason in the message); docs/fmu.md says what it
supports.  Everything it takes from the rest of flexarm comes through :mod:`.upstream`.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .model import ExportRefused, FmuModel, describe
from . import upstream as up
from .upstream import ParameterError, check_replaceable, flexarm_version, format_value, require_config

__all__ = ["CompilerMissing", "ExportRefused", "FmuExport", "describe", "export_fmu", "find_compiler",
           "platform_folder"]

KINDS = ("cs", "me")


class CompilerMissing(ParameterError):
    """No C compiler to build the FMU's binary with."""


@dataclass
class FmuExport:
    """What :func:`export_fmu` wrote: the file, its FMI version, interfaces, model identifier, the compiler
    command that built the binary, the binary's path inside the FMU and the number of variables."""

    path: Path
    fmi_version: int
    kinds: tuple
    model_identifier: str
    compiler: list
    binary: str
    variables: int
    model: FmuModel
    notes: tuple = ()  # what of the configuration the FMU does not carry, one sentence each


def _stiffness_note(config, fm: FmuModel) -> tuple[str, ...]:
    """The note of a bundled closed loop too stiff for the co-simulation's explicit DOP853: whole runs' rule
    (:meth:`flexarm.integration.HybridIntegration.stop_if_stiff`: solver.t_end·ρ/6.1 > MAX_FORCED_STEPS, ρ the
    closed loop's fastest eigenvalue at the initial state), where ``flexarm run`` would stop at t = 0."""
    plant = up.build_plant(config)
    loop = up.ClosedLoop(plant, up.build_controller(config, plant))
    rho = up.fastest_rate_of(loop.derivative, [np.asarray(fm.x0, dtype=float)])
    limit = up.STABILITY_LIMITS["DOP853"]
    steps = config.solver.t_end * rho / limit
    if not steps > up.MAX_FORCED_STEPS:
        return ()
    return (f"the bundled closed loop is stiff: its fastest eigenvalue ρ = {rho:.3g} rad/s ({rho / (2 * np.pi):.3g} Hz) "
            f"keeps the co-simulation's explicit DOP853 below {limit:g}/ρ = {limit / rho:.3g} s a step, at least "
            f"{steps:.3g} steps over solver.t_end = {config.solver.t_end:g} s (flexarm run stops such a run at t = 0); "
            "import the model-exchange FMU into an implicit solver, or make the loop's fastest pole slower",)


def find_compiler() -> list:
    """The C compiler command: ``$CC`` (split on spaces) when set, else the first of cc, gcc, clang on the PATH.

    Returns
    -------
    list of str
        The command and its leading arguments.

    Raises
    ------
    CompilerMissing
        if there is none (the message says how to get one), or ``$CC`` names a program that is not on the PATH
        (a compiler asked for, e.g. a cross compiler for another platform, is never silently replaced by cc).
    """
    cc = os.environ.get("CC", "").split()
    if cc:
        if shutil.which(cc[0]):
            return cc
        raise CompilerMissing(f"flexarm export fmu needs a C compiler to build the FMU's binary, and CC = "
                              f"{os.environ['CC']!r} names no program on the PATH: fix CC, or unset it to use cc, gcc "
                              "or clang")
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return [path]
    raise CompilerMissing("flexarm export fmu needs a C compiler to build the FMU's binary and found none (CC is "
                          f"{os.environ.get('CC', 'not set')!r}; no cc, gcc or clang on the PATH): install one "
                          "(Debian/Ubuntu: apt-get install gcc; macOS: xcode-select --install) or set CC")


def platform_folder(fmi_version: int) -> tuple[str, str]:
    """(folder under binaries/, shared-library suffix) of this machine for FMI ``fmi_version``."""
    system, machine = platform.system(), platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64", "aarch64": "aarch64"}.get(machine, machine)
    suffix = {"Windows": ".dll", "Darwin": ".dylib"}.get(system, ".so")
    if fmi_version == 2:
        name = {"Windows": "win", "Darwin": "darwin"}.get(system, "linux")
        return f"{name}{64 if arch in ('x86_64', 'aarch64') else 32}", suffix
    name = {"Windows": "windows", "Darwin": "darwin"}.get(system, "linux")
    return f"{arch}-{name}", suffix


def _identifier(out: Path) -> str:
    ident = re.sub(r"[^A-Za-z0-9_]", "_", out.stem) or "flexarm"
    return ident if not ident[0].isdigit() else f"fmu_{ident}"


def _compile(compiler: list, folder: Path, sources: list, target: Path) -> list:
    flags = ["-shared", "-O2", "-std=c99", "-ffp-contract=off"]
    if platform.system() != "Windows":
        flags.append("-fPIC")
    if platform.system() == "Darwin":
        flags = ["-dynamiclib" if f == "-shared" else f for f in flags]
    command = compiler + flags + ["-I", str(folder)] + [str(folder / s) for s in sources] + ["-o", str(target), "-lm"]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    except OSError as exc:
        raise CompilerMissing(f"export fmu: the C compiler {compiler[0]!r} could not be run: {exc}") from None
    if done.returncode != 0:
        raise RuntimeError(f"the C compiler failed building the FMU (exit {done.returncode}): "
                           f"{' '.join(command)}\n{done.stderr[-4000:]}")
    return command


#: What an FMU flexarm wrote says in its modelDescription.xml (``generationTool="flexarm <version>"``).
GENERATION_MARK = b'generationTool="flexarm'


def is_flexarm_fmu(path) -> bool:
    """Whether the file ``path`` is an FMU flexarm wrote: a zip whose modelDescription.xml names flexarm as its
    generation tool (what :func:`export_fmu` may replace)."""
    import zipfile

    if not zipfile.is_zipfile(path):
        return False
    try:
        with zipfile.ZipFile(path) as archive:
            info = archive.getinfo("modelDescription.xml")
            if info.file_size > 64 * 2**20:  # (a bounded read of a file that is not ours)
                return False
            with archive.open(info) as fh:
                head = fh.read(4096)
    except (KeyError, zipfile.BadZipFile, OSError, RuntimeError):
        return False
    return GENERATION_MARK in head


def export_fmu(config, out, fmi_version: int = 2, kinds=("cs", "me"), with_controller: bool = False,
               compiler: list | None = None) -> FmuExport:
    """Write the FMU of ``config`` to ``out`` (a ``.fmu`` file, written atomically).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
    out : path-like
        The FMU file; its stem is the model identifier (made a C identifier).
    fmi_version : {2, 3}
    kinds : tuple of {"cs", "me"}
        Co-simulation (embedded DOP853 with flexarm's tolerances and step rule) and/or model exchange.
    with_controller : bool
        Bundle the configuration's linear controller (continuous, or sampled: updated at its sample instants,
        time events in model exchange): the inputs are then the setpoints.
    compiler : list of str, optional
        The C compiler command (default :func:`find_compiler`).

    Raises
    ------
    TypeError
        ``config`` is not a RunConfig or ``out`` not a path.
    flexarm.errors.ParameterError
        ``out`` is a folder, a link or a file flexarm did not write; ``fmi_version`` or ``kinds`` out of range,
        ``with_controller`` not a bool.
    ExportRefused
        the configuration has something the FMU cannot represent.
    CompilerMissing
        no C compiler.
    """
    from .description import build_description, model_description
    from .sources import model_header, write_sources

    # (refused before the build: a folder as out was an IsADirectoryError after the compiler had run, a scenario's
    # name as config an AttributeError)
    require_config(config, "export_fmu(config, out)")
    if not isinstance(out, (str, os.PathLike)):
        raise TypeError(f"export_fmu(config, out): out must be the path of the FMU file to write, not "
                        f"{type(out).__name__} {out!r:.60}")
    if Path(out).is_dir() and not Path(out).is_symlink():
        raise ParameterError(f"out {str(out)!r} is an existing folder, not a file: give the FMU file's path, e.g. "
                             f"{str(Path(out) / (config.name + '.fmu'))!r}")
    # the messages name the keywords (``flexarm export fmu`` checks its --out first; its --fmi and --kind choices
    # never reach these checks)
    check_replaceable(out, "out", is_flexarm_fmu, "an FMU")  # (a user's file or link is never replaced)
    if fmi_version not in (2, 3) or isinstance(fmi_version, bool):
        raise ParameterError(f"fmi_version = {format_value(fmi_version)} is out of range: must be 2 or 3")
    given = kinds
    names = (kinds,) if isinstance(kinds, str) else tuple(kinds)  # ("cs": one kind, not "c" and "s")
    kinds = tuple(k for k in KINDS if k in names)
    if not kinds or any(k not in KINDS for k in names):  # (an unknown name beside a known one was dropped)
        raise ParameterError(f"kinds = {format_value(given)} is invalid: must name \"cs\", \"me\" or both, e.g. "
                             "kinds=(\"cs\", \"me\") or kinds=\"cs\"")
    if not isinstance(with_controller, (bool, np.bool_)):  # ("yes": int()'s ValueError deep in the C sources)
        raise ParameterError(f"with_controller = {format_value(with_controller)} is invalid: must be true or false")
    out = Path(out)
    fm = describe(config, with_controller=bool(with_controller))
    compiler = list(compiler) if compiler else find_compiler()
    identifier = _identifier(out)
    digest = hashlib.sha256((model_header(fm, "", kinds) + fm.eom_text + str(fmi_version)).encode()).hexdigest()
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    folder_name, suffix = platform_folder(fmi_version)
    with tempfile.TemporaryDirectory(prefix="flexarm-fmu-") as tmp:
        root = Path(tmp) / "fmu"
        src = root / "sources"
        compiled = write_sources(fm, src, guid, fmi_version, kinds)
        (root / "binaries" / folder_name).mkdir(parents=True)
        binary = root / "binaries" / folder_name / f"{identifier}{suffix}"
        command = _compile(compiler, src, compiled, binary)
        tool = f"flexarm {flexarm_version}"
        (root / "modelDescription.xml").write_text(
            model_description(fm, fmi_version, kinds, identifier, guid, compiled, tool), encoding="utf-8")
        if fmi_version == 3:
            (src / "buildDescription.xml").write_text(build_description(identifier, compiled), encoding="utf-8")
        (root / "documentation").mkdir()
        (root / "documentation" / "index.txt").write_text(
            f"flexarm {flexarm_version}: the configuration {fm.name!r} as an FMU (FMI {fmi_version}.0, "
            f"{' and '.join(kinds)}).\nBuilt with: {' '.join(command)}\nSee flexarm's docs/fmu.md.\n",
            encoding="utf-8")
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(f".{out.name}.{os.getpid()}.tmp")
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
                for path in sorted(root.rglob("*")):
                    if path.is_file():
                        z.write(path, path.relative_to(root).as_posix())
            os.replace(partial, out)
        finally:
            if partial.exists():
                partial.unlink()
    notes: tuple[str, ...] = ()
    if "cs" in kinds and config.solver.method != "DOP853":
        notes = (f"solver.method = {config.solver.method!r} is not exported: the co-simulation FMU integrates with its "
                 "embedded DOP853 (model exchange leaves the method to the importer's solver)",)
    if "cs" in kinds and with_controller:
        notes += _stiffness_note(config, fm)
    c = config.controller
    if not with_controller and (c.type != "servo" or c.sample_time is not None):  # (dropped without a word)
        chosen = f"controller.type = {c.type!r}" + ("" if c.sample_time is None else
                                                    f", controller.sample_time = {c.sample_time:g} s")
        alone = f"{chosen} is not exported: the FMU is the arm alone, its inputs the efforts F_c, T_c_theta, T_c_phi"
        refused = fm.bundle_refused  # (the check with_controller=True makes, on this configuration's controller)
        if refused is None:
            notes += (f"{alone} (bundle the controller: with_controller=True)",)
        else:
            notes += (f"{alone}; " + (refused.instead or f"the controller cannot be bundled ({refused.reason})"),)
    return FmuExport(out, fmi_version, kinds, identifier, command,
                     f"binaries/{folder_name}/{identifier}{suffix}", len(fm.variables), fm, notes)
