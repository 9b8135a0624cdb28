"""Shared helpers for the physics tests."""

import numpy as np
import pytest

from flexarm.parameters import config_from_dict


def locked(value):
    """An axis clamped at ``value`` (prescribed constant)."""
    return {"drive": "prescribed", "motion": {"profile": "constant", "value": value}}


@pytest.fixture
def make_config():
    def _make(**sections):
        return config_from_dict(sections)

    return _make


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
