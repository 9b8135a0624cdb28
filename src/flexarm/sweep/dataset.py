"""A sweep's results as an N-dimensional :class:`xarray.Dataset`, written as ``sweep.nc`` (``data`` extra).

One dimension per grid variable (its values as the coordinate), in the order of the spec, plus a list
dimension in front when the sweep has a list part: ``sample`` for drawn samples
(:mod:`flexarm.sweep.sampling`), ``case`` for explicit or zipped points and for
:func:`flexarm.sweep.run_configs` (the list variables, e.g. ``label``, are coordinates along it).

The file follows the CF conventions (``Conventions = "CF-1.11"``; a CF checker finds no error,
tests/test_cf_conventions.py): every variable has a ``long_name``, every number ``units`` (UDUNITS form,
``N*m^2``; ``"1"`` when dimensionless), and names are letters, digits and underscores, so a swept parameter
``arm.EI`` is the dimension and coordinate ``arm_EI`` (``ds.arm_EI``, ``ds.sel(arm_EI=500.0)``) whose
attribute ``parameter`` keeps the dotted name (:func:`flexarm.labels.netcdf_name`).  :func:`load_dataset`
gives a sweep.nc of an earlier version (dotted names) the same form.  Data variables:

``status``   "completed", "failed", "diverged" (the tip deflection ran away, :mod:`flexarm.validity.record`) or
             "not run" (interrupted before it ran)
``error``    why a failed run failed ("" otherwise)
``warning_kinds``  the kinds of the run's warnings (:mod:`flexarm.run_warnings`), each once, separated by spaces
             ("" when it warned of nothing; the sentences are in the record, ``records.jsonl``)
``run_id``   the run's configuration fingerprint
metrics      every metric of :mod:`flexarm.analysis.metrics` (float, with ``units`` and ``description``);
             NaN where the run failed or did not run, ``inf`` where an axis did not settle

The global attributes hold the spec (JSON), the flexarm version, the model fingerprint and the counts.
So ``ds.settling_time_phi.sel(arm_EI=500.0)`` is a curve over the other variables, and
``ds.where(ds.status == "completed")`` drops the failures.

The file is NetCDF-4 written by the netCDF4 library (Unidata's reference implementation; xarray's default
engine; read by ncdump, MATLAB ``ncread``, R and Julia alike), atomically (:func:`flexarm.fileio.atomic_path`),
without importing xarray in the sweep process.
:func:`load_dataset` (also ``flexarm.load_sweep(DIR)``) reads it back, or builds it from the record when
sweep.nc is absent (a sweep run without the ``data`` extra).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..version import __version__
from ..analysis.metrics import metric_description, metric_unit
from ..input_files import check_file
from ..interrupts import deferred
from ..labels import CF_CONVENTIONS, netcdf_name, udunits
from ..optional import require
from ..json_values import jsonable
from .spec import SweepPoint, variable_doc, variable_label
from .tables import metric_names, point_warning_kinds

__all__ = ["DATASET", "EXTRA", "build_dataset", "load_dataset", "save_dataset", "write_dataset"]

DATASET = "sweep.nc"
EXTRA = "data"
ENGINE = "netcdf4"
#: Largest sweep.nc that :func:`load_dataset` opens.
MAX_DATASET_BYTES = 16 << 30


def _xarray():
    xr = require("xarray", EXTRA, "the N-dimensional sweep dataset (flexarm.load_sweep)")
    require("netCDF4", EXTRA, "reading sweep.nc (NetCDF-4)")
    return xr


def _column(values: list):
    """A NumPy array for a coordinate: numbers stay numbers (missing: NaN), booleans booleans, text text,
    anything else (lists, tables, mixed kinds) its JSON text."""
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, (bool, np.bool_)) for v in present) and len(present) == len(values):
        return np.array(values, dtype=bool)
    if present and all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                       for v in present):
        if len(present) == len(values) and all(isinstance(v, (int, np.integer)) for v in present):
            return np.array(values, dtype=np.int64)
        return np.array([math.nan if v is None else float(v) for v in values], dtype=float)
    if all(isinstance(v, str) for v in present):
        return np.array(["" if v is None else v for v in values], dtype=object)
    return np.array(["" if v is None else json.dumps(jsonable(v)) for v in values], dtype=object)


def _number(value) -> float:
    if isinstance(value, str):
        try:
            return float(value)  # "inf"/"nan" as stored in strict JSON
        except ValueError:
            return math.nan
    if value is None or isinstance(value, bool):
        return math.nan if value is None else float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _attrs(unit: str | None, description: str, long_name: str) -> dict:
    """CF attributes of a variable: ``long_name`` always, ``units`` (UDUNITS; ``"1"`` when dimensionless) for
    numbers (``unit`` None: text, which has no units), ``description`` as flexarm's other files have it."""
    out = {"long_name": long_name}
    if unit is not None:
        out["units"] = udunits(unit)
    if description:
        out["description"] = description
    return out


def _names(variables) -> dict:
    """Variable -> its netCDF name (:func:`flexarm.labels.netcdf_name`, made unique: ``arm.EI`` -> ``arm_EI``)."""
    out, taken = {}, set()
    for v in variables:
        name, k = netcdf_name(v), 2
        while name in taken:
            name, k = f"{netcdf_name(v)}_{k}", k + 1
        out[v] = name
        taken.add(name)
    return out


def _variable_attrs(variable: str, values) -> dict:
    """Attributes of a swept variable's coordinate: a short ``long_name`` (the parameter's label: an axis label,
    not a paragraph), the whole description as ``description``, the dotted parameter name as ``parameter``."""
    unit, desc = variable_doc(variable)
    known = bool(desc)
    text = values.dtype == object
    attrs = _attrs(None if text else unit, ("swept: " + desc) if known else "",
                   variable_label(variable) if known else variable)
    if known:
        attrs["parameter"] = variable
    else:
        attrs["label"] = variable  # a column of a run_configs label (its name as given)
    return attrs


def _layout(plan, records: dict) -> tuple[dict, dict, dict]:
    """(coordinates, data variables, attributes) of the dataset, as ``name -> (dims, array, attrs)``."""
    grid = plan.grid
    names = list(grid)
    G = int(np.prod([len(v) for v in grid.values()])) if grid else 1
    L = plan.list_size if plan.list_dim else 1
    if L * G != len(plan.points):  # not a product after all: one point dimension
        list_dim, names, L, G = "point", [], len(plan.points), 1
        dims, shape = ["point"], [len(plan.points)]
    else:
        list_dim = plan.list_dim
        dims = ([list_dim] if list_dim else []) + names
        shape = ([L] if list_dim else []) + [len(grid[k]) for k in names]
    listed = [v for v in plan.variables() if v not in names] if list_dim else []
    cf = _names([*(d for d in (list_dim,) if d), "status", "error", "warning_kinds", "run_id", *names, *listed])
    dims, shape = tuple(cf[d] for d in dims), tuple(shape)
    coords = {}
    for k in names:
        values = _column(list(grid[k]))
        coords[cf[k]] = ((cf[k],), values, _variable_attrs(k, values))
    if list_dim:
        coords[cf[list_dim]] = ((cf[list_dim],), np.arange(L), _attrs("1", "", {
            "sample": "index of the drawn sample", "case": "index of the explicit point, zipped entry or "
            "configuration", "point": "index of the point in the sweep"}[list_dim]))
        firsts = [plan.points[i * G] for i in range(L)]
        for v in listed:
            values = _column([p.values.get(v) for p in firsts])
            coords[cf[v]] = ((cf[list_dim],), values, _variable_attrs(v, values))
    n = len(plan.points)
    status, error, warned, rid = (np.empty(n, dtype=object) for _ in range(4))
    metrics = metric_names(plan.points, records)
    values = {m: np.full(n, math.nan) for m in metrics}
    for i, p in enumerate(plan.points):
        rec = records.get(p.run_id)
        rid[i] = p.run_id
        status[i] = rec.get("status", "failed") if rec else "not run"
        error[i] = (rec.get("error") or "") if rec else ""
        warned[i] = " ".join(point_warning_kinds(rec))
        if rec and rec.get("status") == "completed":
            m = rec.get("metrics", {})
            for k in metrics:
                values[k][i] = _number(m.get(k))
    data = {
        "status": (dims, status.reshape(shape), _attrs(None, "completed, failed, diverged, or not run (interrupted)",
                                                      "status of the run")),
        "error": (dims, error.reshape(shape), _attrs(None, "why a failed run failed", "error of a failed run")),
        "warning_kinds": (dims, warned.reshape(shape), _attrs(None, "the kinds of the run's warnings, each once, "
                                                                    "separated by spaces (flexarm.run_warnings; "
                                                                    "the sentences in records.jsonl)",
                                                              "kinds of the run's warnings")),
        "run_id": (dims, rid.reshape(shape), _attrs(None, "fingerprint of the resolved configuration", "run id")),
    }
    for k in metrics:  # metric names are identifiers already (settling_time_phi, ...)
        desc = metric_description(k)
        data[k] = (dims, values[k].reshape(shape), _attrs(metric_unit(k), desc, desc or k.replace("_", " ")))
    counts = {s: int(np.sum(status == s)) for s in ("completed", "failed", "diverged", "not run")}
    attrs = {"Conventions": CF_CONVENTIONS, "title": "flexarm sweep", "source": f"flexarm {__version__}",
             "history": f"swept by flexarm {__version__}", "flexarm": __version__, "kind": plan.kind,
             "spec": json.dumps(plan.spec, ensure_ascii=False),
             "model": next((r.get("model", "") for r in records.values()), ""),
             "points": n, **{f"points_{k.replace(' ', '_')}": v for k, v in counts.items()},
             "points_warned": int(np.sum(warned != "")),
             "notes": "metrics are NaN where status is not 'completed'; inf = did not settle within the horizon; "
                      "definitions in flexarm.analysis.metrics and docs/sweeps.md"}
    return coords, data, attrs


def build_dataset(plan, records: dict):
    """The :class:`xarray.Dataset` of ``plan`` with ``records`` (see the module docstring)."""
    xr = _xarray()
    coords, data, attrs = _layout(plan, records)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _write_netcdf(path, coords: dict, data: dict, attrs: dict) -> None:
    """Write the layout with the netCDF4 library itself, in the form xarray reads back (coordinate variables
    named after their dimension, text as variable-length strings, booleans as int8 with ``dtype = "bool"``):
    the sweep process does not import xarray (~1.5 s) just to write a file."""
    import netCDF4

    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        for name, (dims, values, _) in coords.items():
            if dims == (name,):
                nc.createDimension(name, len(values))
        for dim, size in zip(*next(((d, v.shape) for d, v, _ in data.values()), ((), ()))):
            if dim not in nc.dimensions:
                nc.createDimension(dim, size)
        for name, (dims, values, var_attrs) in {**coords, **data}.items():
            extra = {}
            if values.dtype == bool:
                values, extra = values.astype(np.int8), {"dtype": "bool"}
            if values.dtype == object:
                var = nc.createVariable(name, str, dims)
                flat = np.array([str(v) for v in values.ravel()], dtype=object).reshape(values.shape)
                var[...] = flat
            else:
                var = nc.createVariable(name, values.dtype, dims, fill_value=False)
                var[...] = values
            var.setncatts({**var_attrs, **extra})
        coord_names = " ".join(k for k, (dims, _, _) in coords.items() if dims != (k,))
        for name in data:
            if coord_names:
                nc[name].setncattr("coordinates", coord_names)
        nc.setncatts(attrs)


def write_dataset(directory, plan, records: dict) -> str:
    """Write ``DIR/sweep.nc`` atomically; returns its path, or why it was not written (no ``data`` extra)."""
    from ..fileio import atomic_path
    from ..optional import MissingExtraError

    try:
        require("netCDF4", EXTRA, "writing the N-dimensional sweep dataset (sweep.nc)")
    except MissingExtraError as exc:
        return f"not written: {exc}"
    coords, data, attrs = _layout(plan, records)
    path = Path(directory) / DATASET
    with atomic_path(path, ".nc") as tmp:
        _write_netcdf(tmp, coords, data, attrs)
    return str(path)


def save_dataset(build, path, feature: str) -> str:
    """Write the :class:`xarray.Dataset` that ``build()`` returns to ``path`` (NetCDF-4, atomically); returns
    the path, or why it was not written when the ``data`` extra is missing (the analysis itself still ran).
    The stability maps and the trade-off curve are written this way, in the form of sweep.nc."""
    from ..fileio import atomic_path
    from ..optional import MissingExtraError

    try:
        require("netCDF4", EXTRA, f"writing {feature} (NetCDF-4)")
        ds = build()
    except MissingExtraError as exc:
        return f"not written: {exc}"
    # CF §2.5.1: a coordinate variable has no missing values, so no _FillValue (xarray gives every float one)
    encoding = {name: {"_FillValue": None} for name in ds.coords if ds[name].dtype.kind == "f"}
    with atomic_path(path, ".nc") as tmp, deferred():  # (flexarm.labelled.NETCDF_LOCKED)
        ds.to_netcdf(tmp, engine=ENGINE, encoding=encoding)
    return str(path)


def _plan_from_json(doc: dict):
    from .plan import Plan

    shape = doc.get("shape", {})
    points = [SweepPoint(p["point"], p.get("values", {}), tuple(p.get("overrides", ())), None, p["run_id"])
              for p in doc.get("points", [])]
    return Plan(points=points, spec=doc.get("spec", {}), list_dim=shape.get("list_dim"),
                list_size=shape.get("list_size", 1), grid=shape.get("grid", {}), kind=doc.get("kind", "sweep"))


def _upgrade(ds):
    """A sweep.nc of an earlier flexarm (before CF: variables named ``arm.EI``, display units ``N·m²``) in
    today's form: names without dots, the dotted name as ``parameter``, UDUNITS units, a ``long_name``.  A
    file of this version is returned as it is."""
    if "Conventions" in ds.attrs:
        return ds
    renames = {}
    for name in list(ds.variables):
        var = ds[name]
        desc = var.attrs.get("description", "")
        attrs = dict(var.attrs)
        if name in ds.coords and name != netcdf_name(name):
            renames[name] = netcdf_name(name)
            attrs["parameter" if desc.startswith("swept: ") else "label"] = name
        attrs.setdefault("long_name", variable_label(name) if desc.startswith("swept: ") else desc or name)
        if "units" in attrs:
            attrs["units"] = udunits(attrs["units"])
        elif var.dtype.kind in "fiub":
            attrs["units"] = "1"
        var.attrs = attrs
    return ds.rename(renames) if renames else ds


def load_dataset(directory):
    """The :class:`xarray.Dataset` of a results folder: ``DIR/sweep.nc``, or built from ``sweep.json`` and the
    record when there is no sweep.nc (a sweep run without the ``data`` extra, or interrupted early).

    Raises
    ------
    MissingExtraError
        Without xarray and netCDF4 (the ``data`` extra).
    SweepError
        If ``directory`` holds no sweep.
    """
    from .record import _read_sweep_json, read_records
    from .spec import SweepError

    xr = _xarray()
    directory = Path(directory)
    path = directory / DATASET
    if path.is_file():
        with deferred():  # (flexarm.labelled.NETCDF_LOCKED)
            return _upgrade(xr.load_dataset(check_file(path, "sweep dataset", MAX_DATASET_BYTES), engine=ENGINE))
    try:
        doc = _read_sweep_json(directory)
    except (OSError, ValueError):
        raise SweepError([f"{directory} holds no sweep results (no {DATASET}, no readable sweep.json)"]) from None
    return build_dataset(_plan_from_json(doc), read_records(directory))
