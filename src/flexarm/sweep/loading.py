"""``flexarm.load_sweep``: a sweep spec file, or the labelled results of a sweep's folder."""

from __future__ import annotations

import os
from pathlib import Path

from .spec import load_spec

__all__ = ["load_sweep"]


def load_sweep(path):
    """A sweep spec file, or the results of a finished (or interrupted) sweep.

    ``load_sweep("spec.toml")`` reads a spec (:func:`load_spec`, a :class:`Sweep`); ``load_sweep("DIR")``
    of a results folder returns its N-dimensional :class:`xarray.Dataset`
    (:func:`flexarm.sweep.dataset.load_dataset`, needs the ``data`` extra); ``flexarm.load_sweep`` is this
    function.

    Parameters
    ----------
    path : str or os.PathLike
        A spec file (TOML) or a sweep's results folder.

    Returns
    -------
    Sweep or xarray.Dataset
        The spec; or the results, one dimension per swept variable (coordinates named without dots,
        ``arm_EI``), every metric a variable with its ``units`` (SI) and ``long_name``, ``status`` per point.
    """
    if not isinstance(path, (str, os.PathLike)):  # (None, a dict of the spec: a TypeError of pathlib's)
        raise TypeError(f"load_sweep(path): path must be a sweep spec file (TOML) or a sweep's results folder, not "
                        f"{type(path).__name__} {path!r:.60} (a spec as a dict: flexarm.sweep.Sweep.from_dict)")
    if Path(path).is_dir():
        from .dataset import load_dataset

        return load_dataset(path)
    return load_spec(path)
