"""Results as labelled data: an xarray Dataset, a pandas DataFrame, and NetCDF files (``timeseries.nc``).

    ds = result.to_xarray()                 # Dataset on t; every column a variable with units, description
    ds["q11"].attrs["units"], ds.attrs["arm.EI"]
    df = result.to_dataframe()              # DataFrame indexed by t; df.attrs["units"]
    write_netcdf(result, "run/timeseries.nc")
    flexarm.load_run("run")                 # any run folder (CSV or NetCDF) back into a SimulationResult

The Dataset follows the CF conventions where they apply (``units``, ``long_name`` on every variable); the
configuration of the run is flattened into dataset attributes (``"arm.EI" = 1121.9``, booleans as
``"true"``/``"false"``, lists as JSON text, as netCDF attributes hold no booleans or nested tables), and the
whole run record (``run.json`` without the column list) is kept verbatim as JSON text in the attribute
``flexarm_run_record``, so a ``timeseries.nc`` read alone gives back the same result.

Needs the ``data`` extra (xarray, netCDF4; pandas comes with xarray): ``pip install 'flexarm[data]'``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .fileio import atomic_path
from .labels import describe, text_symbol
from .optional import require

__all__ = ["to_xarray", "to_dataframe", "write_netcdf", "read_netcdf", "require_netcdf", "NETCDF_ENGINE", "RECORD_ATTRIBUTE"]

NETCDF_ENGINE = "netcdf4"
"""xarray engine for ``timeseries.nc``: Unidata's netCDF4 library (NetCDF-4/HDF5 files any netCDF tool reads)."""

RECORD_ATTRIBUTE = "flexarm_run_record"
"""Dataset attribute holding the run record (``run.json`` without ``columns``) as JSON text."""


def _attribute_value(value):
    """``value`` as a netCDF attribute: numbers and strings as they are, booleans as "true"/"false",
    None as "none", lists of numbers as arrays (an empty or mixed list as JSON text)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, (int, float, str)):
        return value
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                           for v in value):
        return np.asarray(value, dtype=float)
    return json.dumps(value, ensure_ascii=False)


def to_xarray(result):
    """The result as an :class:`xarray.Dataset` on the dimension ``t`` (s).

    Every column is a variable with attributes ``units`` (as in ``run.json``), ``long_name`` (the report's
    symbol, e.g. ``θ``) and ``description`` (what it is, with the unit); the run's status, name and
    configuration (flattened, ``"arm.EI"``) are dataset attributes.

    Raises
    ------
    flexarm.optional.MissingExtraError
        If xarray is not installed (the ``data`` extra).
    """
    xr = require("xarray", "data", "labelled results (to_xarray, --format netcdf)")
    from .results import flatten, jsonable

    record = {k: v for k, v in result.run_record().items() if k != "columns"}
    coords = {"t": ("t", np.asarray(result.t, dtype=float),
                    {"units": result.units.get("t", "s"), "long_name": "t", "description": describe("t", "s")})}
    variables = {}
    for name, values in result.data.items():
        if name == "t":
            continue
        unit = result.units.get(name, "")
        variables[name] = ("t", np.asarray(values, dtype=float),
                           {"units": unit, "long_name": text_symbol(name), "description": describe(name, unit)})
    meta = result.metadata
    attrs = {
        "title": f"flexarm run '{meta.get('name', '')}'",
        "source": f"flexarm {record['versions'].get('flexarm')}",
        "name": str(meta.get("name", "")),
        "description": str(meta.get("description", "")),
        "status": result.status,
        "message": result.message,
        "coordinates_of_the_arm": " ".join(meta.get("coordinates", [])),
    }
    attrs.update({k: _attribute_value(v) for k, v in flatten(jsonable(meta.get("config", {}))).items()})
    attrs[RECORD_ATTRIBUTE] = json.dumps(jsonable(record), allow_nan=False, ensure_ascii=False)
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def to_dataframe(result):
    """The result as a :class:`pandas.DataFrame` indexed by ``t`` (s), one column per result column.

    ``df.attrs`` holds ``units`` and ``descriptions`` (column -> text) and the run's ``name`` and ``status``.

    Raises
    ------
    flexarm.optional.MissingExtraError
        If pandas is not installed (the ``data`` extra).
    """
    pd = require("pandas", "data", "SimulationResult.to_dataframe()")
    frame = pd.DataFrame({k: np.asarray(v, dtype=float) for k, v in result.data.items() if k != "t"},
                         index=pd.Index(np.asarray(result.t, dtype=float), name="t"))
    frame.attrs = {
        "units": dict(result.units),
        "descriptions": {k: describe(k, u) for k, u in result.units.items()},
        "name": result.metadata.get("name", ""),
        "status": result.status,
    }
    return frame


def require_netcdf() -> None:
    """Raise :class:`~flexarm.optional.MissingExtraError` (naming the ``data`` extra) unless xarray and netCDF4
    import: called before a run whose output is NetCDF, so a missing package is said before simulating."""
    require("xarray", "data", "NetCDF output (--format netcdf)")
    require("netCDF4", "data", "NetCDF output (--format netcdf)")


def write_netcdf(result, path) -> Path:
    """Write :func:`to_xarray` of ``result`` to ``path`` (NetCDF-4), atomically; return the path.

    The file goes to a temporary sibling first and is renamed over ``path`` only when complete.
    """
    require_netcdf()
    path = Path(path)
    dataset = to_xarray(result)
    with atomic_path(path, ".nc") as tmp:
        dataset.to_netcdf(tmp, engine=NETCDF_ENGINE, format="NETCDF4")
    return path


def read_netcdf(path):
    """Read a ``timeseries.nc`` written by :func:`write_netcdf`: ``(data, units, record)``.

    ``data`` maps column name -> samples (``t`` first, then the columns in file order), ``units`` column ->
    unit, ``record`` the run record kept in the file (``{}`` if the file has none).
    """
    xr = require("xarray", "data", "reading timeseries.nc")
    require("netCDF4", "data", "reading timeseries.nc")
    with xr.open_dataset(path, engine=NETCDF_ENGINE) as ds:
        data = {"t": np.asarray(ds["t"].values, dtype=float)}
        units = {"t": str(ds["t"].attrs.get("units", "s"))}
        for name in ds.data_vars:
            data[name] = np.asarray(ds[name].values, dtype=float)
            units[name] = str(ds[name].attrs.get("units", ""))
        record = json.loads(ds.attrs[RECORD_ATTRIBUTE]) if RECORD_ATTRIBUTE in ds.attrs else {}
    return data, units, record

