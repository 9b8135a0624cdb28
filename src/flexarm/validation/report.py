"""Everything of the validation at once: numbers (JSON-ready), figures, and a report section.

:func:`compute` runs the studies, :func:`write_figures` draws them, :func:`validation_section` returns the
:class:`flexarm.presentation.section.Section` for the HTML report, and ``flexarm validate`` is these three
calls.  ``quick=True`` keeps the base-run study to n = 1…3 over 2 s (seconds instead of many minutes).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..fileio import atomic_write_text, written_together
from ..labels import axis_label, hz
from ..json_values import jsonable

#: Protruding lengths r (m) of the assumed-modes study (the base run moves r from 1 m to 2 m).
LENGTHS = (0.5, 1.0, 1.5, 2.0)
#: Mode counts per direction of the frequency studies.
MODE_COUNTS = (1, 2, 3, 4, 5, 6)
#: Mass ratios m_p/(μ r) of the heavy-payload study.
MASS_RATIOS = (0.0, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0)
#: Element counts of the FEM convergence study.
ELEMENTS = (1, 2, 4, 8, 16, 32)
#: FEM mesh used as the converged FEM answer.
FEM_REFERENCE_ELEMENTS = 48
#: Spin rates (rad/s) of the check of flexarm's own spinning arm.
ARM_SPINS = (0.0, 5.0, 10.0, 20.0, 50.0)


def _arm():
    from ..parameters import default_config

    return default_config().arm


def frequency_study(lengths=LENGTHS, mode_counts=MODE_COUNTS, plant_modes=(1, 2, 3, 4)) -> dict:
    """Exact, FEM and assumed-modes frequencies of the clamped protruding beam with the report's payload.

    For each r: the exact ω_k (frequency equation), the FEM ω_k (48 elements, with the round-off bound of each
    relative to it, ``fem_roundoff``) and the assumed-modes ω_k for
    every n, with relative errors against the exact values, and the largest relative difference between
    the plant's generated equations and the direct assumed-modes evaluation for the shipped n.
    """
    from .exact import tip_mass_cantilever_frequencies
    from .fem import CantileverFEM
    from .ritz import assumed_modes_frequencies, plant_for_frequencies, plant_frequencies

    a = _arm()
    mu = a.mass_per_length
    kmax = max(mode_counts)
    out = {"EI": a.EI, "mass_per_length": mu, "tip_mass": a.mp, "lengths": {}}
    plants = {n: plant_for_frequencies(n) for n in plant_modes}
    for r in lengths:
        exact = tip_mass_cantilever_frequencies(a.EI, mu, r, a.mp, kmax)
        fem, fem_roundoff = CantileverFEM(r, a.EI, mu, FEM_REFERENCE_ELEMENTS, a.mp).frequencies_and_roundoff(kmax)
        am, err, plant_diff = {}, {}, {}
        for n in mode_counts:
            f = assumed_modes_frequencies(n, a.EI, mu, r, a.mp)
            am[n] = f.tolist()
            err[n] = (f / exact[:n] - 1.0).tolist()
        for n, plant in plants.items():
            p = plant_frequencies(plant, r)
            ref = np.asarray(am[n]) if n in am else assumed_modes_frequencies(n, a.EI, mu, r, a.mp)
            plant_diff[n] = float(max(np.max(np.abs(p["V"] / ref - 1)), np.max(np.abs(p["W"] / ref - 1))))
        out["lengths"][r] = {
            "mass_ratio": a.mp / (mu * r),
            "exact": exact.tolist(),
            "fem": fem.tolist(),
            "fem_error": (fem / exact - 1.0).tolist(),
            "fem_roundoff": (0.5 * fem_roundoff).tolist(),
            "assumed_modes": am,
            "assumed_modes_error": err,
            "plant_vs_assumed_modes": plant_diff,
        }
    return out


def payload_study(mass_ratios=MASS_RATIOS, mode_counts=(1, 2, 4, 6), count: int = 3) -> dict:
    """Relative error of the assumed-modes λ_k against the exact ones for heavier and heavier payloads."""
    from .exact import tip_mass_cantilever_betas
    from .ritz import assumed_modes_frequencies

    rows = {}
    for m in mass_ratios:
        exact = tip_mass_cantilever_betas(count, m) ** 2
        rows[m] = {n: (assumed_modes_frequencies(n, 1.0, 1.0, 1.0, m)[: min(n, count)] / exact[: min(n, count)]
                       - 1.0).tolist() for n in mode_counts}
    return {"mass_ratios": list(mass_ratios), "mode_counts": list(mode_counts), "relative_error": rows}


def compute(quick: bool = False, max_n: int | None = None, log=None, base_run_study: dict | None = None) -> dict:
    """Run every study.

    Parameters
    ----------
    quick : bool
        Base-run study with n = 1…3 over 2 s only (the frequency studies are cheap and always complete).
    max_n : int, optional
        Largest n of the base-run study (default 6, or 3 when quick); n > 4 derives the equations on first
        use (tens of seconds each, cached), and every run with n ≥ 4 takes minutes.
    log : callable, optional
        ``log(str)`` for progress lines (stderr in the command).
    base_run_study : dict, optional
        A :func:`flexarm.validation.convergence.convergence_study` already computed (it is then not rerun).
    """
    from .convergence import convergence_study
    from .fem import convergence_in_elements
    from .rotating import comparison, fem_rotating, flexarm_arm_spinning, flexarm_rotating

    log = log or (lambda s: None)
    a = _arm()
    log("FEM convergence in element count")
    fem_conv = {
        "bare": convergence_in_elements(ELEMENTS, 0.0, 4),
        "payload_r1": convergence_in_elements(ELEMENTS, a.mp / (a.mass_per_length * 1.0), 4),
    }
    log("assumed modes against the exact frequency equation and the FEM")
    freq = frequency_study()
    payload = payload_study()
    log("rotating cantilever")
    speeds_curve = list(np.linspace(0.0, 12.0, 25))
    rot = {
        "comparison": comparison(),
        "fem_curve": fem_rotating(speeds_curve, 32, 2),
        "flexarm_curve": {n: flexarm_rotating(speeds_curve, n) for n in (1, 2, 4)},
        "arm_spinning": flexarm_arm_spinning(ARM_SPINS),
    }
    from .gravity import gravity_axial_check

    log("gravity part of the axial force")
    grav = gravity_axial_check()
    if max_n is None:
        max_n = 3 if quick else 6
    t_end = 2.0 if quick else None
    if base_run_study is not None:
        conv = base_run_study
    else:
        log(f"base run with n = 1..{max_n} modes" + (" (2 s)" if quick else ""))
        conv = convergence_study(tuple(range(1, max_n + 1)), t_end=t_end, log=log)
    return {"quick": quick, "fem_convergence": fem_conv, "frequencies": freq, "payload": payload,
            "rotating": rot, "gravity": grav, "base_run": conv}


# ------------------------------------------------------------------------------------------------ output
#: The entries of :func:`numbers` that are frequencies in rad/s, each given a sibling ``<name>_hz`` (f = ω/2π, Hz):
#: per length of ``frequencies.lengths`` and per row of ``rotating.arm_spinning.rows`` and ``gravity.rows``.
#: The rotating-cantilever comparison and curves and the FEM convergence are the non-dimensional λ = ω√(μL⁴/EI)
#: of the published table, not frequencies in rad/s.
_LENGTH_FREQUENCIES = ("exact", "fem")
_ROW_FREQUENCIES = {"arm_spinning": ("flexarm_V", "flexarm_W", "fem_flapwise", "fem_in_plane"),
                    "gravity": ("flexarm_report", "flexarm_physical", "fem_tension", "fem_compression")}
FREQUENCY_UNITS = {
    "frequencies.lengths.*: exact, fem, assumed_modes": "rad/s (beside each, *_hz in Hz)",
    "rotating.arm_spinning.rows: flexarm_V, flexarm_W, fem_flapwise, fem_in_plane": "rad/s (*_hz in Hz)",
    "rotating.arm_spinning.rows: spin": "rad/s",
    "gravity.rows: flexarm_report, flexarm_physical, fem_tension, fem_compression": "rad/s (*_hz in Hz)",
    "rotating.comparison, rotating.fem_curve, rotating.flexarm_curve, fem_convergence: lambda, exact, published, "
    "fem, flexarm, flapwise, in_plane, speed": "non-dimensional (λ = ω√(μL⁴/EI), speed Ω√(μL⁴/EI))",
}


def _hz_of(value):
    """f = ω/2π (Hz) of a frequency or a list of them (rad/s); None stays None."""
    if isinstance(value, (list, tuple)):
        return [_hz_of(v) for v in value]
    return None if value is None else hz(float(value))


def _with_hz(out: dict) -> dict:
    """``out`` with the ``<name>_hz`` siblings of its rad/s frequencies (see FREQUENCY_UNITS)."""
    for length in out.get("frequencies", {}).get("lengths", {}).values():
        for name in _LENGTH_FREQUENCIES:
            if name in length:
                length[f"{name}_hz"] = _hz_of(length[name])
        if "assumed_modes" in length:
            length["assumed_modes_hz"] = {n: _hz_of(w) for n, w in length["assumed_modes"].items()}
    for table, names in _ROW_FREQUENCIES.items():
        holder = out.get("rotating", {}) if table == "arm_spinning" else out
        for row in holder.get(table, {}).get("rows", []):
            for name in names:
                if name in row:
                    row[f"{name}_hz"] = _hz_of(row[name])
    out["units"] = {**out.get("units", {}), **FREQUENCY_UNITS}
    return out


def numbers(results: dict) -> dict:
    """The JSON-ready numbers of :func:`compute` (the base-run time series left out); each frequency in rad/s
    has its Hz beside it (``<name>_hz``) and ``units`` says which entries are which (:data:`FREQUENCY_UNITS`)."""
    from .convergence import summary

    out = {k: v for k, v in results.items() if k != "base_run"}
    out["base_run"] = summary(results["base_run"])
    out["checks"] = checks(results)
    return _with_hz(jsonable(out, nonfinite="null"))


#: The record of the files :func:`write_outputs` writes as one set (:func:`flexarm.fileio.written_together`).
OUTPUT_RECORD = ".flexarm-validate.json"
#: The files it writes.
OUTPUT_FILES = ("fem_convergence.png", "assumed_modes_error.png", "payload_error.png", "rotating_beam.png",
                "base_run_vs_n.png", "base_run_change.png", "validation.json")


def write_outputs(results: dict, out_dir) -> tuple[dict, Path]:
    """Write the figures and ``validation.json`` into ``out_dir`` as one set.

    They land together when the last is written (:func:`flexarm.fileio.written_together`): a Ctrl-C or a
    failure between two figures leaves the folder's earlier figures and ``validation.json``, never new figures
    beside the numbers of an earlier validation.

    Parameters
    ----------
    results : dict
        Output of :func:`compute`.
    out_dir : path-like
        The output folder.

    Returns
    -------
    tuple of (dict, pathlib.Path)
        The figures' paths by key (:func:`write_figures`) and the path of ``validation.json``.
    """
    with written_together(out_dir, record=OUTPUT_RECORD):
        paths = write_figures(results, out_dir)
        path = write_json(results, Path(out_dir) / "validation.json")
    return paths, path


def write_json(results: dict, path) -> Path:
    path = Path(path)
    atomic_write_text(path, json.dumps(numbers(results), indent=2) + "\n")
    return path


#: Each figure's margins (fractions of the figure; wspace/hspace: of an axes' width/height), fixed instead of
#: solved by ``tight_layout`` (a third of the drawing's CPU: ~0.9 of 2.6 s for the six figures): the studies' texts
#: are the same whatever they compute, and their log tick labels as wide.  The values are ``tight_layout``'s for
#: the quick and the full study (``flexarm validate [--quick]``), the larger of the two, rounded outwards.
_MARGINS = {
    "fem_convergence": dict(left=0.08, right=0.985, bottom=0.155, top=0.91, wspace=0.05),
    "assumed_modes_error": dict(left=0.067, right=0.986, bottom=0.15, top=0.91, wspace=0.06),
    "payload": dict(left=0.067, right=0.986, bottom=0.155, top=0.91, wspace=0.06),
    "rotating": dict(left=0.066, right=0.985, bottom=0.16, top=0.915, wspace=0.17),
    "base_run": dict(left=0.1, right=0.982, bottom=0.075, top=0.955, hspace=0.09),
    "base_run_change": dict(left=0.125, right=0.975, bottom=0.15, top=0.91),
}


def write_figures(results: dict, out_dir) -> dict:
    """Draw the figures into ``out_dir``; returns ``{key: path}``."""
    from ..presentation.figures import plt, save_figure

    out_dir = Path(out_dir)
    paths = {}

    # 1. FEM convergence in element count
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, (key, title) in zip(axes, (("bare", "no tip mass"), ("payload_r1", "report payload, r = 1 m"))):
        c = results["fem_convergence"][key]
        N = np.array(c["elements"], dtype=float)
        err = np.abs(np.array(c["relative_error"], dtype=float))
        for k in range(err.shape[1]):
            ok = np.isfinite(err[:, k]) & (err[:, k] > 0)
            ax.loglog(N[ok], err[ok, k], "o-", label=f"mode {k + 1}")
        ax.loglog(N, 0.5 * N**-4, "k--", lw=0.8, label=r"$\propto N^{-4}$")
        ax.set_xlabel("elements N")
        ax.set_title(f"FEM vs exact frequency equation, {title}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|ω_FEM / ω_exact − 1|")
    axes[0].legend(fontsize=8)
    fig.subplots_adjust(**_MARGINS["fem_convergence"])
    paths["fem_convergence"] = save_figure(fig, out_dir / "fem_convergence.png")

    # 2. assumed modes error vs n, several r
    freq = results["frequencies"]["lengths"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True)
    for k, ax in enumerate(axes):
        for r, d in freq.items():
            ns = [n for n in d["assumed_modes_error"] if len(d["assumed_modes_error"][n]) > k]
            e = [d["assumed_modes_error"][n][k] for n in ns]
            ax.semilogy(ns, e, "o-", label=f"r = {float(r):g} m (m_p/μr = {d['mass_ratio']:.3f})")
        ax.set_xlabel("assumed modes n per direction")
        ax.set_title(f"mode {k + 1}: assumed modes vs exact", fontsize=9)
        ax.set_xlim(0.7, max(MODE_COUNTS) + 0.3)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("ω_n / ω_exact − 1 (upper bound: > 0)")
    axes[0].legend(fontsize=7)
    fig.subplots_adjust(**_MARGINS["assumed_modes_error"])
    paths["assumed_modes_error"] = save_figure(fig, out_dir / "assumed_modes_error.png")

    # 3. heavy payload (m = 0 left out: the shapes are then the exact eigenfunctions, error 0)
    pay = results["payload"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=True)
    ratios = [mm for mm in pay["mass_ratios"] if mm > 0]
    for k, ax in enumerate(axes):
        for i, n in enumerate(pay["mode_counts"]):
            if n <= k:
                continue
            e = [pay["relative_error"][mm][n][k] for mm in ratios]
            ax.loglog(ratios, e, "o-", color=f"C{i}", label=f"n = {n}")
        ax.set_xlabel("payload ratio m_p/(μ r)")
        ax.set_title(f"mode {k + 1} (exact for m_p = 0)", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("ω_n / ω_exact − 1")
    fig.subplots_adjust(**_MARGINS["payload"])
    paths["payload"] = save_figure(fig, out_dir / "payload_error.png")

    # 4. rotating beam
    rot = results["rotating"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    fc = rot["fem_curve"]
    sp = np.array(fc["speed"])
    ax.plot(sp, [row[0] for row in fc["flapwise"]], "k-", lw=1.2, label=f"FEM flapwise ({fc['elements']} el.)")
    ax.plot(sp, [row[0] for row in fc["in_plane"]], "k--", lw=1.2, label="FEM in-plane")
    for n, cur in rot["flexarm_curve"].items():
        ax.plot(sp, [row[0] for row in cur["flapwise"]], ":", marker=".", ms=4, label=f"flexarm V, n = {n}")
    ax.plot(sp, [row[0] for row in rot["flexarm_curve"][4]["in_plane"]], "x", ms=4, label="flexarm W, n = 4")
    cmp_ = rot["comparison"]
    sel = [i for i, s in enumerate(cmp_["speed"]) if s <= 12]
    ax.plot([cmp_["speed"][i] for i in sel], [cmp_["published"][i] for i in sel], "rs", mfc="none", ms=8,
            label="published (Hamza-Cherif & Houmat 2004)")
    ax.set_xlabel(r"$\bar\Omega = \Omega\sqrt{\mu L^4/EI}$")
    ax.set_ylabel(r"$\lambda_1 = \omega_1\sqrt{\mu L^4/EI}$")
    ax.set_title("rotating cantilever, first bending frequency", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax = axes[1]
    s = np.array(cmp_["speed"])
    ax.semilogy(s, np.abs(cmp_["fem_error"]), "ks-", label="FEM")
    for n, e in cmp_["flexarm_error"].items():
        ax.semilogy(s, np.abs(e), "o-", label=f"flexarm n = {n}")
    ax.axhline(1.2e-5, color="r", lw=0.8, ls=":", label="table rounding (±0.00005/4.14)")
    ax.set_xscale("log")
    ax.set_xticks(s)
    ax.set_xticklabels([f"{v:g}" for v in s])
    ax.minorticks_off()
    ax.set_xlabel(r"$\bar\Omega$")
    ax.set_ylabel("|λ₁ / λ₁,published − 1|")
    ax.set_title("relative difference from the published table", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.subplots_adjust(**_MARGINS["rotating"])
    paths["rotating"] = save_figure(fig, out_dir / "rotating_beam.png")

    # 5. base run vs n
    conv = results["base_run"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for n in conv["n"]:
        s = conv["signals"][n]
        axes[0].plot(s["t"], 1e3 * s["tip_V"], lw=0.9, label=f"n = {n}")
        axes[1].plot(s["t"], 1e3 * s["tip_W"], lw=0.9)
        axes[2].plot(s["t"], s["phi"], lw=0.9)
    axes[0].set_ylabel(axis_label("tip_V", "m", "m"))
    axes[1].set_ylabel(axis_label("tip_W", "m", "m"))
    axes[2].set_ylabel(axis_label("phi", "rad"))
    axes[2].set_xlabel("$t$ [s]")
    axes[0].legend(fontsize=8, ncol=len(conv["n"]))
    axes[0].set_title("base run with n assumed modes per direction", fontsize=10)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.subplots_adjust(**_MARGINS["base_run"])
    paths["base_run"] = save_figure(fig, out_dir / "base_run_vs_n.png")

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ns = conv["n"]
    for key, label in (("tip_V", "tip V"), ("tip_W", "tip W"), ("phi", "φ")):
        peak = conv["peak"][key][-1]
        d = np.array(conv["successive"][key], dtype=float)[1:] / peak
        ax.semilogy(ns[1:], d, "o-", label=f"{label}: max|y_n − y_(n−1)| / max|y_{ns[-1]}|")
    ax.set_xlabel("assumed modes n per direction")
    ax.set_ylabel("relative change")
    ax.set_title("base run: change of the response when a mode is added", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.subplots_adjust(**_MARGINS["base_run_change"])
    paths["base_run_change"] = save_figure(fig, out_dir / "base_run_change.png")
    return paths


# ------------------------------------------------------------------------------------------------ section
def _fmt(v, spec=".2e"):
    return "–" if v is None or not np.isfinite(v) else format(v, spec)


ROUNDOFF = 1e-12
"""Agreement below this is round-off: printed as a bound, because its digits change with the platform."""


def _fmt_agreement(v) -> str:
    return f"< {ROUNDOFF:.0e}" if v is not None and np.isfinite(v) and abs(v) < ROUNDOFF else _fmt(v)


class Rounded(str):
    """A table cell showing a number that the FEM's eigensolver knows only to ``± bound`` (round-off, see
    :func:`flexarm.validation.fem.lowest_eigenvalues`): the text, and the ``value`` and ``bound`` behind it.
    :func:`stale_doc_lines` compares such a cell by its number, within the bound, since its last digits
    may differ from machine to machine."""

    value: float
    bound: float
    suffix: str

    def __new__(cls, text: str, value: float, bound: float, suffix: str = ""):
        cell = super().__new__(cls, text + suffix)
        cell.value, cell.bound, cell.suffix = float(value), float(bound), suffix
        return cell


def _ceil_1(x: float) -> float:
    """The smallest number of one significant digit >= x > 0 (a bound as it is printed)."""
    e = int(np.floor(np.log10(x)))
    m = int(np.ceil(x / 10.0**e * (1 - 1e-12)))
    return float(f"{m}e{e}") if m < 10 else float(f"1e{e + 1}")


def _fmt_fem_error(v, bound) -> Rounded:
    """A FEM error (relative, the truth possibly ~0) known to ± ``bound``: its digits, or, when it is below the
    bound (round-off only), ``< X (round-off)`` with X >= 2 bound, what the true error is then below."""
    if v is None or not np.isfinite(v):
        return Rounded("–", float("nan"), float("nan"))
    if abs(v) < bound:
        return Rounded(f"< {_ceil_1(2 * bound):.0e} (round-off)", v, bound)
    return Rounded(_fmt(v), v, bound)


def _hz_suffix(omega: float) -> str:
    """`` (6.003 Hz)``: f = ω/2π of a frequency ``omega`` (rad/s) to four significant digits, trailing zeros kept
    (``6.080``, ``218.0``: a column reads alike), to stand beside it in a cell."""
    f = hz(omega)
    rounded = float(f"{f:.4g}")  # its magnitude after rounding: 9.99996 Hz prints 10.00, not 10.000
    decimals = max(0, 3 - int(np.floor(np.log10(abs(rounded))))) if rounded and np.isfinite(rounded) else 0
    return f" ({f:.{decimals}f} Hz)"


def _fmt_frequency(omega: float, spec: str = ".4f") -> str:
    """A frequency cell: ``omega`` (rad/s, the column's unit) printed with ``spec``, and its Hz beside it:
    ``37.7181 (6.003 Hz)``."""
    return format(omega, spec) + _hz_suffix(omega)


def _fmt_fem_value(v, bound, spec, frequency: bool = False) -> Rounded:
    """A FEM value known to ± ``bound`` (same unit), printed with ``spec``; a ``frequency`` (rad/s) with its Hz
    beside it (:func:`_fmt_frequency`)."""
    return Rounded(format(v, spec), v, bound, _hz_suffix(v) if frequency else "")


def section_from(results: dict, paths: dict):
    """The :class:`flexarm.presentation.section.Section` of computed ``results`` and their figure ``paths``."""
    from ..presentation.section import Figure, Section, Table

    freq = results["frequencies"]
    tables = []
    rows = []
    for r, d in freq["lengths"].items():
        for n, e in d["assumed_modes_error"].items():
            rows.append([f"{float(r):g}", str(n)] + [_fmt(e[k]) if k < len(e) else "" for k in range(6)])
    tables.append(Table("Assumed-modes frequencies: relative error ω_n,k/ω_exact,k − 1 against the exact "
                        "frequency equation (report parameters, payload 0.07 kg)",
                        ["r [m]", "n [–]"] + [f"mode {k} [–]" for k in range(1, 7)], rows))
    rows = []
    for r, d in freq["lengths"].items():
        worst = int(np.argmax(np.abs(d["fem_error"][:6])))
        rows.append([f"{float(r):g}", f"{d['mass_ratio']:.4f}"] + [_fmt_frequency(w) for w in d["exact"][:4]]
                    + [_fmt_fem_error(abs(d["fem_error"][worst]), d["fem_roundoff"][worst]),
                       _fmt_agreement(max(d["plant_vs_assumed_modes"].values()))])
    tables.append(Table("Exact frequencies ω_k [rad/s] of the clamped protruding beam with payload; largest "
                        f"|FEM/exact − 1| ({FEM_REFERENCE_ELEMENTS} elements, modes 1-6); largest |plant/assumed "
                        "modes − 1| (generated equations, n = 1-4)",
                        ["r [m]", "m_p/(μr) [–]", "ω1 [rad/s]", "ω2 [rad/s]", "ω3 [rad/s]", "ω4 [rad/s]", "FEM err [–]",
                         "plant vs AM [–]"], rows))
    cmp_ = results["rotating"]["comparison"]
    rows = [[f"{s:g}", f"{p:.4f}", _fmt_fem_value(f, f * u, ".5f"), _fmt_fem_error(fe, u)]
            + [_fmt(cmp_["flexarm_error"][n][i]) for n in cmp_["flexarm"]]
            for i, (s, p, f, fe, u) in enumerate(zip(cmp_["speed"], cmp_["published"], cmp_["fem"], cmp_["fem_error"],
                                                     cmp_["fem_roundoff"]))]
    tables.append(Table("Rotating cantilever (no hub, no tip mass): first flapwise λ₁ published, FEM and "
                        "relative differences; flexarm = its plant equations (V direction)",
                        ["Ω̄ [–]", "published λ₁ [–]", "FEM λ₁ [–]", "FEM err [–]"]
                        + [f"flexarm n={n}, err [–]" for n in cmp_["flexarm"]], rows))
    grav = results["gravity"]
    rows = [[f"{g['theta']:.4g}", _fmt_frequency(g["flexarm_report"]),
             _fmt_fem_value(g["fem_tension"], g["fem_tension"] * g["fem_tension_roundoff"], ".4f", frequency=True),
             _fmt_frequency(g["flexarm_physical"]),
             _fmt_fem_value(g["fem_compression"], g["fem_compression"] * g["fem_compression_roundoff"], ".4f",
                            frequency=True)]
            for g in grav["rows"]]
    tables.append(Table(f"Raised arm clamped at θ (r = {grav['r']:g} m, n = {grav['n']}): first frequency [rad/s] "
                        "with the gravity part of the axial force as tension (model.axial_gravity_sign = report) "
                        f"or compression (physical), against the FEM ({grav['elements']} elements) with the same "
                        "axial force", ["θ [rad]", "flexarm report [rad/s]", "FEM tension [rad/s]",
                                        "flexarm physical [rad/s]", "FEM compression [rad/s]"], rows))
    conv = results["base_run"]
    rows = []
    for i, n in enumerate(conv["n"]):
        rows.append([str(n)] + [_fmt(conv[k][s][i], ".3g") for k in ("successive", "from_highest")
                                for s in ("tip_V", "tip_W", "phi")] + [f"{conv['wall_time'][n]:.0f}"])
    tables.append(Table(f"Base run ({conv['t_end']:g} s): largest difference from the previous n and from "
                        f"n = {conv['n'][-1]} (tip V, tip W in m; φ in rad)",
                        ["n [–]", "ΔV prev [m]", "ΔW prev [m]", "Δφ prev [rad]", "ΔV top [m]", "ΔW top [m]", "Δφ top [rad]", "wall [s]"], rows))
    figures = [
        Figure(paths["fem_convergence"], "", "FEM (Hermite cubic elements) against the exact frequency equation: "
               "O(N⁻⁴) convergence"),
        Figure(paths["assumed_modes_error"], "", "Assumed-modes frequencies against the exact ones, n = 1…6, "
               "several protruding lengths r"),
        Figure(paths["payload"], "", "Assumed-modes error against the payload ratio"),
        Figure(paths["rotating"], "", "Rotating cantilever: published, FEM and flexarm"),
        Figure(paths["base_run"], "", "Base run with n = 1… modes"),
        Figure(paths["base_run_change"], "", "Base run: change of the response when a mode is added"),
    ]
    paragraphs = [
        "flexarm's flexible link is checked against references written independently of it: a Hermite "
        "cubic finite-element model of the protruding beam with the payload, the exact frequency equation "
        "of a clamped-free beam with a tip mass, and a published table of a rotating cantilever's "
        "frequencies; the base run is repeated with more and more modes. See docs/validation.md.",
    ]
    return Section("Validation against independent references", paragraphs, tables, figures)


def validation_section(out_dir, quick: bool = False, results: dict | None = None):
    """Compute the validation, write its figures and ``validation.json`` into ``out_dir``, return its Section.

    Parameters
    ----------
    out_dir : path-like
        Folder for the PNG figures and ``validation.json``.
    quick : bool
        Short base-run study (n = 1…3, 2 s, seconds) instead of n = 1…6 over the full 10 s (many minutes).
    results : dict, optional
        Output of :func:`compute` already at hand (then nothing is recomputed).

    Returns
    -------
    flexarm.presentation.section.Section
    """
    if results is None:
        results = compute(quick=quick)
    paths, _ = write_outputs(results, out_dir)
    return section_from(results, paths)


def markdown_table_objects(results: dict) -> list:
    """The tables of docs/validation.md, from computed ``results``: the section's and four more (the FEM's
    convergence with and without payload, the heavy-payload study, flexarm's spinning arm)."""
    from ..presentation.section import Table
    from .fem import ORDER_FIT_MARGIN

    tables = list(section_from(results, {k: Path(k) for k in
                                         ("fem_convergence", "assumed_modes_error", "payload", "rotating",
                                          "base_run", "base_run_change")}).tables)
    fc = results["fem_convergence"]
    for key, title in (("bare", "no tip mass"), ("payload_r1", "report payload at r = 1 m, m_p/(μr) = 0.1495")):
        c = fc[key]
        rows = [[str(N)] + [_fmt_fem_error(v, u) for v, u in zip(row, bounds)]
                for N, row, bounds in zip(c["elements"], c["relative_error"], c["roundoff"])]
        rows.append(["order p"] + [Rounded(_fmt(p, ".2f"), p, dp, f" ({N[0]}→{N[1]})" if N else "")
                                   for p, N, dp in zip(c["observed_order"], c["order_meshes"], c["order_roundoff"])])
        tables.append(Table(f"FEM λ_k/λ_exact − 1 against element count N, {title}; “< … (round-off)”: below "
                            "the eigensolver's round-off bound; last row: observed order of the eigenvalue error "
                            f"from the two finest meshes whose error is at least {ORDER_FIT_MARGIN:g} times that "
                            "bound",
                            ["N"] + [f"mode {k + 1}" for k in range(len(c["exact"]))], rows))
    pay = results["payload"]
    rows = [[f"{m:g}"] + [" / ".join(_fmt(v, ".1e") if abs(v) >= ROUNDOFF else "0" for v in pay["relative_error"][m][n])
                          for n in pay["mode_counts"]] for m in pay["mass_ratios"]]
    tables.append(Table("Assumed modes vs exact against the payload ratio m_p/(μr): relative error of modes 1, 2, 3",
                        ["m_p/(μr)"] + [f"n = {n}" for n in pay["mode_counts"]], rows))
    spin = results["rotating"]["arm_spinning"]
    rows = []
    for row in spin["rows"]:
        flap, inplane = row["fem_flapwise"][0], row["fem_in_plane"][0]
        rows.append([f"{row['spin']:g}", _fmt_frequency(row["flexarm_V"][0]),
                     _fmt_fem_value(flap, flap * row["fem_flapwise_roundoff"][0], ".4f", frequency=True),
                     _fmt_frequency(row["flexarm_W"][0]),
                     _fmt_fem_value(inplane, inplane * row["fem_in_plane_roundoff"][0], ".4f", frequency=True)])
    tables.append(Table(f"flexarm's own arm spinning (r = {spin['r']:g} m, hub L1 = {spin['hub_radius']:g} m, payload "
                        f"{spin['tip_mass']:g} kg, n = {spin['n']}) against the FEM ({spin['elements']} elements): first "
                        "frequency per direction [rad/s]",
                        ["φ̇ [rad/s]", "flexarm V", "FEM flapwise", "flexarm W", "FEM in-plane"], rows))
    return tables


def case1_frequency_table(clamped: dict):
    """The first table of docs/validation.md's case-1 section, from
    :func:`flexarm.validation.case1.clamped_frequencies`: the clamped arm's first two FEM frequencies (rad/s, with
    Hz beside them) and the relative error of the generated equations for each (n1, n2)."""
    from ..presentation.section import Table

    counts = list(next(iter(clamped["plant"].values())))
    rows = []
    for key, fem in clamped["fem"].items():
        row = [key, _fmt_frequency(fem[0]), _fmt_frequency(fem[1])]
        for c in counts:
            plant = clamped["plant"][key][c]
            row += [_fmt(plant[k] / fem[k] - 1.0) for k in (0, 1)]
        rows.append(row)
    names = [f"({c.replace(',', ', ')})" for c in counts]
    return Table(f"Natural frequencies of the clamped arm: FEM ({clamped['elements_per_metre']:g} elements per metre, "
                 "converged to ~1e-8) [rad/s] and the relative error of flexarm (n1, n2) = (modes of beam 1, of "
                 "beam 2)", ["r [m]", "FEM ω1 [rad/s]", "FEM ω2 [rad/s]"]
                 + [f"{n}: ω{k} [–]" for n in names for k in (1, 2)], rows)


def _markdown_lines(table) -> list[str]:
    return ([f"**{table.caption}**", "", "| " + " | ".join(table.header) + " |", "|" + "---|" * len(table.header)]
            + ["| " + " | ".join(row) + " |" for row in table.rows])


def markdown_tables(results: dict) -> str:
    """The tables of docs/validation.md as Markdown, from computed ``results`` (:func:`markdown_table_objects`)."""
    return "\n".join(line for table in markdown_table_objects(results) for line in _markdown_lines(table) + [""])


_NUMBER = re.compile(r"(-?\d+(?:\.(\d*))?(?:e([+-]?\d+))?)(.*)")
_BOUND = re.compile(r"< (\S+) \(round-off\)")
_HZ = re.compile(r" \((-?\d+(?:\.(\d*))?(?:e([+-]?\d+))?) Hz\)")


def _within(number: re.Match[str], value: float, bound: float) -> bool:
    """Whether the printed ``number`` (a :data:`_NUMBER`-like match: text, decimals, exponent) is ``value`` known
    to ± ``bound``: within half a unit of its last digit (its rounding) and twice the bound (both machines')."""
    unit = 10.0 ** (int(number[3] or 0) - len(number[2] or ""))
    return abs(float(number[1]) - value) <= 0.5 * unit + 2.0 * bound


def _shows(doc_cell: str, cell) -> bool:
    """Whether the docs' text ``doc_cell`` shows what ``cell`` (generated here) does: the same text, or for a
    :class:`Rounded` cell a number within round-off of it (both machines' values within ``bound`` of the truth,
    the docs' also rounded to its last digit), or a round-off bound it is below."""
    if doc_cell == cell:
        return True
    if not isinstance(cell, Rounded) or not np.isfinite(cell.value):
        return False
    v, u = cell.value, cell.bound
    bound = _BOUND.fullmatch(doc_cell)
    if bound:
        return abs(v) <= float(bound[1]) + u
    number = _NUMBER.fullmatch(doc_cell)
    if not number or not _within(number, v, u):
        return False
    if number[4] == cell.suffix:
        return True
    # a frequency's Hz beside it: its four digits, too, may round either way on another machine
    shown, computed = _HZ.fullmatch(number[4]), _HZ.fullmatch(cell.suffix)
    return bool(shown and computed and _within(shown, hz(v), hz(u)))


def stale_doc_lines(doc_text: str, results: dict, skip=("Base run",)) -> list[str]:
    """What ``doc_text`` (docs/validation.md) does not show of the tables computed from ``results``: one line per
    missing table, changed header or row (tables whose caption starts with one of ``skip`` are not checked).

    Each table is found by its caption line; its rows must follow in the same order.  A cell must read as
    generated, except a FEM number (:class:`Rounded`), which must agree within its round-off bound: the
    lowest frequencies of a fine mesh are known only to ε ω²_max/ω_k², so their last digits and whether
    they print as a number or as ``< … (round-off)`` may differ between machines, and that is not a stale page.
    """
    lines = doc_text.splitlines()
    stale = []
    for table in markdown_table_objects(results):
        if table.caption.startswith(tuple(skip)):
            continue
        caption, _, header, _, *rows = _markdown_lines(table)
        if caption not in lines:
            stale.append(f"table missing: {caption}")
            continue
        at = lines.index(caption) + 1
        while at < len(lines) and not lines[at].startswith("|"):
            at += 1
        block = []
        while at < len(lines) and lines[at].startswith("|"):
            block.append(lines[at])
            at += 1
        if not block or block[0] != header:
            stale.append(f"{table.caption[:60]}…: header {block[:1]} != {header}")
            continue
        shown = [[c.strip() for c in line.strip().strip("|").split("|")] for line in block[2:]]
        if len(shown) != len(table.rows):
            stale.append(f"{table.caption[:60]}…: {len(shown)} rows, {len(table.rows)} computed")
        for want, got, row in zip(rows, shown, table.rows):
            if len(got) != len(row) or not all(_shows(d, c) for d, c in zip(got, row)):
                stale.append(want)
    return stale


# ------------------------------------------------------------------------------------------------ verdicts
def checks(results: dict) -> list[dict]:
    """Each claim of docs/validation.md ("Summary of checks") as a number, its tolerance and a verdict.

    Returns a list of ``{"check", "value", "tolerance", "relation", "passed"}``: ``value`` is the measured
    number (a relative difference unless said), ``relation`` says how it is compared with ``tolerance``
    (``"<="``: at most; ``">="``: at least; ``"in"``: inside the interval).  The tolerances are those the
    tests assert, with the measured values in docs/validation.md well inside them.
    """
    out = []

    def add(name, value, tolerance, relation="<="):
        value = float(value)
        if relation == "<=":
            ok = value <= tolerance
        elif relation == ">=":
            ok = value >= tolerance
        else:
            ok = tolerance[0] <= value <= tolerance[1]
        out.append({"check": name, "value": value, "tolerance": tolerance, "relation": relation,
                    "passed": bool(ok and np.isfinite(value))})

    fc = results["fem_convergence"]
    orders = [o for key in ("bare", "payload_r1") for o in fc[key]["observed_order"]]
    add("FEM converges at O(N^-4): observed order, modes 1-4, with and without payload (errors above round-off)",
        min(orders), (3.5, 4.5), "in")
    out[-1]["value_max"] = float(max(orders))
    out[-1]["passed"] = all(3.5 <= o <= 4.5 for o in orders)
    freq = results["frequencies"]["lengths"]
    add(f"FEM ({FEM_REFERENCE_ELEMENTS} elements) vs exact frequency equation, modes 1-6, r = 0.5-2 m",
        max(abs(e) for d in freq.values() for e in d["fem_error"][:6]), 2e-5)
    errors = [(r, n, e) for r, d in freq.items() for n, es in d["assumed_modes_error"].items() for e in es]
    add("assumed modes are upper bounds of the exact frequencies (smallest ω_n/ω_exact - 1)",
        min(e for _, _, e in errors), -1e-10, ">=")
    worst = 0.0
    for d in freq.values():
        ns = sorted(d["assumed_modes_error"], key=int)
        for a, b in zip(ns, ns[1:]):
            for ea, eb in zip(d["assumed_modes_error"][a], d["assumed_modes_error"][b]):
                worst = max(worst, eb - ea)
    add("assumed modes converge monotonically in n (largest increase of the error when a mode is added)",
        worst, 1e-12)
    for r in (1.0, 2.0):
        d = freq.get(r, freq.get(str(r)))
        if d is not None:
            e2 = d["assumed_modes_error"].get(2, d["assumed_modes_error"].get("2"))
            add(f"assumed modes, n = 2: first frequency at r = {r:g} m vs exact", abs(e2[0]), 5e-4)
    add("the plant's generated equations vs the direct assumed-modes evaluation, n = 1-4",
        max(v for d in freq.values() for v in d["plant_vs_assumed_modes"].values()), 1e-10)
    cmp_ = results["rotating"]["comparison"]
    add("rotating cantilever: FEM vs the published table (Hamza-Cherif & Houmat 2004)",
        max(abs(e) for e in cmp_["fem_error"]), 3e-5)
    top = max(cmp_["flexarm_error"], key=int)
    sel = [i for i, s in enumerate(cmp_["speed"]) if s <= 10]
    add(f"rotating cantilever: flexarm (n = {top}) vs the published table, spin Ω̄ <= 10",
        max(abs(cmp_["flexarm_error"][top][i]) for i in sel), 1e-3)
    spin = results["rotating"]["arm_spinning"]["rows"]
    add("flexarm's arm spinning (hub, payload) vs FEM with the same tension, first frequency, V and W",
        max(max(abs(r["flexarm_V"][0] / r["fem_flapwise"][0] - 1), abs(r["flexarm_W"][0] / r["fem_in_plane"][0] - 1))
            for r in spin), 3e-4)
    grav = results["gravity"]["rows"]
    add("gravity part of the axial force, both signs, vs FEM with the same axial force",
        max(max(abs(g["flexarm_report"] / g["fem_tension"] - 1), abs(g["flexarm_physical"] / g["fem_compression"] - 1))
            for g in grav), 1e-4)
    conv = results["base_run"]
    if conv["n"][-1] >= 3:  # below 3 modes the base run is not converged (n = 1 -> 2 moves V by ~5 %)
        change = conv["successive"]["tip_V"][-1] / conv["peak"]["tip_V"][-1]
        add(f"base run: change of the tip deflection V when mode {conv['n'][-1]} is added, relative to its peak",
            change, 0.02)
    failed_runs = [n for n, s in conv["status"].items() if s != "completed"]
    add("base runs of the mode study completed", len(failed_runs), 0)
    return out


def checks_text(rows: list[dict]) -> str:
    """One line per check: verdict, value, tolerance, what."""
    lines = []
    for c in rows:
        tol = c["tolerance"]
        rule = (f"in [{tol[0]:g}, {tol[1]:g}]" if c["relation"] == "in" else f"{c['relation']} {tol:.3g}")
        value = (f"{c['value']:.3g}…{c['value_max']:.3g}" if "value_max" in c else f"{c['value']:.3g}")
        lines.append(f"  {'PASS' if c['passed'] else 'FAIL'}  {value:>17}  (tolerance {rule})  {c['check']}")
    passed = sum(c["passed"] for c in rows)
    lines.append(f"{passed} of {len(rows)} checks passed")
    return "\n".join(lines)
