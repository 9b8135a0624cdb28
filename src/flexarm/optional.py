"""Optional dependencies: import them where a feature needs them, or say which extra to install.

flexarm's core needs only NumPy, SciPy, SymPy, python-control, Matplotlib and numba.  Features that need more
name a pip extra (``pyproject.toml`` ``[project.optional-dependencies]``):

``data``
    xarray + netCDF4 (+ pandas, which xarray requires): labelled results, ``timeseries.nc``, a sweep's
    ``sweep.nc``, stability maps and trade-off curves as datasets.
``viz``
    imageio-ffmpeg (a wheel-installed ffmpeg) for MP4 animations, Pillow for GIF.
``dask``
    dask.distributed: sweeps on a Dask cluster (``flexarm sweep --scheduler``).

A missing one raises :class:`MissingExtraError`, a :class:`~flexarm.errors.ParameterError`, so the command
line prints the one-line message and exits with status 2.
"""

from __future__ import annotations

import importlib

from .errors import ParameterError

__all__ = ["MissingExtraError", "require"]


class MissingExtraError(ParameterError):
    """A feature needs a package that is not installed; the message names the pip extra that brings it."""


def require(module: str, extra: str, feature: str, package: str | None = None):
    """Import and return ``module``, or raise :class:`MissingExtraError` naming ``extra``.

    Parameters
    ----------
    module : str
        Importable module name (``"xarray"``, ``"imageio_ffmpeg"``).
    extra : str
        The flexarm extra that installs it (``"data"``, ``"viz"``).
    feature : str
        What needs it, for the message (``"--format netcdf"``).
    package : str, optional
        The pip package name if it differs from ``module`` (``"imageio-ffmpeg"``).
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{feature} needs the Python package {package or module!r}, which is not installed ({exc}); "
            f"install flexarm's '{extra}' extra: python3 -m pip install 'flexarm[{extra}]' "
            f"(from a checkout: python3 -m pip install '.[{extra}]')"
        ) from None
