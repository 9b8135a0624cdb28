"""The public API's docstrings pass numpydoc's validation (docs/reference/api.md, "Docstrings"): every name
of ``flexarm.__all__`` (functions and classes) has a one-line summary, every parameter documented with its
type and a description in the signature's order, and a Returns section that says what comes back (with its
units), as the API reference renders them.  All of numpydoc's checks apply except three that would demand
sections where they do not help (See Also, Examples and the extended summary; flexarm writes those where
useful)."""

import dataclasses
import importlib
import inspect

import pytest

import flexarm

validate = pytest.importorskip("numpydoc.validate")

#: numpydoc checks left out for the public API, and why (docs/reference/api.md says the same).
IGNORED = {
    "SA01": "See Also: cross-references are written in the prose where they help",
    "EX01": "Examples: the example notebooks are the worked examples; a docstring has one where useful",
    "ES01": "extended summary: a function whose summary and sections say it all needs no more",
}


def public_objects():
    """(name, object) of ``flexarm.__all__`` (``__version__`` left out)."""
    return [(name, getattr(flexarm, name)) for name in flexarm.__all__ if not name.startswith("__")]


def _attributes_documented(cls) -> bool:
    """Whether ``cls`` is a dataclass whose numpydoc Attributes section names every public field."""
    if not (inspect.isclass(cls) and dataclasses.is_dataclass(cls)):
        return False
    from numpydoc.docscrape import NumpyDocString

    named = {n.strip() for p in NumpyDocString(inspect.getdoc(cls) or "")["Attributes"] for n in p.name.split(",")}
    return all(f.name in named for f in dataclasses.fields(cls) if not f.name.startswith("_"))


def problems(obj, name: str | None = None) -> list[str]:
    """numpydoc's findings on ``obj`` (or on the object at the import path ``name``) that are not in
    :data:`IGNORED`, as ``"CODE: message"``.

    Two kinds of class are made by flexarm and read by the user, never constructed by the user, so the
    parameters of their ``__init__`` are not asked for (PR01) and their Attributes section is what they
    document: a protocol (``typing.Protocol``: the plant interface; its inherited ``__init__(*args,
    **kwargs)``), and a dataclass whose Attributes section names every public field (an observation, a saved
    state; their private fields are bookkeeping)."""
    found = validate.validate(name or f"{obj.__module__}.{obj.__qualname__}")["errors"]
    read_only = inspect.isclass(obj) and (getattr(obj, "_is_protocol", False) or _attributes_documented(obj))
    return [f"{code}: {message}" for code, message in found
            if code not in IGNORED and not (read_only and code == "PR01")]


@pytest.mark.parametrize("name", [n for n, _ in public_objects()])
def test_the_public_api_passes_numpydoc_validation(name):
    obj = getattr(flexarm, name)
    assert inspect.isfunction(obj) or inspect.isclass(obj), f"flexarm.{name} is neither a function nor a class"
    assert problems(obj) == [], f"flexarm.{name}"


#: Public classes whose public methods and properties are validated too: the result a user reads, the
#: configuration, the controller interface a user implements, the error a user catches, the plant (the arm
#: and the protocol every plant implements) and the stepped arm.
WITH_MEMBERS = ("SimulationResult", "RunConfig", "Controller", "ParameterError", "FlexibleArm", "Plant",
                "SimulatedArm")
#: Classes outside ``flexarm.__all__`` that a user of the step API and the Gymnasium environments reads or
#: drives (module, class): validated with their public methods.  The environments need the ``gym`` extra.
MORE_CLASSES = (("flexarm.stepping", "Observation"), ("flexarm.stepping", "ArmState"),
                ("flexarm.envs.arm_env", "ArmEnv"), ("flexarm.envs.arm_env", "ReachEnv"),
                ("flexarm.envs.arm_env", "SettleEnv"), ("flexarm.envs.vector", "ArmVectorEnv"),
                ("flexarm.envs.vector", "ReachVectorEnv"), ("flexarm.envs.vector", "SettleVectorEnv"))


def members(cls, prefix: str):
    """``(displayed name, import path, member)`` of the public methods and properties ``cls`` defines itself."""
    path = f"{cls.__module__}.{cls.__qualname__}"
    return [(f"{prefix}.{m}", f"{path}.{m}", v) for m, v in vars(cls).items() if not m.startswith("_")
            and (inspect.isfunction(v) or isinstance(v, (classmethod, staticmethod, property)))]


def _more_class(module: str, name: str):
    if module.startswith("flexarm.envs"):
        pytest.importorskip("gymnasium")
    return getattr(importlib.import_module(module), name)


def _member_cases():
    cases = [(n, p) for c in WITH_MEMBERS if hasattr(flexarm, c) for n, p, _ in members(getattr(flexarm, c),
                                                                                         f"flexarm.{c}")]
    for module, name in MORE_CLASSES:
        try:
            cls = getattr(importlib.import_module(module), name)
        except ImportError:  # an optional extra missing: its classes are skipped, below
            cases.append((f"{module}.{name}.*", None))
            continue
        cases += [(n, p) for n, p, _ in members(cls, f"{module}.{name}")]
    return cases


@pytest.mark.parametrize("name, path", _member_cases())
def test_the_public_classes_methods_pass_numpydoc_validation(name, path):
    if path is None:
        pytest.skip(f"{name}: its optional extra is not installed")
    found = validate.validate(path)["errors"]
    assert [f"{code}: {message}" for code, message in found if code not in IGNORED] == [], name


@pytest.mark.parametrize("module, name", MORE_CLASSES)
def test_the_step_api_and_environment_classes_pass_numpydoc_validation(module, name):
    cls = _more_class(module, name)
    assert problems(cls) == [], f"{module}.{name}"


def _undocumented(config, plant=None):
    """A function whose parameters and return value are not documented."""
    return config


def _documented(config, plant=None):
    """The plant of ``config``.

    Parameters
    ----------
    config : RunConfig
        A configuration.
    plant : object, optional
        A plant.

    Returns
    -------
    object
        The plant.
    """
    return config


@dataclasses.dataclass
class _Read:
    """A record flexarm makes and the user reads.

    Attributes
    ----------
    t : float
        Time, s.
    """

    t: float
    x: float
    _private: object = None


@dataclasses.dataclass
class _ReadAll(_Read):
    """A record flexarm makes and the user reads.

    Attributes
    ----------
    t : float
        Time, s.
    x : float
        Position, m.
    """


def test_the_validation_finds_what_is_missing():
    assert [p.split(":")[0] for p in problems(_undocumented)] == ["PR01", "RT01"]
    assert problems(_documented) == []
    # a dataclass must name each public field in its Attributes section (x is missing in _Read's)
    assert not _attributes_documented(_Read) and _attributes_documented(_ReadAll)
    assert [p.split(":")[0] for p in problems(_Read)] == ["PR01"] and problems(_ReadAll) == []
