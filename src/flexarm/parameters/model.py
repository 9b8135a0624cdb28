"""``[modes]`` and ``[model]``: the assumed-modes discretisation and the report's optional terms."""

from __future__ import annotations

from dataclasses import dataclass

from ._spec import _normalise_fields, _Spec

#: Largest mode count accepted: the equations of n = 0…4 are shipped; n = 5…MAX are derived on first use
#: (SymPy; the time grows steeply with n, see :data:`DERIVATION_ESTIMATE_S`) and cached.
MAX_MODES = 8
#: Largest number of quadrature points (Gauss–Legendre nodes cost O(points²) to compute; 40 is the report's).
MAX_QUADRATURE_POINTS = 500
#: Shipped mode counts: no derivation needed.
SHIPPED_MODES = (0, 1, 2, 3, 4)

_MODES_SPECS: dict[str, _Spec] = {
    "n": _Spec("int", "", "number of assumed modes per transverse direction (0-4 shipped; 5-8 derived on first "
               "use, tens of seconds of CPU each)", lo=0, hi=MAX_MODES),
    "quadrature_points": _Spec("int", "", "quadrature points for the modal integrals along beam 2", lo=2,
                               hi=MAX_QUADRATURE_POINTS),
    "n1": _Spec("int", "", "number of assumed modes of beam 1 per transverse direction (model.case = 1; "
                "polynomial shapes (x/L1)², (x/L1)³, …)", lo=0, hi=MAX_MODES),
}

_MODEL_SPECS: dict[str, _Spec] = {
    "case": _Spec("int", "", "which model of the report's Section 2: 2 = only the protruding part of beam 2 "
                  "flexible (the report's runs); 1 = both beams flexible (docs/model.md, case 1)", lo=1, hi=2),
    "preset": _Spec(
        "choice", "", "set of model choices: 'report' (the report's terms, no end stops, validity warnings only) "
        "or 'physical' (each load once, distributed gravity, the physical sign of the axial gravity force, elastic "
        "end stops on r, strict validity monitor); values given explicitly win over the preset's (docs/model.md)",
        choices=("report", "physical"),
    ),
    "gravity_on_beam": _Spec(
        "choice", "", "how gravity acts on the protruding part of beam 2 "
        "('lumped': at its midpoint, as the report)", choices=("lumped", "distributed"),
    ),
    "axial_stiffening": _Spec("bool", "", "include the axial-force (geometric) stiffening of the report's eq. 31"),
    "axial_gravity_sign": _Spec(
        "choice", "", "sign of the gravity part of the axial force ('report': tension when the arm "
        "is raised, as the report; 'physical': compression)", choices=("report", "physical"),
    ),
    "distributed_load": _Spec("bool", "", "include the distributed transverse load of the report's eq. 37"),
}



@dataclass(frozen=True)
class ModeSettings:
    """Assumed-modes discretisation of beam 2 (TOML table ``[modes]``).

    Parameters
    ----------
    n : int
        Number of assumed (clamped–free) modes per transverse direction
        (0 <= n <= :data:`MAX_MODES`; 0 gives the rigid-body model). The
        equations for n <= 4 are shipped; larger n are derived once on first
        use (SymPy, tens of seconds of CPU each) and cached. Default 2.
    quadrature_points : int
        Number of quadrature points for the modal integrals along the beam
        (2 <= points <= :data:`MAX_QUADRATURE_POINTS`). Default 40.
    n1 : int
        Number of assumed modes of beam 1 per transverse direction
        (0 <= n1 <= :data:`MAX_MODES`), used by case 1 (``model.case = 1``) only; its shapes are the polynomials
        (x/L1)^(k+1). Default 2.
    """

    n: int = 2
    quadrature_points: int = 40
    n1: int = 2

    def __post_init__(self) -> None:
        _normalise_fields(self, _MODES_SPECS, "modes")


@dataclass(frozen=True)
class ModelOptions:
    """Switches for the terms the report adds beyond a plain Lagrangian (TOML ``[model]``).

    The defaults reproduce the report.

    Parameters
    ----------
    case : {2, 1}
        The model of the report's Section 2: 2 (default, the report's runs) has
        only the protruding part of beam 2 flexible; 1 makes both beams flexible
        (beam 1 clamped at the pivot, beam 2 bending with it over the overlap).
    preset : {"report", "physical"}
        A named set of defaults for the model's choices (:data:`flexarm.parameters.presets.PRESETS`),
        applied when the preset is given: ``"report"`` is the report's model (the dataclass default, and
        pinned in every report scenario file); ``"physical"`` counts every load once (distributed gravity,
        no eq. 37 load), gives the axial gravity force its physical sign, puts elastic end stops at the
        stroke of r and makes the validity monitor strict. A TOML file that names no preset gets
        ``"physical"`` (docs/model.md). Values given explicitly win over the preset's.
    gravity_on_beam : {"lumped", "distributed"}
        ``"lumped"``: gravity on the protruding part of beam 2 acts at its
        midpoint, as in the report; ``"distributed"``: along the beam.
    axial_stiffening : bool
        Include the axial-force (geometric) stiffening of the report's eq. 31.
    axial_gravity_sign : {"report", "physical"}
        ``"report"`` counts the gravity part of the axial force as tension
        when the arm is raised, as the report does; ``"physical"`` counts it
        as compression.
    distributed_load : bool
        Include the distributed transverse load of the report's eq. 37.
    """

    case: int = 2
    preset: str = "report"
    gravity_on_beam: str = "lumped"
    axial_stiffening: bool = True
    axial_gravity_sign: str = "report"
    distributed_load: bool = True

    def __post_init__(self) -> None:
        _normalise_fields(self, _MODEL_SPECS, "model")

