"""Build, cache and load the compiled closed loop for one generated equations module.

The closed loop is two artefacts, each compiled once and cached:

- the model's (once per model, feature set, toolchain and CPU; ``closed_loop_<eom stem>_<digest>``): the text of
  the generated equations ``eom_n{n}.py`` (as the string ``EOM_SOURCE``, verbatim, with its DOF and ELASTIC_ROW)
  followed by the kernel template (``_kernel_template.py``), from which numba compiles the C callbacks that hold
  the equations: the right-hand side ``rhs`` (equations, drives, Cholesky solve, controller; DOF a compile-time
  constant there) and ``energies`` (MODE_DERIVED's energy columns), and on first use its element parts
  (``modal_damping``);
- the kernel (once per template text with its feature groups, toolchain and CPU, shared by every model;
  ``closed_loop_kernel_<digest>``): the template with the Radau template appended and no equations
  (``EOM_SOURCE = None``), from which numba compiles ``kernel`` (DOP853's state machine, events, dense output,
  MODE_DERIVED, ...) and on first use the model-independent parts ``batch_advance`` and ``radau_advance``.  The
  kernel reads the model's size from CI[CI_DOF] and calls the model's callbacks through their addresses
  (``rhs_address``, CI[CI_ENERGIES]), so the second and later models of a process, a test suite or a user's
  cache compile only their equations.

The machine code (ELF object code) of each is stored beside its assembled source with a small JSON record of the
symbols (and the build's CPU seconds by part, ``build_split_cpu_s``).

Loading (every later process): the object code is loaded with llvmlite's MCJIT and called through ctypes —
numba itself is not imported, which saves most of a second of start-up per process (importing numba and
initialising its compiler cost ~0.7 s CPU; loading the two objects ~0.04 s).

The file names carry a digest of the equations (the model's artefact only), the template, the emitter and layout
modules, the numba, llvmlite, NumPy and Python versions and the CPU the code was compiled for: a changed equation,
kernel, toolchain or machine gives a new build, never a stale artefact.

Cache location: ``$FLEXARM_CACHE/v<version>/compiled`` (default ``~/.cache/flexarm/v<version>/compiled``);
``flexarm cache clear`` (:func:`flexarm.cache_inventory.clear`) (or ``rm -r`` of that folder) removes it.  If the folder cannot be written, a temporary
folder is used for this process (built again in every process then; removed when the process ends).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import hashlib
import importlib.util
import json
import os
import platform
import sys
import time
from contextlib import contextmanager
from functools import cache
from pathlib import Path
from types import BuiltinFunctionType, ModuleType

from . import _layout

HERE = Path(__file__).parent
TEMPLATE = HERE / "_kernel_template.py"
#: Templates appended to the kernel's (their functions are parts of it): the Radau IIA integrator.
APPENDED = (HERE / "_radau_template.py",)
#: Sources whose text determines the machine code besides the equations (part of the digest).
KERNEL_SOURCES = (TEMPLATE, HERE / "_intrinsics.py", HERE / "_layout.py")
#: The layout's constants (its upper-case names), which every :class:`Kernel` carries as attributes.
_LAYOUT_CONSTANTS = {name: value for name, value in vars(_layout).items() if name.isupper()}
#: LLVM optimisation level of each compiled function; the answers do not depend on it (no fastmath).  O2 builds
#: with ~40 % less LLVM time than numba's default O3 and runs as fast (O1: ~4 % slower RHS); measured in
#: docs/performance.md "Cache".
OPTIMISATION_LEVEL = {"rhs": 2, "energies": 2, "kernel": 2, "modal_damping": 2, "batch_advance": 2,
                      "radau_advance": 2}
#: LLVM's (loop, SLP) vectorisers per function: the kernel's passes over the state vectorise (3.4 % fewer
#: instructions in the base run); the right-hand side's straight-line code gains < 1 % from them, and they cost
#: ~0.5 s CPU of LLVM per build (docs/performance.md "Cache").
VECTORIZE = {"rhs": (False, False), "energies": (False, False), "kernel": (True, False), "modal_damping": (False, False),
             "batch_advance": (False, False), "radau_advance": (False, False)}
#: Rough CPU seconds of building a model's own artefact (its equations: rhs, energies) on the project's machine:
#: a + b × (kB of generated equations), ((a, b) with every feature group, (a, b) with none); measured 2026-12-24
#: (load 3-5), without the extended group: n = 2 (32 kB) 2.5-2.9 s, n = 3 (55 kB) 3.1-3.8 s, case 1 n1 = n2 = 2
#: (178 kB) 7.4-9.2 s; with it: n = 2 5.4 s, n = 3 5.4-6.2 s (docs/performance.md "Cache"); for the message only.
BUILD_ESTIMATE_S = ((3.0, 0.04), (1.5, 0.04))
#: Rough CPU seconds of building the kernel every model shares (once per template, toolchain and CPU), for the
#: message only: (with every feature group, with none); measured 2026-12-24 (load 3-5): 7.7-8.4 s, 4.8-5.7 s.
KERNEL_ESTIMATE_S = (7.0, 5.0)
#: Rough CPU seconds of building one part (the template's PARTS, e.g. modal damping), for the message only.
PART_ESTIMATE_S = {"radau_advance": 12.0}  # (a part not named: 2 s); Radau's measured 13-16 s under load 15-20
#: Entry points of the kernel: name -> ctypes prototype (see KERNEL_SIGNATURE / RHS_SIGNATURE in the template).
_PROTOTYPES = {
    "kernel": ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, *[ctypes.c_void_p] * 6, ctypes.c_int64,
                               ctypes.c_void_p, ctypes.c_double, ctypes.c_int64, ctypes.c_int64),
}


_AVAILABLE: list = []  # numba_available's answer, once per process


def numba_available() -> bool:
    """Whether the compiled path can be used: numba and llvmlite are installed (neither is imported here).  The
    answer is looked up once per process: each look-up walks sys.path (~1 ms, twice per run before)."""
    if not _AVAILABLE:
        _AVAILABLE.append(importlib.util.find_spec("numba") is not None
                          and importlib.util.find_spec("llvmlite") is not None)
    return _AVAILABLE[0]


def cache_dir() -> Path:
    """Folder of the compiled artefacts (assembled sources, object code, records):
    :func:`flexarm.provenance.compiled_folder`."""
    from ..provenance import compiled_folder

    return compiled_folder()


def forget_loaded() -> None:
    """Forget the kernels this process loaded (the next use loads or builds them again)."""
    _kernel_from_file.cache_clear()
    _ADDRESSES.clear()


# ---------------------------------------------------------------------------------------------- llvmlite
@cache
def _llvm():
    """llvmlite.binding, initialised, with the shim module of the numba helpers the object code refers to."""
    import llvmlite.binding as llvm

    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    return llvm


#: numba's C helpers that a cfunc's object code calls (numba defines them in its _helperlib extension, whose
#: symbols are not exported): the same functions in LLVM IR, so that loading needs no numba.  The GIL pair is
#: only used on a C callback's error path (the kernel raises nothing); nextafter is the C library's.  NRT_Free
#: (numba's runtime) appears in a callback wrapper whose body can raise (case 1's generated code lowered by
#: numba): it frees a dynamically allocated exception record, which this code never allocates (no NRT_Allocate
#: in it), so the C library's free stands in and loading still needs no numba.
_SHIM_IR = """
declare i32 @PyGILState_Ensure()
declare void @free(ptr)
define void @NRT_Free(ptr %p) {
  call void @free(ptr %p)
  ret void
}
declare void @PyGILState_Release(i32)
declare double @nextafter(double, double)
define void @numba_gil_ensure(ptr %state) {
  %v = call i32 @PyGILState_Ensure()
  store i32 %v, ptr %state
  ret void
}
define void @numba_gil_release(ptr %state) {
  %v = load i32, ptr %state
  call void @PyGILState_Release(i32 %v)
  ret void
}
define double @numba_nextafter(double %a, double %b) {
  %v = call double @nextafter(double %a, double %b)
  ret double %v
}
"""
_SHIM_SYMBOLS = ("numba_gil_ensure", "numba_gil_release", "numba_nextafter", "NRT_Free")


def _undefined_symbols(code: bytes) -> list[str]:
    """Names of the undefined symbols of an ELF64 little-endian object (the .o numba produces on Linux)."""
    import struct

    if code[:4] != b"\x7fELF" or code[4] != 2 or code[5] != 1:
        return []
    shoff, = struct.unpack_from("<Q", code, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", code, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", code, shoff + i * shentsize) for i in range(shnum)]
    names = []
    for _, kind, _, _, offset, size, link, _, _, entsize in sections:
        if kind != 2:  # SHT_SYMTAB
            continue
        strtab = sections[link][4]
        for k in range(size // entsize):
            name_off, _, _, shndx, _, _ = struct.unpack_from("<IBBHQQ", code, offset + k * entsize)
            if shndx == 0 and name_off:  # SHN_UNDEF
                end = code.index(b"\0", strtab + name_off)
                names.append(code[strtab + name_off : end].decode())
    return names


def _resolve(names) -> None:
    """Give MCJIT the address of each symbol the object code needs (the process's libpython, libc, libm)."""
    llvm = _llvm()
    process = ctypes.CDLL(None)
    libm = ctypes.util.find_library("m")
    libraries = [process] + ([ctypes.CDLL(libm)] if libm else [])
    for name in names:
        if name in _SHIM_SYMBOLS or llvm.address_of_symbol(name):
            continue
        for lib in libraries:
            try:
                llvm.add_symbol(name, ctypes.addressof(ctypes.c_char.in_dll(lib, name)))
                break
            except ValueError:
                continue
        else:
            address = _numba_helper(name)
            if address is None:
                raise RuntimeError(f"compiled kernel: symbol {name!r} of the object code not found in this process")
            llvm.add_symbol(name, address)


def _numba_helper(name: str):
    """Address of one of numba's C helpers (``numba_<name>`` of its _helperlib), or None.

    Code with a raise path that numba lowers itself (case 1's generated equations) refers to numba's exception
    helpers (numba_do_raise, numba_unpickle, ...); only such a kernel imports numba to load them (~0.5 s).
    """
    if not name.startswith("numba_"):
        return None
    try:
        from numba import _helperlib
    except ImportError:  # pragma: no cover - the artefact was built with numba; loading it elsewhere needs it
        return None
    return _helperlib.c_helpers.get(name[len("numba_"):])


_ENGINES = []  # the execution engines of loaded kernels: their machine code lives as long as they do


def _load_objects(objects: dict, undefined) -> dict:
    """Load ``{name: (object code, symbol)}`` into a new MCJIT engine; ``{name: address}``."""
    llvm = _llvm()
    names = set(undefined)
    for code, _ in objects.values():
        names.update(_undefined_symbols(code))
    _resolve(sorted(names))
    target = llvm.Target.from_default_triple()
    tm = target.create_target_machine(cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten())
    shim = llvm.parse_assembly(_SHIM_IR)
    shim.triple = llvm.get_process_triple()
    engine = llvm.create_mcjit_compiler(shim, tm)
    for code, _ in objects.values():
        engine.add_object_file(llvm.ObjectFileRef.from_data(code))
    engine.finalize_object()
    _ENGINES.append(engine)
    addresses = {name: engine.get_function_address(symbol) for name, (_, symbol) in objects.items()}
    missing = [name for name, a in addresses.items() if not a]
    if missing:
        raise RuntimeError(f"compiled kernel: symbols {missing} not found in the object code")
    return addresses


def target_cpu() -> str:
    """What numba compiles for, ``name|features``: the host CPU and its features, or NUMBA_CPU_NAME and
    NUMBA_CPU_FEATURES, resolved as numba resolves them (numba.core.config): ``NUMBA_CPU_NAME=generic``
    without NUMBA_CPU_FEATURES compiles with no optional feature (``generic|``), not with the host's; an
    ``NUMBA_ENABLE_AVX`` setting is part of it.  Part of every artefact's digest, so a generic build and a
    host build never share a file."""
    llvm = _llvm()
    name = os.environ.get("NUMBA_CPU_NAME")
    features = os.environ.get("NUMBA_CPU_FEATURES")
    if features is None:
        features = "" if str(name).lower() == "generic" else llvm.get_host_cpu_features().flatten()
    avx = os.environ.get("NUMBA_ENABLE_AVX")
    return f"{llvm.get_host_cpu_name() if name is None else name}|{features}" + ("" if avx is None else f"|avx={avx}")


# ---------------------------------------------------------------------------------------------- building
def _toolchain() -> str:
    import numpy

    def version(name):
        try:
            from importlib.metadata import version as v

            return v(name)
        except Exception:  # noqa: BLE001 (not installed as a distribution: still part of the key)
            return "?"

    # the optimisation levels the build uses: the table's, or the user's NUMBA_OPT for every function
    # (_optimisation_level); the answers are the same at every level (no fast-math), the machine code is not
    user = os.environ.get("NUMBA_OPT")
    levels = f"O{sorted(OPTIMISATION_LEVEL.items())}" if user is None else f"O{user!r} (NUMBA_OPT)"
    return (f"numba {version('numba')}|llvmlite {version('llvmlite')}|numpy {numpy.__version__}|{sys.version}|"
            f"{platform.machine()}|{target_cpu()}|{levels}|{sorted(VECTORIZE.items())}")


#: The template's feature groups: code that only some runs need, kept in a kernel only when its run needs it
#: (the lines between ``# <name>`` and ``# </name>``; ``#| code`` lines are the code of a kernel without it).
#: "extended": event witnesses other than the validity checks' (linear, condition), a sampled controller's
#: updates in the kernel, friction screws, rigid stops, prescribed motions, a partition that follows the drives'
#: modes, negative added inertia, force elements.  A kernel without it (the report's loops: the base run) compiles
#: a fifth less template (30-45 % less build CPU); flexarm.compiled.loop.required_features says which a run needs.
FEATURES = ("extended",)
#: Every feature: the kernel a run gets when it is not asked which it needs, and the one whose text its parts
#: (PARTS: modal damping, Radau, the batched advance) are built from (one build of a part serves every variant).
ALL_FEATURES = frozenset(FEATURES)


def select_features(template: str, features) -> str:
    """The template text with the feature groups ``features`` kept and the others taken out (see FEATURES): a
    line ``# <name>`` begins group ``name``, ``# </name>`` ends it; a line ``#| code`` stands for ``code`` in a
    kernel without the group it is in front of (``#| `` removed, the indentation kept) and is dropped otherwise.
    Marker lines are dropped, so the text with every feature is the template's code, line for line."""
    unknown = set(features) - ALL_FEATURES
    if unknown:
        raise ValueError(f"kernel features {sorted(unknown)}: known are {list(FEATURES)}")
    out, stack = [], []
    for line in template.splitlines(keepends=True):
        stripped = line.strip()
        if stripped.startswith("# <") and stripped.endswith(">") and stripped[3:-1].strip("/") in ALL_FEATURES:
            name = stripped[3:-1]
            if name.startswith("/"):
                if not stack or stack[-1] != name[1:]:
                    raise ValueError(f"kernel template: {stripped!r} closes no open group")
                stack.pop()
            else:
                stack.append(name)
            continue
        kept = all(name in features for name in stack)
        if stripped.startswith("#| ") or stripped == "#|":
            # the alternative of a group that is left out: the code of a kernel without the groups around it
            if not all(name in features for name in stack[:-1]) or stack[-1:] and stack[-1] in features:
                continue
            if not stack:
                raise ValueError("kernel template: a '#| ' line outside a feature group")
            indent = line[: len(line) - len(line.lstrip())]
            out.append(indent + line.lstrip()[3:])
            continue
        if kept:
            out.append(line)
    if stack:
        raise ValueError(f"kernel template: feature group {stack[-1]!r} is not closed")
    return "".join(out)


def assemble(eom_text: str, what: str, features=ALL_FEATURES) -> tuple[str, str]:
    """(module text, digest) of the model's own artefact for the generated equations ``eom_text`` (``what``:
    :func:`describe_equations`) with the template's feature groups ``features`` (FEATURES): the equations
    (EOM_SOURCE, DOF, ELASTIC_ROW) and the template, from which its callbacks (:data:`_layout.MODEL_FUNCTIONS`, the
    element parts) are compiled; the features are part of the text (FEATURES in its header), so of the digest."""
    features = frozenset(features)
    header = (
        f"# Compiled closed loop for {what}, ASSEMBLED by flexarm.compiled.build; do not edit.\n"
        "# EOM_SOURCE: the generated equations, verbatim (emitted as LLVM IR by flexarm.compiled._intrinsics).\n"
        "# The model's callbacks (rhs, energies, its element parts) are compiled from this text; the kernel that\n"
        "# calls them is every model's (closed_loop_kernel_<digest>, assemble_kernel).\n"
        f"EOM_SOURCE = {eom_text!r}\n"
        f"FEATURES = {tuple(sorted(features))!r}  # the template's feature groups this module has\n"
        f"DOF = {_dof_of(eom_text)}\n"
        f"ELASTIC_ROW = {_elastic_row_of(eom_text)}  # row of generalized_forces that is the elastic force (-1: none)\n\n"
    )
    return _with_digest(header + _template_text(features, ()))


def assemble_kernel(features=ALL_FEATURES) -> tuple[str, str]:
    """(module text, digest) of the kernel every model shares, with the template's feature groups ``features``:
    the template and the appended ones (APPENDED: Radau) without equations (``EOM_SOURCE = None``; no DOF, which
    the kernel reads from CI[CI_DOF]), from which ``kernel`` and the parts in :data:`_layout.OTHER_PARTS` are
    compiled.  Its digest is of the template texts, the emitter and layout modules and the toolchain only."""
    features = frozenset(features)
    header = (
        "# The closed loop's kernel shared by every model, ASSEMBLED by flexarm.compiled.build; do not edit.\n"
        "# No equations: each model's right-hand side and energies are compiled in its own module and called\n"
        "# through their addresses (rhs_address, CI[CI_ENERGIES]); the model's size is CI[CI_DOF].\n"
        "EOM_SOURCE = None\n"
        f"FEATURES = {tuple(sorted(features))!r}  # the template's feature groups this kernel has\n"
        "ELASTIC_ROW = -1  # (no equations)\n\n"
    )
    return _with_digest(header + _template_text(features, APPENDED))


def _template_text(features, appended) -> str:
    return ("# " + "-" * 70 + " kernel (flexarm/compiled/_kernel_template.py)\n"
            + select_features(TEMPLATE.read_text(encoding="utf-8"), features) + "".join(
                f"\n\n# {'-' * 70} appended: flexarm/compiled/{p.name}\n" + p.read_text(encoding="utf-8")
                for p in appended))


def _with_digest(text: str) -> tuple[str, str]:
    extra = "".join(p.read_text(encoding="utf-8") for p in KERNEL_SOURCES[1:])
    return text, hashlib.sha256((text + extra + _toolchain()).encode("utf-8")).hexdigest()[:16]


def _module_constants(eom_text: str):
    """The constants of a generated equations module's text (its top-level lines ``NAME = <literal>``: DOF,
    N_MODES, CASE, FORCE_TERMS, ...) as attributes, without executing the module."""
    import ast
    import re
    from types import SimpleNamespace

    found = {}
    for name, value in re.findall(r"^([A-Z][A-Z0-9_]*) = (.+)$", eom_text, re.MULTILINE):
        try:
            found[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError):  # not a one-line literal
            continue
    return SimpleNamespace(**found)


def _elastic_row_of(eom_text: str) -> int:
    """Index of ``"elastic"`` in the generated module's FORCE_TERMS, or -1."""
    terms = tuple(getattr(_module_constants(eom_text), "FORCE_TERMS", ()))
    return terms.index("elastic") if "elastic" in terms else -1


def _dof_of(eom_text: str) -> int:
    """The DOF constant of a generated equations module's text (a line ``DOF = <int>``)."""
    dof = getattr(_module_constants(eom_text), "DOF", None)
    if not isinstance(dof, int):
        raise ValueError("the generated equations module has no DOF constant")
    return dof


@contextmanager
def _optimisation_level(name: str):
    """numba's LLVM optimisation level while function ``name`` is built (unless the user set NUMBA_OPT)."""
    from numba.core import config

    saved = config.OPT, config.LOOP_VECTORIZE, config.SLP_VECTORIZE
    if "NUMBA_OPT" not in os.environ:
        config.OPT = type(saved[0])(OPTIMISATION_LEVEL[name])
    config.LOOP_VECTORIZE, config.SLP_VECTORIZE = VECTORIZE[name]
    try:
        yield
    finally:
        config.OPT, config.LOOP_VECTORIZE, config.SLP_VECTORIZE = saved


#: numba releases (major, minor) whose front end :func:`_front_end_shortcuts` was checked against: the same LLVM IR
#: with and without them (tests/test_compiled_build_shortcuts.py). They patch numba's internals during a build, so
#: a release not listed here builds without them until it is checked and added.
SHORTCUT_NUMBA_RELEASES = {(0, 68)}


@contextmanager
def _front_end_shortcuts():
    """Two shortcuts through numba's Python front end while a kernel is built, each on work whose answer is known
    to be the same, so the machine code is byte for byte the same with and without them (checked with
    benchmarks/cold_first_run.py, which compares the object code of two trees):

    - the signature of a call on scalars and raw pointers (``a + b`` on two float64, ``W[i]`` on a float64
      pointer) is resolved once per build: numba resolves every such call again by trying each template
      registered for the operator in turn (NumPy's ufunc-loop matching among them), ~0.3 ms each, and the
      kernel and right-hand side make ~7000 of them with ~200 distinct signatures; resolving a call on these
      types is a pure function of the function type and the argument types (a failure is not memoised);
    - a source location (``numba.core.ir.Loc``) is not deep-copied when the IR of an inlined helper is copied (at
      each call site, twice): a location is a value that nothing changes but the cache of its file's source
      lines, and copying that cache (the whole assembled kernel, ~1700 lines) was most of each copy;
    - the type of a builtin function used as a value (``operator.add``, ``math.isfinite``, ``abs``: every operator
      of the code is looked up so, ~7000 times) is resolved once per build: numba first tries ``typeof`` on it,
      which fails with a formatted message, then finds its registered type, ~40 us each;
    - the messages numba formats for the candidates it tries and discards (~10 000 per build) are not coloured
      through colorama's terminal wrappers (~17 us each; numba colours them when colorama is installed).

    And one import it does not need: numba's first compilation in a process loads its NumPy implementations,
    whose module asks once whether a BLAS is there by importing ``scipy.linalg.cython_blas`` (SciPy's linear
    algebra and, through SciPy's array-API layer, ``numpy.f2py``: ~0.3 s CPU, 540 modules, in a process that
    needs none of them).  While a kernel is built that question is answered from whether SciPy is installed
    (a requirement of flexarm), without importing it: the answer numba would get.  numba's linear algebra
    itself checks for SciPy again when code uses it.

    numba's own functions are restored after the build; on a numba release outside
    :data:`SHORTCUT_NUMBA_RELEASES` (whose internals they were checked against, tests/test_compiled_build_shortcuts.py)
    or if its layout is not the expected one, it builds without the shortcuts (slower, the same code)."""
    import numba

    if tuple(int(p) for p in numba.__version__.split(".")[:2]) not in SHORTCUT_NUMBA_RELEASES:
        yield
        return
    try:
        from numba.core import errors, ir, types
        from numba.core.types import functions
        from numba.core.typing import context as typing_context
    except ImportError:  # pragma: no cover - numba's layout changed: build without the shortcuts
        yield
        return
    simple = (types.Integer, types.Float, types.Boolean, types.CPointer)
    original = functions.BaseFunction.get_call_type
    memo: dict = {}

    def get_call_type(self, context, args, kws):
        if kws or not all(isinstance(a, simple) for a in args):
            return original(self, context, args, kws)
        key = (self, context, args)
        sig = memo.get(key)
        if sig is None:
            sig = original(self, context, args, kws)
            if sig is not None:
                memo[key] = sig
        return sig

    resolve_value_type = typing_context.BaseContext.resolve_value_type
    value_types: dict = {}

    def resolve_builtin_value_type(self, val):
        if type(val) is not BuiltinFunctionType:
            return resolve_value_type(self, val)
        key = (self, val)
        ty = value_types.get(key)
        if ty is None:
            ty = value_types[key] = resolve_value_type(self, val)  # (an error propagates, not memoised)
        return ty

    highlight = getattr(errors, "HighlightColorScheme", None)  # (absent without colorama)
    markup = vars(highlight).get("_markup") if highlight is not None else None
    had_copy = "__deepcopy__" in vars(ir.Loc)
    functions.BaseFunction.get_call_type = get_call_type
    typing_context.BaseContext.resolve_value_type = resolve_builtin_value_type
    if markup is not None:
        highlight._markup = lambda self, msg, color=None, style=None: msg
    if not had_copy:
        ir.Loc.__deepcopy__ = lambda self, memo: self
    blas_probe = None
    if "numba.np.arraymath" not in sys.modules:  # (its import asks, once per process)
        try:
            from numba.np import linalg
        except ImportError:  # pragma: no cover - numba's layout changed
            linalg = None
        blas_probe = getattr(linalg, "ensure_blas", None)
        if blas_probe is not None:
            scipy_installed = importlib.util.find_spec("scipy") is not None

            def ensure_blas():
                if not scipy_installed:
                    raise ImportError("scipy 0.16+ is required for linear algebra")

            linalg.ensure_blas = ensure_blas
    try:
        yield
    finally:
        functions.BaseFunction.get_call_type = original
        typing_context.BaseContext.resolve_value_type = resolve_value_type
        if markup is not None:
            highlight._markup = markup
        if not had_copy:
            del ir.Loc.__deepcopy__
        if blas_probe is not None:
            linalg.ensure_blas = blas_probe


def _build(path: Path, text: str, message: str | None, names=("rhs", "energies"), stream=None):
    """Compile the C callbacks ``names`` of the assembled module ``text`` (written to ``path``); ({name: (object
    code, symbol)}, the external symbols the code declares).  ``message`` is printed first (what is compiled)."""
    from ..fileio import atomic_write_text

    if message is not None:  # (None: announced with the build before it)
        print(message, file=stream or sys.stderr)
    if not path.exists():
        atomic_write_text(path, text)
    c0 = time.process_time()
    import numba  # noqa: F401

    c1 = time.process_time()
    name = f"flexarm_compiled_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    writes, sys.dont_write_bytecode = sys.dont_write_bytecode, True  # its bytecode would never be read again
    try:
        spec.loader.exec_module(module)
    finally:
        sys.dont_write_bytecode = writes
    c2 = time.process_time()
    module.BUILD_CPU_S.clear()
    with _front_end_shortcuts():
        result = module.compile_objects(_optimisation_level, names)
    _BUILD_SPLIT.clear()
    _BUILD_SPLIT.update({"import numba": c1 - c0, "template": c2 - c1, **module.BUILD_CPU_S})
    return result


_BUILD_SPLIT: dict = {}  # CPU seconds of the last build's parts (recorded with its artefacts)


class Kernel:
    """A loaded compiled closed loop for one generated equations module: the model's own artefact (its right-hand
    side and energies) and the kernel every model shares, which calls them through their addresses.

    Attributes
    ----------
    kernel : ctypes function
        ``kernel(mode, W, IW, CF, CI, S, grid, ngrid, out, t_arg, n_arg, rhs_address) -> code`` on raw data
        pointers (see ``_kernel_template.py``); shared by every model (the same machine code for all).
    rhs_address : int
        Address of the model's compiled right-hand side, passed to ``kernel``.
    energies_address : int
        Address of the model's compiled energies (MODE_DERIVED), given to ``kernel`` in CI[CI_ENERGIES].
    path : pathlib.Path
        The model's assembled source in the artefact cache (its object code and record are beside it).
    kernel_path : pathlib.Path
        The shared kernel's assembled source (``closed_loop_kernel_<digest>.py``; object code, record beside it).
    built_s, load_s : float
        CPU seconds this process spent building (0 if loaded from the cache) and loading the machine code of both
        (parts included, see :meth:`part`).

    The layout constants of :mod:`flexarm.compiled._layout` are attributes too (``k.CI_NX``, ``k.MODE_RHS``).
    """

    def __init__(self, addresses: dict, path: Path, built_s: float, load_s: float, text: str = "", what: str = "",
                 features=ALL_FEATURES, part_source: tuple | None = None, kernel_path: Path | None = None,
                 kernel_part_source: tuple | None = None):
        # the layout's constants as instance attributes: read ~40 times per step of the hybrid driver, where
        # __getattr__'s fallback (after the failed ordinary lookup) costs ~0.6 us a read, an attribute ~0.06
        self.__dict__.update(_LAYOUT_CONSTANTS)
        self.kernel = _PROTOTYPES["kernel"](addresses["kernel"])
        self.rhs_address = int(addresses["rhs"])
        self.energies_address = int(addresses["energies"])
        self.path = path
        self.kernel_path = kernel_path or path
        self.built_s = built_s
        self.load_s = load_s
        #: The template's feature groups this kernel has (:data:`FEATURES`).
        self.features = frozenset(features)
        self._text, self._what = text, what
        # (path, text) of the model's module and of the shared kernel's with every feature: the parts are built
        # from them, once for every variant (the element parts from the model's, the others from the kernel's)
        self._part_source = part_source or (path, text)
        self._kernel_part_source = kernel_part_source or self._part_source
        self._parts: dict = {}

    def part(self, name: str) -> int:
        """Address of the part ``name`` of this kernel (one of the template's PARTS, e.g. ``"modal_damping"``):
        a C callback that only some runs need, loaded from the artefact cache or, on its first use with this
        toolchain and CPU (and this model, for an element's part), compiled (a few seconds) and cached beside the
        model's artefact (an element part, :data:`_layout.ELEMENT_PARTS`: it calls the equations) or the shared
        kernel's (:data:`_layout.OTHER_PARTS`: one build for every model)."""
        if name not in self._parts:
            shared = name in _layout.OTHER_PARTS
            if name not in _layout.ELEMENT_PARTS.values() and not shared:
                raise ValueError(f"no kernel part {name!r}")
            source, text = self._kernel_part_source if shared else self._part_source
            path = source.with_name(f"{source.stem}+{name}{source.suffix}")
            use = "first run that uses it with any model" if shared else "first run that uses it"
            message = (f"flexarm: compiling the {name.replace('_', ' ')} part of the closed loop "
                       f"{'every model shares' if shared else 'for ' + self._what} with numba ({use}; about "
                       f"{PART_ESTIMATE_S.get(name, 2.0):.0f} s of CPU, once; {{where}})")
            addresses, built, loaded, _ = _load_or_build(path, text, message, (name,), source=source)
            self.built_s += built
            self.load_s += loaded
            self._parts[name] = int(addresses[name])
        return self._parts[name]

    @property
    def record(self) -> dict:
        """The model's artefact record (symbols, toolchain, build CPU seconds and their split by part)."""
        return _read_record(self.path)

    @property
    def kernel_record(self) -> dict:
        """The shared kernel's artefact record (as :attr:`record`)."""
        return _read_record(self.kernel_path)

    def __getattr__(self, name):  # (a name of the layout that is not a constant)
        return getattr(_layout, name)


def _read_record(path: Path) -> dict:
    try:
        return json.loads(_record_path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _record_path(path: Path) -> Path:
    return path.with_suffix(".json")


def is_cached(eom: ModuleType, features=ALL_FEATURES) -> bool:
    """Whether the artefact cache holds the machine code of the closed loop for ``eom`` with the template's
    feature groups ``features``, the model's and the shared kernel's (no build needed)."""
    model, kernel = _artefact_paths(Path(eom.__file__).stem, Path(eom.__file__).read_text(encoding="utf-8"),
                                    describe_equations(eom), features)
    return _record_path(model[0]).is_file() and _record_path(kernel[0]).is_file()


def _artefact_paths(stem: str, eom_text: str, what: str, features=ALL_FEATURES):
    """((path, text) of the model's artefact, (path, text) of the shared kernel's) in the cache, for the generated
    equations ``eom_text`` of module ``stem`` with the feature groups ``features``."""
    text, digest = assemble(eom_text, what, features)
    kernel_text, kernel_digest = assemble_kernel(features)
    return ((cache_dir() / f"closed_loop_{stem}_{digest}.py", text),
            (cache_dir() / f"closed_loop_kernel_{kernel_digest}.py", kernel_text))


def _read_artefacts(path: Path):
    """({name: (object code, symbol)}, undefined symbols) from the cache, or None."""
    try:
        record = json.loads(_record_path(path).read_text(encoding="utf-8"))
        return ({name: (path.with_suffix(f".{name}.o").read_bytes(), symbol)
                 for name, symbol in record["symbols"].items()}, record.get("undefined", []))
    except (OSError, ValueError, KeyError):
        return None


def _write_artefacts(path: Path, objects: dict, undefined, built_s: float) -> None:
    from ..fileio import atomic_write_text

    for name, (code, _) in objects.items():
        target = path.with_suffix(f".{name}.o")
        tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        tmp.write_bytes(code)
        os.replace(tmp, target)
    record = {"symbols": {name: symbol for name, (_, symbol) in objects.items()}, "toolchain": _toolchain(),
              "undefined": sorted(set(undefined)),
              "build_cpu_s": round(built_s, 2), "build_split_cpu_s": {k: round(v, 3) for k, v in _BUILD_SPLIT.items()},
              "built_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    atomic_write_text(_record_path(path), json.dumps(record, indent=1) + "\n")  # last: marks the build complete


def describe_equations(eom) -> str:
    """What a generated equations module is, for messages (``n = 2 modes``, ``case 1, n1 = 2, n2 = 2 modes``)."""
    if getattr(eom, "DESCRIPTION", None):  # a plant's own equations (the two-mass model)
        return str(eom.DESCRIPTION)
    if getattr(eom, "CASE", 2) == 1:
        return f"case 1, n1 = {eom.N_MODES_BEAM1}, n2 = {eom.N_MODES_BEAM2} modes"
    return f"n = {getattr(eom, 'N_MODES', '?')} modes"


def kernel_for(eom: ModuleType, features=ALL_FEATURES) -> Kernel:
    """The loaded compiled closed loop for the generated equations module ``eom`` (any model whose generated
    module has the functions mass_matrix, inertial_forces, generalized_forces, energies and the constants DOF,
    PARAMETERS, FORCE_TERMS, ENERGY_TERMS, e.g. case 1's) with the template's feature groups ``features``
    (:data:`FEATURES`; default all): loaded from the artefact cache, or built once and cached.  One kernel per
    generated file, features and process (the modules may be imported more than once)."""
    return _kernel_from_file(str(Path(eom.__file__).resolve()), describe_equations(eom), frozenset(features))


#: Kernels this process loaded from the artefact cache and built (a sweep's workers must build none).
_STATS = {"loaded": 0, "built": 0}


def _reset_stats_in_child() -> None:
    # a forked process inherits its parent's kernels: it neither loaded nor built them itself
    _STATS.update(loaded=0, built=0)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_reset_stats_in_child)
_LOADED: list = []  # the kernels (assembled sources) and parts (<stem>+<part>.py) this process loaded or built


def kernel_stats() -> dict:
    """``{"loaded": artefacts loaded from the artefact cache, "built": artefacts compiled}`` by this process, each
    once: a closed loop's two (the model's equations and the kernel every model shares, so a second model counts
    one, its equations) and its parts (:meth:`Kernel.part`) (a forked process inherits its parent's kernels and
    counts neither)."""
    return dict(_STATS)


def artefact_files() -> list:
    """``(name, bytes, mtime)`` of every artefact of the kernels this process has loaded or built (record,
    object code, assembled source), to install them in another cache (:func:`install_artefacts`)."""
    out = []
    for path in _LOADED:
        for f in sorted(path.parent.glob(path.stem + ".*")):
            out.append((f.name, f.read_bytes(), f.stat().st_mtime))
    return out


def install_artefacts(files) -> int:
    """Write artefacts of :func:`artefact_files` into this process's cache where they are missing (the record
    last, so that a kernel is complete or absent); returns how many files were written."""
    from ..fileio import atomic_write_bytes

    root = cache_dir()
    written = 0
    records = [f for f in files if f[0].endswith(".json")]
    for name, data, _ in [f for f in files if not f[0].endswith(".json")] + records:
        stem = name.split(".", 1)[0]
        if (root / f"{stem}.json").is_file():
            continue  # this process has (or built) this kernel already
        atomic_write_bytes(root / name, data)
        written += 1
    return written


@cache
def _kernel_from_file(eom_path: str, what: str, features=ALL_FEATURES) -> Kernel:
    eom_file = Path(eom_path)
    eom_text = eom_file.read_text(encoding="utf-8")
    (path, text), (kernel_path, kernel_text) = _artefact_paths(eom_file.stem, eom_text, what, features)
    full, kernel_full = ((path, text), (kernel_path, kernel_text)) if features == ALL_FEATURES else _artefact_paths(
        eom_file.stem, eom_text, what)
    variant = 0 if features == ALL_FEATURES else 1
    equations_s = BUILD_ESTIMATE_S[variant][0] + BUILD_ESTIMATE_S[variant][1] * len(eom_text) / 1000
    kernel_s = KERNEL_ESTIMATE_S[variant]
    kernel_missing = not _record_path(kernel_path).is_file()
    # one shared kernel per feature variant (FEATURES), so the message says which: a physical-preset run after
    # the base run compiles the other one
    shared = ("the kernel shared by every run with extended features (force elements, sampled control, friction "
              "screws, ...)" if features == ALL_FEATURES else "the kernel shared by every run without extended "
              "features (the report's loops)")
    if kernel_missing:
        message = (f"flexarm: compiling the closed loop for {what} with numba (first use of this model, numba "
                   f"version and CPU; about {equations_s + kernel_s:.0f} s of CPU, once: {equations_s:.0f} s its "
                   f"equations, {kernel_s:.0f} s {shared}; {{where}})")
    else:
        message = (f"flexarm: compiling the closed loop for {what} with numba (first use of this model; only its "
                   f"equations: {shared} is compiled already; about {equations_s:.0f} s of "
                   "CPU, once; {where})")
    built_before = _STATS["built"]
    addresses, built, loaded, path = _load_or_build(path, text, message, _layout.MODEL_FUNCTIONS)
    # the kernel's build was announced with the model's (unless another process built the model meanwhile)
    said = kernel_missing and _STATS["built"] > built_before
    kernel_message = None if said else (
        f"flexarm: compiling {shared}, with numba (first use of this "
        f"flexarm, numba version and CPU; about {kernel_s:.0f} s of CPU, once; {{where}})")
    shared, kernel_built, kernel_loaded, kernel_path = _load_or_build(kernel_path, kernel_text, kernel_message,
                                                                      ("kernel",))
    # (a private folder's path if the cache cannot be written: the parts are built there too)
    part_source = (path.with_name(full[0].name), full[1])
    kernel_part_source = (kernel_path.with_name(kernel_full[0].name), kernel_full[1])
    return Kernel({**addresses, **shared}, path, built + kernel_built, loaded + kernel_loaded, text, what, features,
                  part_source, kernel_path, kernel_part_source)


def _load_or_build(artefacts: Path, text: str, message: str | None, names, source: Path | None = None):
    """Load the C callbacks ``names`` whose record is ``artefacts`` (its ``.json``; object code beside it), or
    build them from the assembled kernel ``text`` at ``source`` and cache them: ({name: address}, CPU seconds
    built, CPU seconds loading, the artefacts' path: a private temporary folder's if the cache is read-only).
    ``source`` defaults to ``artefacts`` (a model's or the shared kernel's module is its own artefact); a
    kernel part (:meth:`Kernel.part`) is built from the module of the kernel it belongs to.
    ``{where}`` in ``message`` becomes where the build is kept: "cached in FOLDER", or why it is not.  Artefacts
    this process has loaded already (the shared kernel and its parts, for a second model) are not loaded again:
    (their addresses, 0, 0, their path)."""
    known = _ADDRESSES.get(str(artefacts))
    if known is not None and set(names) <= set(known[0]):
        return known[0], 0.0, 0.0, known[1]
    requested = artefacts
    cached = _read_artefacts(artefacts)
    built = 0.0
    if cached is None:
        with _build_lock(artefacts):
            cached = _read_artefacts(artefacts)  # built by another process while this one waited for the lock
            if cached is None:
                objects, undefined, built, artefacts = _build_and_cache(artefacts, source or artefacts, text,
                                                                        message, names)
    if cached is not None:
        objects, undefined = cached
    _STATS["built" if cached is None else "loaded"] += 1
    c0 = time.process_time()
    addresses = _load_objects(objects, undefined)
    _LOADED.append(artefacts)
    _ADDRESSES[str(requested)] = (addresses, artefacts)
    return addresses, built, time.process_time() - c0, artefacts


_ADDRESSES: dict = {}  # requested artefacts' path -> ({name: address}, their path) of what this process loaded


#: Longest wait (s, wall clock) for another process's build of the same kernel; then this one builds it too.  A
#: dead holder frees its lock at once (the operating system releases it); the bound is for a live one that hangs
#: (stopped, or on a file system whose locks are not released), so nobody waits forever.  A build takes 5-20 s of
#: CPU, a few times that in wall time on a loaded machine.
BUILD_LOCK_WAIT_S = 300.0


@contextmanager
def _build_lock(artefacts: Path):
    """Hold an exclusive lock on building the kernel (or part) whose record is ``artefacts``, so that processes
    starting together on a cold cache (a test suite's workers, a sweep's, two runs) compile each kernel once: the
    others wait and then load it.  An advisory ``flock`` on ``.<artefacts' stem>.lock`` beside the artefacts,
    removed again by its holder (a waiter that finds the file gone or replaced takes the new one); the operating
    system releases it when the holder ends, however it ends.  The wait is bounded (BUILD_LOCK_WAIT_S): after it
    this process builds without the lock (the artefacts are written atomically, the record last, so two builders
    leave one complete kernel).  Where no lock can be taken (no ``fcntl``, a read-only folder, the name taken by a
    link), this process builds without one, as before."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: each process builds its own, as before
        yield
        return
    path = artefacts.with_name(f".{artefacts.stem}.lock")
    deadline = time.monotonic() + BUILD_LOCK_WAIT_S
    pause = 0.02
    fd: int | None = None
    try:  # a Ctrl-C while the lock is taken (between the open and the holder's try) must not keep it held: this
        # process would then wait BUILD_LOCK_WAIT_S for itself at its next build of this kernel
        while True:
            try:
                artefacts.parent.mkdir(parents=True, exist_ok=True)
                fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
            except OSError:
                yield
                return
            # the waiter says nothing while it waits: the holder has printed what it compiles, and a command's
            # stderr stays its own
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    locked = True
                    break
                except BlockingIOError:
                    if time.monotonic() >= deadline:
                        locked = False
                        break
                    time.sleep(pause)
                    pause = min(2 * pause, 0.25)
                except OSError:  # no locks on this file system: build without one
                    locked = False
                    deadline = 0.0
                    break
            if not locked:
                os.close(fd)
                fd = None
                if deadline:
                    print(f"flexarm: another process has been building {artefacts.stem} for over "
                          f"{BUILD_LOCK_WAIT_S:.0f} s; this one builds it too", file=sys.stderr)
                yield
                return
            try:
                held = os.path.samestat(os.fstat(fd), os.stat(path, follow_symlinks=False))
            except OSError:
                held = False
            if held:
                break
            os.close(fd)  # its holder removed (or someone replaced) the file meanwhile: lock the path's file
            fd = None
    except BaseException:
        if fd is not None:
            os.close(fd)
        raise
    assert fd is not None  # (the loop ends holding the lock, or returns)
    try:
        yield
    finally:
        try:
            os.unlink(path)
        except OSError:  # pragma: no cover - removed by hand meanwhile
            pass
        os.close(fd)  # releases the lock


def _build_and_cache(artefacts: Path, source: Path, text: str, message: str | None, names):
    """Build the C callbacks ``names`` and cache them (see :func:`_load_or_build`): (objects, undefined symbols,
    CPU seconds, the artefacts' path)."""
    c0 = time.process_time()
    from ..fileio import is_private_temporary, private_temporary_folder, writable_folder

    if is_private_temporary(artefacts.parent):  # a part of a kernel built there: it goes with that folder
        where = f"not cached: {cache_dir()} cannot be written, so this process builds it in {artefacts.parent}"
    elif writable_folder(artefacts.parent):
        where = f"cached in {artefacts.parent}"
    else:  # read-only cache folder: build in a private temporary folder (no reuse across processes), removed
        # when this process ends (fileio.private_temporary_folder; the loaded machine code is in memory)
        private = private_temporary_folder("flexarm-compiled-")
        where = f"not cached: {artefacts.parent} cannot be written, so this process builds it in {private}"
        artefacts, source = private / artefacts.name, private / source.name
    objects, undefined = _build(source, text, None if message is None else message.replace("{where}", where), names)
    built = time.process_time() - c0
    try:
        _write_artefacts(artefacts, objects, undefined, built)
    except OSError as exc:  # e.g. the disk filled up: the record is written last, so nothing half is reused
        print(f"flexarm: the compiled code could not be cached in {artefacts.parent} ({exc.strerror or exc}); "
              "this process uses it, the next one builds it again", file=sys.stderr)
    return objects, undefined, built, artefacts


def current_kernel_stems() -> dict:
    """``{eom stem: artefact stem}`` of the artefacts this installation would load, for every generated
    equations module it has (shipped, or generated into the cache): ``closed_loop_<eom>_<digest>`` with the
    digest of today's template, toolchain and CPU (computed from the modules' text; nothing is imported), the
    model's artefact with every feature; the variants with fewer (:data:`FEATURES`) under
    ``<eom stem>/<features>`` (``eom_n2/-`` for none); and the kernel every model shares,
    ``closed_loop_kernel_<digest>``, under ``kernel`` (every feature) and ``kernel/<features>``."""
    from itertools import combinations

    from ..provenance import version_folder

    variants = [frozenset(c) for k in range(len(FEATURES)) for c in combinations(FEATURES, k)]
    out = {"kernel": f"closed_loop_kernel_{assemble_kernel()[1]}"}
    for v in variants:
        out[f"kernel/{'+'.join(sorted(v)) or '-'}"] = f"closed_loop_kernel_{assemble_kernel(v)[1]}"

    # the arm's generated equations (shipped, or generated into the cache) and a plant's own equations module in
    # the generated form (flexarm/models/*_equations.py: the two-mass model's), whose kernels are this installation's
    package = Path(__file__).resolve().parents[1]
    modules = [f for folder in (package / "generated", version_folder()) for f in sorted(folder.glob("eom_*.py"))]
    for f in modules + sorted((package / "models").glob("*_equations.py")):
        if f.stem in out:
            continue
        text = f.read_text(encoding="utf-8")
        try:
            what = describe_equations(_module_constants(text))
            _, digest = assemble(text, what)
            fewer = {"+".join(sorted(v)) or "-": assemble(text, what, v)[1] for v in variants}
        except (ValueError, AttributeError):  # a damaged generated file: its kernels are not this installation's
            continue
        out[f.stem] = f"closed_loop_{f.stem}_{digest}"
        for name, d in fewer.items():
            out[f"{f.stem}/{name}"] = f"closed_loop_{f.stem}_{d}"
    return out


def stale_artefacts() -> list[Path]:
    """Files of this version's compiled-artefact cache that this installation never loads: kernels and models'
    artefacts (and their parts) built by another template, toolchain or CPU, or for equations it does not have.  Another
    environment sharing the cache folder (another numba, another machine's CPU) may still use some of them;
    removing them costs that environment one build."""
    folder = cache_dir()
    if not folder.is_dir():
        return []
    keep = set(current_kernel_stems().values())
    stale = []
    for f in sorted(folder.iterdir()):
        if not f.is_file():
            continue
        stem = f.name.split(".", 1)[0].split("+", 1)[0]  # the kernel a part or object file belongs to
        if stem not in keep:
            stale.append(f)
    # bytecode of assembled sources and numba's own cache files of earlier flexarm versions: never loaded
    stale += sorted(f for f in (folder / "__pycache__").glob("*") if f.is_file())
    return stale


def kernel_module(n: int) -> Kernel:
    """The loaded compiled closed loop for the arm's generated equations with ``n`` modes."""
    from ..generated import load_equations

    return kernel_for(load_equations(n))
