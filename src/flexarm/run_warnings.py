"""A run's warning as a typed record: what kind of thing it warns of, its sentence and the numbers in it.

A run says what it noticed but did not stop for in one sentence each (``SimulationResult.warnings``, the
``warning:`` lines of the run summary, ``run.json``'s ``warnings``).  The code that finds it makes a
:class:`RunWarning`, so that what reads the warnings selects them by ``kind``, a short stable identifier, and
never by the wording of the sentence (which may change):

``output_step``, ``sample_time``
    a ``solver.output_step`` or ``controller.sample_time`` too long for the design's fastest closed-loop pole
    (:func:`flexarm.validity.sampling.sampling_warnings`);
``angle_turns``
    a start or step reference of θ or φ beyond one turn (:func:`flexarm.runner.angle_warnings`);
``unread_reference``
    a ``[reference]`` field given a value that no axis's profile reads
    (:func:`flexarm.parameters.reference.unread_reference_warnings`);
``unread_settings``
    values the plant does not read (the two-mass model: ``[shaper]``, ``controller.sample_time``, ...;
    :func:`flexarm.parameters.unread.unread_settings_warnings`), and what only a controller reads given to a
    stepped arm driven by efforts (:data:`flexarm.stepping.arm.EFFORTS_UNREAD`);
``reference_beyond_stroke``
    an r reference beyond the stroke's end stop (:func:`flexarm.validity.record.finalize`);
``reference_outside_model``
    an r reference at or below ``solver.r_min`` or beyond ``arm.L2``, which the run follows until the model's
    validity ends (:meth:`flexarm.parameters.RunConfig.reference_r_note`), held or configured;
``goal_outside_model``
    a goal whose static equilibrium (the arm held at rest there under its weight and the payload's) has a tip
    deflection over r beyond ``solver.max_relative_deflection``: the arm cannot settle there within the model,
    and a design made on the model at the goal is made on that equilibrium
    (:func:`flexarm.runner.goal_warnings`, :meth:`flexarm.parameters.RunConfig.goal_deflection_note`), the first
    of a run's warnings;
an event's kind (``geometry_exit``, ``small_deflection``, ``friction_jam``, ...)
    what an event of the run warned of (:class:`flexarm.events.EventAction`'s ``warning``), or the same limit
    found on the output samples;
``other``
    a sentence without a kind (a ``run.json`` written before the kinds were kept, a warning added as text).

``run.json`` keeps its list of sentences and gives the kinds beside it, in the same order
(``warning_kinds``); :func:`flexarm.results.load_run` reads both (a file without kinds: ``other``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

__all__ = ["RunWarning", "UNKINDED"]

#: The kind of a warning given as text only.
UNKINDED = "other"


@dataclass(frozen=True)
class RunWarning:
    """One warning of a run: its kind, its sentence and the quantities it names.

    Parameters
    ----------
    kind : str
        A short stable identifier of what it warns of (``"sample_time"``, ``"angle_turns"``, an event's
        kind; the module docstring lists them).
    text : str
        The sentence, as the run summary and ``run.json`` show it.
    quantities : mapping of str to float, optional
        The numbers the sentence is about, by name, SI units (``{"sample_time": 1.0, "loop_frequency":
        53.3}``: s and rad/s); not part of the record's equality.
    """

    kind: str
    text: str
    quantities: Mapping[str, float] = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "quantities", dict(self.quantities))  # a copy (and picklable)

    def __str__(self) -> str:
        return self.text

