"""What ``flexarm run`` sets for its own process (start-up time): one BLAS thread before NumPy loads, unless
the user chose, and the garbage collector paused while it imports; neither when the command is called from
Python (a test, a notebook), whose process is not the command's."""

import gc
import os
import sys
from types import SimpleNamespace

import pytest

from flexarm.commands import BLAS_THREAD_VARIABLES, collector_paused, one_blas_thread


@pytest.fixture
def no_blas_setting(monkeypatch):
    for name in BLAS_THREAD_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.delitem(sys.modules, "numpy")  # as before NumPy's import (restored after the test)


def test_the_programs_run_gets_one_blas_thread(no_blas_setting):
    one_blas_thread(SimpleNamespace(_program=True))
    assert os.environ["OPENBLAS_NUM_THREADS"] == "1" and os.environ["MKL_NUM_THREADS"] == "1"


@pytest.mark.parametrize("program, numpy_loaded, user", [(False, False, None), (True, True, None),
                                                         (True, False, ("OMP_NUM_THREADS", "2"))],
                         ids=["called from Python", "NumPy already loaded", "the user's setting"])
def test_one_blas_thread_leaves_other_processes_and_choices_alone(no_blas_setting, monkeypatch, program,
                                                                  numpy_loaded, user):
    if numpy_loaded:
        monkeypatch.setitem(sys.modules, "numpy", object())
    if user:
        monkeypatch.setenv(*user)
    one_blas_thread(SimpleNamespace(_program=program))
    assert "OPENBLAS_NUM_THREADS" not in os.environ and "MKL_NUM_THREADS" not in os.environ


def test_the_collector_is_paused_for_the_programs_imports_then_resumes():
    assert gc.isenabled()
    frozen = gc.get_freeze_count()
    try:
        with collector_paused(SimpleNamespace(_program=True)):
            assert not gc.isenabled()
        assert gc.isenabled() and gc.get_freeze_count() > frozen  # what the imports made is frozen
    finally:
        if frozen == 0:  # (nothing of the test process's own was frozen before)
            gc.unfreeze()
    with collector_paused(SimpleNamespace(_program=False)):
        assert gc.isenabled()  # called from Python: nothing changes
