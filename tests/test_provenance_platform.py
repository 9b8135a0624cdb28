"""The run record's platform name: platform.platform()'s text without its processor field, found without a
subprocess (platform.platform() starts ``uname -p`` for that field)."""

import platform
import subprocess

import pytest

from flexarm import provenance


def test_the_platform_name_is_platform_platform_where_the_processor_is_unknown(monkeypatch):
    started = []
    real = subprocess.Popen

    def watch(*args, **kwargs):
        started.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(subprocess, "Popen", watch)
    name = provenance._platform_name()
    assert started == []  # no uname -p
    monkeypatch.setattr(subprocess, "Popen", real)
    # the standard library's name, its processor field computed (by the subprocess) and then left out: equal
    # wherever the processor is unknown or empty, as on most Linux systems
    processor = platform.uname().processor
    expected = platform.platform()
    if processor and processor != "unknown":
        expected = expected.replace(f"-{processor}-", "-", 1) if platform.system() == "Linux" else expected
    assert name == expected
    assert name.split("-")[0] == platform.system()


@pytest.mark.parametrize("key", ["python", "platform", "flexarm", "numpy", "numba"])
def test_the_versions_name_the_platform_and_the_libraries(key):
    versions = provenance.package_versions()
    assert versions[key], key
    assert versions["platform"] == provenance._platform_name()
