"""Results as labelled data: an xarray Dataset, a pandas DataFrame, and NetCDF files (``timeseries.nc``).

    ds = result.to_xarray()                 # Dataset on t; every column a variable with units, description
    ds["q11"].attrs["units"], ds.attrs["arm_EI"]     # (or ds.arm_EI): the parameter arm.EI
    df = result.to_dataframe()              # DataFrame indexed by t; df.attrs["units"]
    write_netcdf(result, "run/timeseries.nc")
    flexarm.load_run("run")                 # any run folder (CSV or NetCDF) back into a SimulationResult

The Dataset follows the CF conventions (``Conventions = "CF-1.11"``; a CF checker finds no error in
``timeseries.nc``, tests/test_cf_conventions.py): ``t`` is the time coordinate (``standard_name = "time"``,
``axis = "T"``, seconds from the start of the run, no fill value; in the file its units name a nominal
reference date, as CF time needs one: :data:`FILE_TIME`), every variable has ``units`` (UDUNITS
form: ``N*m``, ``rad/s``; ``"1"`` for a dimensionless column) and ``long_name`` (the report's symbol, e.g.
``θ``, as figures label it) and a ``description`` (what it is, with the unit).  The configuration of the run
is flattened into dataset attributes named without dots (CF §2.3: ``arm_EI = 1121.9`` for the parameter
``arm.EI``; booleans as ``"true"``/``"false"``, lists as JSON text, as netCDF attributes hold no booleans or
nested tables), and the whole run record (``run.json`` without the column list, the configuration with its
dotted names included) is kept verbatim as JSON text in the attribute ``flexarm_run_record``, so a
``timeseries.nc`` read alone gives back the same result.  :func:`read_netcdf` reads the files of earlier
flexarm versions too (dotted attribute names, no ``Conventions``).

Needs the ``data`` extra (xarray, netCDF4; pandas comes with xarray): ``pip install 'flexarm[data]'``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .fileio import atomic_path
from .interrupts import deferred
from .labels import CF_CONVENTIONS, describe, netcdf_name, text_symbol, udunits
from .optional import require

__all__ = ["to_xarray", "to_dataframe", "write_netcdf", "read_netcdf", "require_netcdf", "NETCDF_ENGINE", "RECORD_ATTRIBUTE",
           "FILE_TIME"]

NETCDF_ENGINE = "netcdf4"
"""xarray engine for ``timeseries.nc``: Unidata's netCDF4 library (NetCDF-4/HDF5 files any netCDF tool reads)."""

RECORD_ATTRIBUTE = "flexarm_run_record"
"""Dataset attribute holding the run record (``run.json`` without ``columns``) as JSON text."""

FILE_TIME = {
    "units": "seconds since 1970-01-01 00:00:00",
    "calendar": "standard",
    "units_metadata": "leap_seconds: none",
    "comment": "simulated time from the start of the run, s; the reference date is nominal (CF time needs one, "
               "a simulation has none): xarray.open_dataset(path, decode_times=False) or flexarm.load_run keep "
               "the seconds",
}
"""Attributes of ``t`` in ``timeseries.nc``: CF time (§4.4) is "units since a reference date"; a run has no
date, so the reference is the nominal 1970-01-01 and the values are the seconds from the start of the run.
(In memory, :func:`to_xarray` keeps ``units = "s"``: plots and ``sel(t=...)`` work on seconds.)"""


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

    Every column is a variable with attributes ``units`` (as in ``run.json``, in UDUNITS form; ``"1"`` for no
    unit), ``long_name`` (the report's symbol, e.g. ``θ``) and ``description`` (what it is, with the unit);
    ``t`` is the CF time coordinate.  The run's status, name and configuration (flattened, named without dots:
    ``arm_EI`` for ``arm.EI``) are dataset attributes; see the module docstring for the CF conventions.

    Raises
    ------
    flexarm.optional.MissingExtraError
        If xarray is not installed (the ``data`` extra).
    """
    xr = require("xarray", "data", "labelled results (to_xarray, --format netcdf)")
    from .json_values import flatten, jsonable

    record = {k: v for k, v in result.run_record().items() if k != "columns"}
    # the time coordinate: seconds from the start of the run (no calendar: "s", not "s since ..."), no fill value
    coords = {"t": ("t", np.asarray(result.t, dtype=float),
                    {"standard_name": "time", "long_name": "time", "units": "s", "axis": "T",
                     "description": describe("t", "s")})}
    variables = {}
    for name, values in result.data.items():
        if name == "t":
            continue
        unit = result.units.get(name, "")
        variables[name] = ("t", np.asarray(values, dtype=float),
                           {"units": udunits(unit), "long_name": text_symbol(name), "description": describe(name, unit)})
    meta = result.metadata
    source = f"flexarm {record['versions'].get('flexarm')}"
    attrs = {
        "Conventions": CF_CONVENTIONS,
        "title": f"flexarm run '{meta.get('name', '')}'",
        "source": source,
        "history": f"simulated by {source}",
        "references": "Dynamic simulation of a flexible robot arm and controller (technical report); "
                      "flexarm docs/model.md and docs/errata.md",
        "name": str(meta.get("name", "")),
        "description": str(meta.get("description", "")),
        "status": result.status,
        "message": result.message,
        "coordinates_of_the_arm": " ".join(meta.get("coordinates", [])),
    }
    attrs.update({netcdf_name(k): _attribute_value(v) for k, v in flatten(jsonable(meta.get("config", {}))).items()})
    attrs[RECORD_ATTRIBUTE] = json.dumps(jsonable(record), allow_nan=False, ensure_ascii=False)
    ds = xr.Dataset(variables, coords=coords, attrs=attrs)
    ds["t"].encoding["_FillValue"] = None  # CF §2.5.1: a coordinate variable has no missing values
    return ds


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


#: Why NetCDF files are written and read with Ctrl-C held back (:func:`flexarm.interrupts.deferred`): xarray's
#: CombinedLock takes the HDF5 and netCDF-C locks one by one, and a KeyboardInterrupt between the two leaves
#: the first held for good; the file's close in xarray's own cleanup then waits for it forever (seen under real
#: SIGINTs at random moments: ``flexarm run --format both`` and ``flexarm reproduce`` hung, never exiting).
NETCDF_LOCKED = "a Ctrl-C inside xarray's file lock deadlocks the process"


def write_netcdf(result, path) -> Path:
    """Write :func:`to_xarray` of ``result`` to ``path`` (NetCDF-4), atomically; return the path.

    The file goes to a temporary sibling first and is renamed over ``path`` only when complete.
    """
    require_netcdf()
    path = Path(path)
    dataset = to_xarray(result)
    dataset["t"].attrs.update(FILE_TIME)
    with atomic_path(path, ".nc") as tmp, deferred():  # (NETCDF_LOCKED: Ctrl-C held back inside xarray)
        dataset.to_netcdf(tmp, engine=NETCDF_ENGINE, format="NETCDF4")
    return path


def read_netcdf(path):
    """Read a ``timeseries.nc`` written by :func:`write_netcdf` (of this or an earlier version): ``(data, units,
    record)``.

    ``data`` maps column name -> samples (``t`` first, then the columns in file order), ``units`` column ->
    unit, ``record`` the run record kept in the file (``{}`` if the file has none).
    """
    xr = require("xarray", "data", "reading timeseries.nc")
    require("netCDF4", "data", "reading timeseries.nc")
    with deferred(), xr.open_dataset(path, engine=NETCDF_ENGINE, decode_times=False) as ds:  # t in s, to the bit
        data = {"t": np.asarray(ds["t"].values, dtype=float)}
        units = {"t": "s"}  # "seconds since <nominal date>" in a CF file, "s" in files of earlier versions
        for name in ds.data_vars:
            data[name] = np.asarray(ds[name].values, dtype=float)
            unit = str(ds[name].attrs.get("units", ""))
            units[name] = "" if unit == "1" else unit  # CF's dimensionless "1" is flexarm's "" (no unit)
        record = json.loads(ds.attrs[RECORD_ATTRIBUTE]) if RECORD_ATTRIBUTE in ds.attrs else {}
    return data, units, record

