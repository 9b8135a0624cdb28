"""A plan: the resolved points of a sweep (or of any list of configurations) and the shape they fill.

Everything that runs goes through a :class:`Plan`: :func:`flexarm.sweep.run_sweep` makes one from a
:class:`~flexarm.sweep.spec.Sweep`, :func:`flexarm.sweep.run_configs` from a list of (label, RunConfig)
pairs.  The executor, the record, the tables and the dataset only see the plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import format_value
from ..json_values import jsonable
from ..parameters import RunConfig
from .spec import SweepError, SweepPoint, run_id


@dataclass
class Plan:
    """Resolved points and how they are laid out.

    Attributes
    ----------
    points : list of SweepPoint
        In order (the ``point`` column).
    spec : dict
        What made the points (the sweep's ``[sweep]`` table, or ``{"configs": n}``), kept in sweep.json.
    list_dim : str or None
        Name of the list dimension of the dataset (``"case"``, ``"sample"``) or None for a pure grid.
    list_size : int
        Entries of the list part (1 without one).
    grid : dict
        Grid variable -> values (last varying fastest); empty when the points are a list.
    kind : str
        ``"sweep"`` or ``"configs"``.
    """

    points: list
    spec: dict = field(default_factory=dict)
    list_dim: str | None = "case"
    list_size: int = 1
    grid: dict = field(default_factory=dict)
    kind: str = "sweep"

    @classmethod
    def from_sweep(cls, sweep) -> Plan:
        """The plan of a :class:`~flexarm.sweep.spec.Sweep` (every point validated; SweepError otherwise)."""
        points = sweep.resolve()
        shape = sweep.shape()
        return cls(points=points, spec=sweep.to_dict(), list_dim=shape["list_dim"], list_size=shape["list_size"],
                   grid=shape["grid"], kind="sweep")

    @classmethod
    def from_configs(cls, pairs, spec: dict | None = None) -> Plan:
        """The plan of ``(label, RunConfig)`` pairs; a label is a string (the ``label`` column) or a dict of
        column -> value (e.g. ``{"controller": "lqr", "arm": 3}``)."""
        points, problems = [], []
        for index, pair in enumerate(pairs):
            try:
                label, config = pair
            except (TypeError, ValueError):
                problems.append(f"item {index} = {format_value(pair)} is not a (label, RunConfig) pair")
                continue
            if not isinstance(config, RunConfig):  # input validation of the caller's pairs, not a plug-in probe
                problems.append(f"item {index} ({label!r}): config = {format_value(config)} "
                                f"({type(config).__name__}) is not a RunConfig")
                continue
            values = dict(label) if isinstance(label, dict) else {"label": str(label)}
            points.append(SweepPoint(index, values, (), config, run_id(config)))
        if problems:
            raise SweepError(problems)
        if not points:
            raise SweepError(["no configurations to run (an empty list)"])
        return cls(points=points, spec=jsonable(spec or {"configs": len(points)}), list_dim="case",
                   list_size=len(points), grid={}, kind="configs")

    def unique(self) -> dict:
        """run_id -> the first point with that configuration (each distinct configuration runs once)."""
        out: dict = {}
        for p in self.points:
            out.setdefault(p.run_id, p)
        return out

    def variables(self) -> list[str]:
        """Column names of the points' values, in order of first appearance."""
        names: list[str] = []
        for p in self.points:
            for k in p.values:
                if k not in names:
                    names.append(k)
        return names

    def batch_name(self, points) -> str:
        """What a batch of ``points`` runs, in words, for the task names an engine shows (Dask's dashboard):
        the scenario and the point, ``base-g0 point 3 (arm.EI=900, servo.frequency_scale=1)``, or the points,
        ``base-g0 points 4-11 (8 runs)``."""
        scenario = self.spec.get("scenario") if isinstance(self.spec, dict) else None
        scenario = str(scenario or (points[0].config.name if points else "flexarm"))
        if len(points) == 1:
            shown = ", ".join(f"{k}={format_value(v)}" for k, v in points[0].values.items())
            return f"{scenario} point {points[0].index}" + (f" ({shown[:160]})" if shown else "")
        indices = [p.index for p in points]
        if indices == list(range(indices[0], indices[0] + len(indices))):
            where = f"{indices[0]}-{indices[-1]}"
        else:
            where = ", ".join(str(i) for i in indices[:6]) + (", ..." if len(indices) > 6 else "")
        return f"{scenario} points {where} ({len(points)} runs)"

    def point_docs(self) -> list[dict]:
        """The points as sweep.json lists them (a config list also keeps each configuration: what ran)."""
        docs = []
        for p in self.points:
            doc = {"point": p.index, "run_id": p.run_id, "values": jsonable(p.values)}
            if self.kind == "configs":
                doc["config"] = jsonable(p.config.to_dict())
            else:
                doc["overrides"] = list(p.overrides)
            docs.append(doc)
        return docs
