"""Stability map of the closed loop over two parameters, from closed-loop eigenvalues along the trajectory.

**Operating points.**  A run steers the rigid coordinates from their initial values x₀ = (r₀, θ₀, φ₀) to
the references x_ref.  The map samples ``points`` frozen configurations on that path,

    x_k = x₀ + s_k (x_ref − x₀),   s_k = k/(points − 1),   k = 0 … points − 1,

each held as an equilibrium of the closed loop: rigid rates ``rates`` (default zero), the flexible
coordinates at their (steady) static equilibrium (:func:`flexarm.linear.operating_point.steady_equilibrium`), and
the integrator states z set so that the servo supplies exactly the holding input (zero for a leadscrew
axis, the static generalized force for a free one).  Leadscrews are linearized as driven (see
:mod:`flexarm.linear.linearize`).  The growth rate of a point is σ = max Re λ of its closed-loop matrix;
the map's value at a parameter pair is the largest σ over the operating points, and its verdict

* ``"unstable"``: σ > tol (a perturbation grows like e^{σt} at that configuration),
* ``"neutral"``: |σ| <= tol (undamped modes: the flexible modes that the servo neither sees nor damps,
  e.g. the in-plane V modes behind the leadscrew θ axis),
* ``"stable"``: σ < −tol,

with tol = ``tolerance`` · max(1, max |λ|).

**What the map can and cannot say.**  It is exact for small perturbations about each *frozen*
configuration held at rest.  It does not contain the transient: the large accelerations and rates of the
step response (parametric excitation by the changing length r, Coriolis and centrifugal loads, the report's
eq. 37 load, which vanishes at rest), nor the time variation of the configuration itself; a frozen-time
eigenvalue criterion is neither necessary nor sufficient for a time-varying system.  An "unstable" point
means the arm cannot be held at that configuration; a "stable" map says a slow motion is stable, not that
a fast one is.  Points are checked with nonlinear simulations in ``tests/test_stability.py`` and
``benchmarks/stability_checks.py`` (the checks docs/analysis.md quotes, recorded).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..plant import FlexibleArm
from ..runner import build_controller
from ..linear.linearize import closed_loop_jacobians
from ..linear.operating_point import holding_state
from .modal import configured, eigen_summary

DEFAULT_MAPS = (("servo_scale", "arm.EI"), ("servo_scale", "arm.mp"))
VERDICTS = ("stable", "neutral", "unstable")


def operating_points(config, points: int = 5, rates=(0.0, 0.0, 0.0)) -> list[np.ndarray]:
    """Rigid configurations (r m, θ rad, φ rad) on the straight path from ``config.initial`` to
    ``config.reference`` (see the module docstring)."""
    if int(points) < 1:
        raise ParameterError(f"points = {points!r} is out of range: must be >= 1")
    x0 = np.array([config.initial.r, config.initial.theta, config.initial.phi])
    xr = np.array([config.reference.r, config.reference.theta, config.reference.phi])
    s = np.linspace(0.0, 1.0, int(points)) if int(points) > 1 else np.array([1.0])
    return [x0 + sk * (xr - x0) for sk in s]


@dataclass
class PointStability:
    """Closed-loop eigenvalues at one operating point."""

    rigid: np.ndarray
    growth_rate: float
    eigenvalues: list

    def to_dict(self) -> dict:
        return {"r": float(self.rigid[0]), "theta": float(self.rigid[1]), "phi": float(self.rigid[2]),
                "growth_rate": self.growth_rate, "eigenvalues": self.eigenvalues}


def verdict(growth_rate: float, scale: float, tolerance: float = 1e-7) -> str:
    """``"unstable"``, ``"neutral"`` or ``"stable"`` for the largest real part ``growth_rate`` (1/s)."""
    tol = tolerance * max(1.0, scale)
    return "unstable" if growth_rate > tol else ("neutral" if growth_rate >= -tol else "stable")


def trajectory_stability(config, points: int = 5, rates=(0.0, 0.0, 0.0), controller=None,
                         leadscrew: str = "driven", tolerance: float = 1e-7, plant=None, details: bool = True) -> dict:
    """Closed-loop eigenvalues at the operating points of ``config`` (see the module docstring).

    Returns a dict: ``growth_rate`` (largest Re λ over the points, 1/s), ``verdict``, ``worst_point`` and
    ``points`` (per point: configuration, growth rate and, with ``details``, eigenvalues with ω_n and ζ).
    """
    plant = plant or FlexibleArm.from_config(config)
    controller = controller or build_controller(config)
    results = []
    scale = 1.0
    for rigid in operating_points(config, points, rates):
        q, qd, z = holding_state(plant, controller, rigid, rates)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # (a loop that overflows: refused below)
            lin = closed_loop_jacobians(plant, controller, q, qd, z, t=np.inf, leadscrew=leadscrew)
        if not np.isfinite(lin.A).all():  # (arm.A2 = 1e300: numpy's "Array must not contain infs or NaNs" traceback)
            raise ParameterError(f"the closed loop held at r = {rigid[0]:g} m, θ = {rigid[1]:g}, φ = {rigid[2]:g} rad "
                                 "has no finite linear model in double precision: the arm's or the controller's "
                                 "parameters are out of any physical range (flexarm config shows them)")
        lam = np.linalg.eigvals(lin.A)
        scale = max(scale, float(np.abs(lam).max()))
        results.append(PointStability(rigid, float(lam.real.max()),
                                      eigen_summary(lin.A, lin.state_names) if details else []))
    worst = max(results, key=lambda p: p.growth_rate)
    return {"growth_rate": worst.growth_rate, "verdict": verdict(worst.growth_rate, scale, tolerance),
            "worst_point": worst.to_dict(), "points": [p.to_dict() for p in results]}


@dataclass
class StabilityMap:
    """Largest closed-loop growth rate (1/s) over a grid of two parameters.

    ``growth[i, j]`` belongs to ``x_values[j]``, ``y_values[i]``; ``verdicts`` likewise.
    """

    x_name: str
    y_name: str
    x_values: np.ndarray
    y_values: np.ndarray
    growth: np.ndarray
    verdicts: np.ndarray
    marks: dict = field(default_factory=dict)  # name -> (x, y, growth, verdict)
    definition: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "x": {"name": self.x_name, "values": self.x_values.tolist()},
            "y": {"name": self.y_name, "values": self.y_values.tolist()},
            "growth_rate_per_s": self.growth.tolist(),
            "verdicts": self.verdicts.tolist(),
            "marks": {k: {"x": v[0], "y": v[1], "growth_rate_per_s": v[2], "verdict": v[3]}
                      for k, v in self.marks.items()},
            "definition": self.definition,
        }

    def to_dataset(self):
        """The map as an :class:`xarray.Dataset` in the form of a sweep's ``sweep.nc``, following the CF
        conventions: one dimension per parameter (``y_name``, ``x_name`` as netCDF names, ``arm.EI`` ->
        ``arm_EI``, the dotted name kept in the coordinate's ``parameter`` attribute), ``growth_rate`` (1/s)
        and ``verdict``; every variable with a ``long_name``, every number with UDUNITS ``units``; the marks
        and the definition as JSON attributes.  Needs the ``data`` extra."""
        import json

        from ..version import __version__
        from ..labels import CF_CONVENTIONS, netcdf_name, udunits
        from ..optional import require
        from ..sweep.spec import variable_doc, variable_label

        xr = require("xarray", "data", "the stability map as a dataset")
        x_dim, y_dim = netcdf_name(self.x_name), netcdf_name(self.y_name)

        def coord(name, values):
            unit, desc = ("1", "factor on every servo natural frequency, integral gains × its cube") \
                if name == "servo_scale" else variable_doc(name)
            return (netcdf_name(name), np.asarray(values, dtype=float),
                    {"long_name": "servo frequency scale" if name == "servo_scale" else variable_label(name),
                     "units": udunits(unit), "parameter": name, "description": desc})

        return xr.Dataset(
            {"growth_rate": ((y_dim, x_dim), self.growth,
                             {"long_name": "largest closed-loop growth rate", "units": "1/s",
                              "description": "largest real part of the closed-loop eigenvalues over the "
                                             "operating points"}),
             "verdict": ((y_dim, x_dim), self.verdicts.astype(str).astype(object),
                         {"long_name": "stability verdict",
                          "description": "stable, neutral or unstable (flexarm.analysis.stability.verdict)"})},
            coords={x_dim: coord(self.x_name, self.x_values), y_dim: coord(self.y_name, self.y_values)},
            attrs={"Conventions": CF_CONVENTIONS, "title": "flexarm stability map", "source": f"flexarm {__version__}",
                   "history": f"computed by flexarm {__version__} (flexarm.analysis.stability)",
                   "x": self.x_name, "y": self.y_name,
                   "marks": json.dumps(self.to_dict()["marks"]), "definition": json.dumps(self.definition)})

    @classmethod
    def from_dataset(cls, ds) -> "StabilityMap":
        """The map of :meth:`to_dataset` (e.g. read back from its NetCDF file; a file of an earlier version,
        with the dotted parameter names as dimensions, too)."""
        import json

        from ..labels import netcdf_name

        x, y = ds.attrs["x"], ds.attrs["y"]
        xd, yd = (netcdf_name(n) if netcdf_name(n) in ds.dims else n for n in (x, y))
        marks = {k: (v["x"], v["y"], v["growth_rate_per_s"], v["verdict"])
                 for k, v in json.loads(ds.attrs.get("marks", "{}")).items()}
        return cls(x, y, ds[xd].values.astype(float), ds[yd].values.astype(float),
                   ds["growth_rate"].transpose(yd, xd).values.astype(float),
                   ds["verdict"].transpose(yd, xd).values.astype(object), marks,
                   json.loads(ds.attrs.get("definition", "{}")))

    def write_dataset(self, path) -> str:
        """Write :meth:`to_dataset` as NetCDF (atomically); returns the path, or why not (no ``data`` extra)."""
        from ..sweep.dataset import save_dataset

        return save_dataset(self.to_dataset, path, "the stability map")

    def boundary(self) -> list[dict]:
        """Per x value, the y values where the verdict switches between unstable and not (the midpoint of the
        two grid values, geometric on a positive grid), with the side that is unstable."""
        out = []
        yv = self.y_values
        for j, x in enumerate(self.x_values):
            bad = self.verdicts[:, j] == "unstable"
            switches = []
            for i in np.flatnonzero(bad[1:] != bad[:-1]):
                y = float(np.sqrt(yv[i] * yv[i + 1]) if yv[i] > 0 and yv[i + 1] > 0 else 0.5 * (yv[i] + yv[i + 1]))
                switches.append({"y": y, "unstable_side": "below" if bad[i] else "above"})
            out.append({"x": float(x), "switches": switches, "all_unstable": bool(bad.all())})
        return out


def scenario_value(config, name: str) -> float:
    """Value of a map parameter in ``config`` (``servo_scale`` is relative to the scenario itself: 1)."""
    if name == "servo_scale":
        return 1.0
    key = {"EI": "arm.EI", "mp": "arm.mp", "payload": "arm.mp"}.get(name, name)
    section, attr = key.split(".", 1)
    return float(getattr(getattr(config, section), attr))


def stability_map(config, x_name: str, x_values, y_name: str, y_values, points: int = 5,
                  rates=(0.0, 0.0, 0.0), tolerance: float = 1e-7, marks: dict | None = None,
                  progress=None) -> StabilityMap:
    """Closed-loop stability of ``config`` over a grid of two parameters (see :func:`configured`).

    Parameters
    ----------
    config : flexarm.parameters.RunConfig
        The run whose operating points are used (its initial state and references).
    x_name, y_name : str
        ``servo_scale`` or a dotted configuration key (``arm.EI``, ``arm.mp``, ``servo.omega_phi``, …).
    marks : dict, optional
        name -> (x, y): points to evaluate and mark (e.g. the report's ``soft`` and ``fast`` runs).
    progress : callable, optional
        ``progress(done, total)`` after each grid point.
    """
    xv = np.asarray(x_values, dtype=float)
    yv = np.asarray(y_values, dtype=float)
    growth = np.empty((yv.size, xv.size))
    verdicts = np.empty((yv.size, xv.size), dtype=object)
    total, done = xv.size * yv.size, 0
    for i, y in enumerate(yv):
        cfg_y = configured(config, y_name, y)
        for j, x in enumerate(xv):
            cfg = configured(cfg_y, x_name, x)
            try:
                res = trajectory_stability(cfg, points, rates, tolerance=tolerance, details=False)
            except ParameterError as exc:  # (the grid's point named: arm.mp = 1e300 said only "a parameter")
                raise ParameterError(f"the map's point {x_name} = {x:g}, {y_name} = {y:g}: {exc}") from None
            growth[i, j] = res["growth_rate"]
            verdicts[i, j] = res["verdict"]
            done += 1
            if progress:
                progress(done, total)
    marked = {}
    for name, (mx, my) in (marks or {}).items():
        cfg = configured(configured(config, y_name, my), x_name, mx)
        res = trajectory_stability(cfg, points, rates, tolerance=tolerance)
        marked[name] = (float(mx), float(my), res["growth_rate"], res["verdict"])
    definition = {
        "operating_points": points, "rates": list(map(float, rates)), "tolerance": tolerance,
        "path": "x_k = x0 + s_k (x_ref - x0), s_k = k/(points-1), held at rest with the servo's holding input",
        "growth_rate": "max over the operating points of max Re(eigenvalue) of the closed loop (1/s)",
        "servo_scale": "every servo omega times the scale, every integral gain times scale^3",
    }
    return StabilityMap(x_name, y_name, xv, yv, growth, verdicts, marked, definition)


def perturbation_check(config, rigid, t_end: float = 6.0, amplitude: float = 1e-4, coordinate: str | None = None,
                       rates=(0.0, 0.0, 0.0)) -> dict:
    """Check one operating point with the full nonlinear model: the closed loop is held at ``rigid`` (the
    references set to it, integrators at their holding values), the state is displaced along the
    least-stable closed-loop eigenvector (or, with ``coordinate`` e.g. ``"q21"``, that coordinate alone)
    so that the flexible coordinates move by ``amplitude`` (m), and the run's envelope growth is compared
    with the linear growth rate.

    Returns a dict with ``linear_growth_rate`` (1/s), ``nonlinear_growth_rate`` (1/s, least-squares slope
    of log max‖q_f − q_f,eq‖ over six successive windows), ``amplification`` (last window peak / initial
    peak) and the run status.
    """
    import dataclasses

    from ..simulator import simulate

    rigid = np.asarray(rigid, dtype=float)
    ref = dataclasses.replace(config.reference, r=float(rigid[0]), theta=float(rigid[1]), phi=float(rigid[2]))
    cfg = dataclasses.replace(config, reference=ref)
    plant = FlexibleArm.from_config(cfg)
    controller = build_controller(cfg)
    q, qd, z = holding_state(plant, controller, rigid, rates)
    labels = list(plant.coordinate_labels)
    lin = closed_loop_jacobians(plant, controller, q, qd, z, t=np.inf)
    sigma = float(np.linalg.eigvals(lin.A).real.max())
    lam, vec = np.linalg.eig(lin.A)
    if coordinate is None:
        v = vec[:, int(np.argmax(lam.real))]
        v = (v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v[3 : plant.dof])) + 3]))).real
    else:
        v = np.zeros(lin.A.shape[0])
        v[labels.index(coordinate)] = 1.0
    v = v * amplitude / np.linalg.norm(v[3 : plant.dof])
    d = plant.dof
    res = simulate(plant, controller, q + v[:d], qd + v[d : 2 * d], t_end=t_end, output_step=0.01,
                   z0=z + v[2 * d :], rtol=1e-8, atol=1e-11)
    flex = np.array([res[c] for c in labels[3:]])  # (2n, samples)
    tip = np.linalg.norm(flex - q[3:, None], axis=0)  # distance of the modal coordinates from equilibrium, m
    windows = np.array_split(np.arange(len(res.t)), 6)
    peaks = np.array([tip[w].max() for w in windows])
    centres = np.array([res.t[w].mean() for w in windows])
    slope = float(np.polyfit(centres, np.log(peaks), 1)[0])
    return {"rigid": rigid.tolist(), "coordinate": coordinate, "amplitude": amplitude, "t_end": t_end,
            "linear_growth_rate": sigma, "nonlinear_growth_rate": slope,
            "amplification": float(peaks[-1] / peaks[0]), "status": res.status}


def nominal_trajectory_growth(config, output_step: float = 0.05) -> dict:
    """Frozen-time growth rate along the nominal (rigid-body) trajectory, rates and accelerations included.

    The rigid model (modes.n = 0) of ``config`` is simulated with its servo; at every sample the flexible
    closed loop is linearized about (r, θ, φ, their rates, z, t) with the flexible coordinates at zero, and
    σ(t) = max Re λ is recorded.  This is a frozen-time indicator of the transient (e.g. a retracting beam
    gains vibration energy), not a stability proof for the time-varying system.

    Returns ``t`` (s), ``growth_rate`` (1/s), its peak and time, and ``integrated`` = ∫ max(σ, 0) dt (the log
    of the largest growth factor the frozen rates would allow).
    """
    import dataclasses

    from ..runner import run

    rigid_cfg = dataclasses.replace(config, modes=dataclasses.replace(config.modes, n=0),
                                    solver=dataclasses.replace(config.solver, output_step=output_step))
    nominal = run(rigid_cfg)
    plant = FlexibleArm.from_config(config)
    controller = build_controller(config)
    sigma = []
    for k, t in enumerate(nominal.t):
        q = np.zeros(plant.dof)
        qd = np.zeros(plant.dof)
        q[:3] = [nominal[c][k] for c in ("r", "theta", "phi")]
        qd[:3] = [nominal[c + "_dot"][k] for c in ("r", "theta", "phi")]
        z = np.array([nominal[c][k] for c in controller.state_names])
        lin = closed_loop_jacobians(plant, controller, q, qd, z, t=float(t))
        sigma.append(float(np.linalg.eigvals(lin.A).real.max()))
    sigma = np.array(sigma)
    k = int(np.argmax(sigma))
    positive = np.clip(sigma, 0, None)
    integrated = float(np.sum(0.5 * (positive[1:] + positive[:-1]) * np.diff(nominal.t)))
    return {"t": nominal.t.tolist(), "growth_rate": sigma.tolist(), "peak": float(sigma[k]),
            "peak_time": float(nominal.t[k]), "integrated": integrated}
