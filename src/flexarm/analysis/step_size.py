"""What sets an explicit integrator's step on a run: the fastest modes, DOP853's stability region, the steps taken.

An explicit method's step h is bounded twice: by *stability* (every eigenvalue λ of the linearised closed loop
must have hλ inside the method's stability region; for DOP853 that reaches |hλ| = :func:`dop853_stability_radius`
along the imaginary axis) and by *accuracy* (the error estimate against rtol, atol of every component it
follows). A mode that the motion does not excite (its amplitude below atol) still bounds h by stability, and
then the step sits at the stability limit, h|λ| ≈ the radius; a mode that is excited bounds h by accuracy
well inside it (an 8th-order step resolves a mode at ~1e-8 for h|λ| ≲ 1).  :func:`step_study` measures which
of the two sets a run's step: the eigenvalues of the linearised closed loop along the run (the point of each
output sample), the steps SciPy's DOP853 takes over the compiled right-hand side with the run's tolerances
(the compiled loop takes the same steps up to its step-size controller's PI term), and the energy of the
fastest flexible mode over time.

    python3 -m flexarm.analysis.step_size base-case1     # the table of docs/performance.md ("Case 1's step")

SI units: rad/s, Hz, s, J.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import _dop853 as tableau


def dop853_stability_function(z):
    """DOP853's stability function R(z) = 1 + z bᵀ (I − z A)⁻¹ 1 (12 stages, SciPy's coefficients)."""
    s = tableau.N_STAGES
    A = np.array(tableau.A, dtype=float)[:s, :s]
    b = np.array(tableau.A, dtype=float)[s, :s]  # the weights: row 12 of the extended tableau (SciPy: B = A[12, :12])
    z = np.asarray(z, dtype=complex)
    out = np.empty(z.shape, dtype=complex)
    for i, zi in np.ndenumerate(z):
        out[i] = 1.0 + zi * b @ np.linalg.solve(np.eye(s) - zi * A, np.ones(s))
    return out


def dop853_stability_radius(angle: float = math.pi / 2) -> float:
    """Largest ρ with |R(ρ e^{i·angle})| ≤ 1 on the ray from 0 (angle π/2: the imaginary axis, undamped modes)."""
    lo, hi = 0.1, 20.0
    rays = np.linspace(lo, hi, 2000)
    values = np.abs(dop853_stability_function(rays * np.exp(1j * angle)))
    outside = np.nonzero(values > 1.0 + 1e-12)[0]
    if not len(outside):
        return hi
    a, b = rays[max(outside[0] - 1, 0)], rays[outside[0]]
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if abs(dop853_stability_function(m * np.exp(1j * angle))) <= 1.0 + 1e-12 else (a, m)
    return a


def _closed_loop(config):
    from ..runner import build_controller, build_plant, initial_state

    plant = build_plant(config)
    controller = build_controller(config)
    q0, qd0 = initial_state(config, plant)
    return plant, controller, q0, qd0


def fastest_modes(plant, controller, q, qd, z, t: float, count: int = 2) -> list[dict]:
    """The ``count`` oscillatory eigenvalues of largest |λ| of the linearised closed loop at (t, q, q̇, z), one per
    conjugate pair, and the fastest real one if it is faster than the last of them, in order of |λ|: |λ| (rad/s
    and Hz), the damping ratio ζ (1: a real pole) and the coordinates of largest share in its eigenvector."""
    from ..linear.linearize import linearize_closed_loop

    ss = linearize_closed_loop(plant, controller, q, qd, z=z, t=t)
    values, vectors = np.linalg.eig(ss.A)
    names = list(ss.state_labels)
    out, real = [], 0
    for i in np.argsort(-np.abs(values)):
        if values[i].imag < 0:
            continue
        if values[i].imag == 0.0:  # one real pole (the fastest) beside the oscillatory modes
            real += 1
            if real > 1:
                continue
        share = np.abs(vectors[:, i])
        top = [names[j].removesuffix("_dot") for j in np.argsort(-share)[:3]]
        out.append({"abs": float(abs(values[i])), "hz": float(abs(values[i]) / (2 * math.pi)),
                    "angle": float(np.angle(values[i])), "oscillatory": bool(values[i].imag > 0.0),
                    "zeta": float(0.0 if abs(values[i].real) < 1e-9 * abs(values[i]) else -values[i].real / abs(values[i])), "components": list(dict.fromkeys(top))})
        if sum(m["oscillatory"] for m in out) == count:
            break
    return out


def scipy_steps(config, t_end: float, t0: float = 0.0, x0=None) -> np.ndarray:
    """The times of the steps SciPy's DOP853 takes over the compiled right-hand side of ``config``'s closed loop
    with its rtol and atol, from ``t0`` (state ``x0``, default the run's initial state) to ``t_end``."""
    from scipy.integrate import DOP853

    from ..compiled.loop import CompiledLoop

    plant, controller, q0, qd0 = _closed_loop(config)
    loop = CompiledLoop(plant, controller, purpose="rhs")
    if x0 is None:
        x0 = np.concatenate([q0, qd0, controller.initial_state()])
    solver = DOP853(loop.rhs, t0, np.asarray(x0, dtype=float), t_end, rtol=config.solver.rtol,
                    atol=config.solver.atol)
    times = [t0]
    while solver.status == "running":
        solver.step()
        times.append(solver.t)
    return np.array(times)


def flexible_modes(plant, result, r: float) -> list[dict]:
    """The flexible modes of the flexible coordinates' mass and stiffness (M, K) at the rigid configuration of
    the first sample with r (m), slowest first: ``{"w2"`` (ω², rad²/s²), ``"shape"`` (mass-normalised, over the
    flexible coordinates), ``"components"`` (the three coordinates of largest share)``}``.

    Coordinates that (M, K) do not couple (the two bending planes V and W at the rigid configuration) are solved
    apart: where two such sets share a frequency (a beam of equal bending stiffness in V and W) each keeps its
    own mode, ordered by the order of the coordinates, instead of the mix of the two that the eigensolver
    happens to return for a double eigenvalue (which differs with the machine's arithmetic)."""
    from scipy.sparse.csgraph import connected_components

    from ..linear.linearize import state_names
    from ..linear.operating_point import flexible_matrices

    Q = np.column_stack([result[c] for c in result.metadata["coordinates"]])
    k = int(np.argmin(np.abs(Q[:, 0] - r)))
    M, _, K = flexible_matrices(plant, Q[k], np.zeros(plant.dof))
    names = state_names(plant)[3 : plant.dof]
    scale = np.sqrt(np.outer(np.diag(M), np.diag(M))) + np.sqrt(np.abs(np.outer(np.diag(K), np.diag(K))))
    coupled = (np.abs(M) + np.abs(K)) > 1e-12 * scale
    _, block = connected_components(coupled, directed=False)
    modes = []
    for b in range(int(block.max()) + 1):
        idx = np.flatnonzero(block == b)
        w2, Y = _generalized_eigh(K[np.ix_(idx, idx)], M[np.ix_(idx, idx)])
        for i in range(len(idx)):
            shape = np.zeros(len(names))
            shape[idx] = Y[:, i]
            top = [names[j] for j in np.argsort(-np.abs(shape))[:3]]
            modes.append({"w2": float(w2[i]), "shape": shape, "components": top, "first": int(idx[0])})
    modes.sort(key=lambda m: m["w2"])
    i = 0
    while i < len(modes):  # a frequency shared (to 1e-9) by decoupled sets: in the order of their coordinates
        j = i + 1
        while j < len(modes) and modes[j]["w2"] - modes[i]["w2"] <= 1e-9 * abs(modes[j]["w2"]):
            j += 1
        modes[i:j] = sorted(modes[i:j], key=lambda m: m["first"])
        i = j
    return modes


def mode_energy(plant, result, r: float, mode: int = -1) -> np.ndarray:
    """Energy (J) of flexible mode ``mode`` (of :func:`flexible_modes` at r, slowest first: −1 the fastest) on
    every output sample: ½(η̇² + ω²η²)."""
    from ..linear.operating_point import flexible_matrices

    Q = np.column_stack([result[c] for c in result.metadata["coordinates"]])
    Qd = np.column_stack([result[c + "_dot"] for c in result.metadata["coordinates"]])
    k = int(np.argmin(np.abs(Q[:, 0] - r)))
    M, _, _ = flexible_matrices(plant, Q[k], np.zeros(plant.dof))
    m = flexible_modes(plant, result, r)[mode]
    eta = (Q[:, 3:] @ (M @ m["shape"]))
    eta_d = (Qd[:, 3:] @ (M @ m["shape"]))
    return 0.5 * (eta_d**2 + m["w2"] * eta**2)


def _generalized_eigh(K, M):
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    w2, Y = np.linalg.eigh(Li @ (0.5 * (K + K.T)) @ Li.T)
    return w2, Li.T @ Y


def step_study(scenario: str = "base-case1", overrides=(), t_steps: float = 1.0, windows=(0.0, 0.01, 0.1, 0.5, 1.0),
               late_windows=((5.0, 5.2), (9.8, 10.0))) -> dict:
    """Everything docs/performance.md's "Case 1's step" says: the fastest modes at the start and the goal, the
    DOP853 stability limit they put on h, the steps SciPy's DOP853 takes in time windows over [0, t_steps], and
    the energy of the fastest mode over the run (from the compiled run's output samples)."""
    from ..runner import run
    from ..scenarios import load_scenario

    config = load_scenario(scenario, list(overrides))
    plant, controller, q0, qd0 = _closed_loop(config)
    result = run(config)
    radius = dop853_stability_radius()
    points = []
    for label, k in (("start", 0), ("goal", -1)):
        q = np.array([result[c][k] for c in result.metadata["coordinates"]])
        qd = np.array([result[c + "_dot"][k] for c in result.metadata["coordinates"]])
        z = np.array([result[c][k] for c in ("z_r", "z_theta", "z_phi")]) if "z_r" in result.data else None
        modes = fastest_modes(plant, controller, q, qd, z, float(result.t[k]))
        for m in modes:  # the stability limit along the eigenvalue's own ray (the imaginary axis: undamped)
            m["h_stable"] = dop853_stability_radius(m["angle"]) / m["abs"]
        points.append({"point": label, "t": float(result.t[k]), "r": float(q[0]), "modes": modes})
    times = scipy_steps(config, t_steps)
    spans = [(times, a, b) for a, b in zip(windows[:-1], windows[1:])]
    names = result.metadata["coordinates"]
    for a, b in late_windows:  # restarted from the compiled run's sample at a (its first steps find h again)
        k = int(np.argmin(np.abs(result.t - a)))
        x = [result[c][k] for c in names] + [result[c + "_dot"][k] for c in names]
        x += [result[c][k] for c in ("z_r", "z_theta", "z_phi") if c in result.data]
        spans.append((scipy_steps(config, b, float(result.t[k]), x), a + 0.1 * (b - a), b))
    rows = []
    for ts, a, b in spans:
        h = np.diff(ts)
        sel = (ts[1:] > a) & (ts[1:] <= b)
        hw = h[sel]
        rows.append({"from": a, "to": b, "steps": int(sel.sum()), "h_median": float(np.median(hw)),
                     "h_max": float(np.max(hw)), "h_omega": float(np.median(hw) * points[0]["modes"][0]["abs"]),
                     "h_lam_goal": float(np.median(hw) * points[-1]["modes"][0]["abs"])})
    energy = mode_energy(plant, result, float(q0[0]), -1)
    energy2 = mode_energy(plant, result, float(q0[0]), -2)
    energy_modes = [m["components"] for m in flexible_modes(plant, result, float(q0[0]))[-2:]][::-1]
    total = np.abs(result["energy_kinetic"]) + np.abs(result["energy_strain"])
    marks = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0]
    at = [int(np.argmin(np.abs(result.t - m))) for m in marks if m <= result.t[-1]]
    energies = [{"t": float(result.t[k]), "energy": float(energy[k]), "energy2": float(energy2[k])} for k in at]
    return {"scenario": scenario, "rtol": config.solver.rtol, "atol": config.solver.atol,
            "steps": result.solver_stats["steps"], "rhs_evaluations": result.solver_stats["rhs_evaluations"],
            "t_end": float(result.t[-1]), "radius": radius, "points": points, "windows": rows,
            "energy": energies, "energy_modes": energy_modes, "energy_peak_after_0.5s": float(np.max(energy[result.t >= 0.5])),
            "system_energy_scale": float(np.max(total))}


def markdown(study: dict) -> str:
    """The tables of docs/performance.md's "Case 1's step" (``tests/test_step_size_docs.py`` checks them)."""
    lines = [f"DOP853 stability radius on the imaginary axis: |hλ| ≤ {study['radius']:.3f}.", "",
             "| point | t [s] | r [m] | eigenvalue | \\|λ\\| [rad/s] | [Hz] | ζ | its coordinates | stable h ≤ [µs] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for p in study["points"]:
        for i, m in enumerate(p["modes"]):
            lines.append(f"| {p['point'] if i == 0 else ''} | {p['t']:.2f} | {p['r']:.3f} | {i + 1} | {m['abs']:.0f} | "
                         f"{m['hz']:.1f} | {m['zeta']:.2g} | {', '.join(m['components'])} | "
                         f"{m['h_stable'] * 1e6:.0f} |")
    lines += ["", "| window [s] | DOP853 steps | median h [µs] | largest h [µs] | median h·\\|λ₁(start)\\| | "
              "median h·\\|λ₁(goal)\\| |", "|---|---|---|---|---|---|"]
    for w in study["windows"]:
        lines.append(f"| {w['from']:g}–{w['to']:g} | {w['steps']} | {w['h_median'] * 1e6:.0f} | {w['h_max'] * 1e6:.0f} | "
                     f"{w['h_omega']:.2f} | {w['h_lam_goal']:.2f} |")
    first, second = (", ".join(c) for c in study["energy_modes"])
    lines += ["", f"| t [s] | energy of the fastest flexible mode of (M, K) at r(0), in {first} [J] | of the second "
              f"fastest, in {second} [J] |", "|---|---|---|"]
    for e in study["energy"]:
        lines.append(f"| {e['t']:.2f} | {e['energy']:.2e} | {e['energy2']:.2e} |")
    return "\n".join(lines)


def main(argv=None) -> int:  # pragma: no cover - a script
    import sys

    argv = sys.argv[1:] if argv is None else argv
    study = step_study(argv[0] if argv else "base-case1")
    print(f"{study['scenario']}: {study['steps']} steps, {study['rhs_evaluations']} RHS evaluations over "
          f"{study['t_end']:g} s (compiled loop; rtol {study['rtol']:g}, atol {study['atol']:g})")
    print(markdown(study))
    print(f"\nlargest energy of the fastest mode after 0.5 s: {study['energy_peak_after_0.5s']:.2e} J "
          f"(the arm's kinetic + strain energy reaches {study['system_energy_scale']:.2e} J)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
