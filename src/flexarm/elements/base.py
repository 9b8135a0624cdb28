"""The element interfaces: what a force element and an event source are to the plant.

A :class:`ForceElement` adds a generalized force to the arm's equations
(:attr:`flexarm.plant.FlexibleArm.force_elements`: an elastic end stop, the structural damping); an
:class:`EventSource` adds state events beyond the drives' and the force elements'
(:attr:`flexarm.plant.FlexibleArm.event_sources`: the end stops' contacts). The plant, the simulator, the compiled
loop, the validity record and the planner use them only through the members named here, so a third-party element
subclasses one of these and overrides what it needs; the rest keeps the documented default (no events, no clear
stroke, energies of many samples from :meth:`ForceElement.energy` per sample).

Units are SI: forces N (r, modal coordinates) or N·m (θ, φ), energies J, lengths m.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

__all__ = ["EventSource", "ForceElement", "summed_force"]


def summed_force(elements, t: float, q: np.ndarray, qd: np.ndarray, dof: int) -> np.ndarray:
    """The force elements' generalized forces at (t, q, q̇) summed in their order (shape (dof,); zeros without
    elements): what the plant adds to f, the one sum its equations, operating points and linearization use."""
    applied = np.zeros(dof)
    for element in elements:
        applied += element.generalized_force(t, q, qd)
    return applied


class ForceElement(ABC):
    """A generalized force Q(t, q, q̇) added to the arm's right-hand side f, after the drives.

    Attributes
    ----------
    name : str
        The element's name: its energy's key in :meth:`flexarm.plant.FlexibleArm.energies` and result columns,
        and what a message about it says.
    """

    name: str = "force_element"

    @abstractmethod
    def generalized_force(self, t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The element's generalized force at (t, q, q̇).

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : ndarray, shape (dof,)
            Coordinates (m, rad) and rates (m/s, rad/s).

        Returns
        -------
        ndarray, shape (dof,)
            Q, N for r and the modal coordinates, N·m for θ and φ.
        """

    @abstractmethod
    def jacobians(self, t: float, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The element's own linear model at (t, q, q̇), which the linearization adds to the plant's.

        Required (no default): a missing one would leave the element out of every linear design.

        Returns
        -------
        dQ_dq, dQ_dqd : ndarray, shape (dof, dof)
            ∂Q/∂q (N/m, N·m/rad, …) and ∂Q/∂q̇ (N·s/m, …).
        """

    @abstractmethod
    def energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """The element's potential energy at (q, q̇), J (0 for a dissipative element)."""

    def energy_series(self, Q: np.ndarray, Qd: np.ndarray) -> np.ndarray:
        """:meth:`energy` of many samples at once.

        The default calls :meth:`energy` once per sample; an element with a vectorised form (the damping's zeros)
        overrides it.

        Parameters
        ----------
        Q, Qd : ndarray, shape (samples, dof)
            Coordinates and rates, one sample per row.

        Returns
        -------
        ndarray, shape (samples,)
            The energy of each sample, J.
        """
        return np.array([float(self.energy(q, qd)) for q, qd in zip(Q, Qd)])

    def events(self) -> list:
        """The element's own state events (:mod:`flexarm.events`); none by default.

        Returns
        -------
        list of flexarm.events.StateEvent
            The element's events; empty (the default) for an element that only adds a force.
        """
        return []

    def clear_stroke(self) -> tuple[float, float] | None:
        """The range of r where the element exerts no force, if there is one.

        Returns
        -------
        (r_min, r_max) or None
            In m (an end stop: its stroke, where a planner that keeps r inside may leave it out); None (the
            default): the element may act anywhere.
        """
        return None

    def describe(self) -> dict:
        """JSON-ready description recorded in run.json."""
        return {"element": self.name}


class EventSource(ABC):
    """An object whose state events join the plant's (:meth:`flexarm.plant.FlexibleArm.events`).

    Attributes
    ----------
    name : str
        Its name, for messages (e.g. why a path falls back).
    records_only : bool
        Whether its events only record (their handlers change neither the state nor a mode).
    """

    name: str = "event_source"
    records_only: ClassVar[bool] = False

    @abstractmethod
    def events(self) -> list:
        """The source's state events (:mod:`flexarm.events`).

        Returns
        -------
        list of flexarm.events.StateEvent
            The source's events, each with its witness and handler.
        """

    def finish(self, t: float, x: np.ndarray, context: Any) -> list[dict]:
        """Records closing what is still on at the end of a run (a contact, a rest); none by default.

        Parameters
        ----------
        t : float
            The run's last time, s.
        x : ndarray
            The closed loop's last state (q, q̇, z).
        context : flexarm.events.EventContext
            The plant, controller and closed loop.

        Returns
        -------
        list of dict
            Event records (``kind``, ``time`` in s, ``message``, …).
        """
        return []

    @property
    def discrete_modes(self) -> dict:
        """The source's discrete modes, mode name -> current mode (e.g. ``{"r_stop": "free"}``); none by default."""
        return {}

    def clear_stroke(self) -> tuple[float, float] | None:
        """The range of r (m) where none of its events can occur, or None (the default: anywhere)."""
        return None

    def describe(self) -> dict:
        """JSON-ready description."""
        return {"element": self.name}
