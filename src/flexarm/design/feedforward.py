"""Feed-forward efforts on top of any controller, and the plug-in ``open-loop`` that applies them alone.

A feed-forward table (``[feedforward]``, :mod:`flexarm.references.efforts`) gives efforts u_ff(t) per input;
the controller applies

    u = sat(u_fb + u_ff(t)),      u_fb = C z + D w   (its own feedback, unchanged)

so the actuator limits and the anti-windup of its integrators see the sum.  In the linear-block form every
shipped controller takes (:class:`~flexarm.controllers.linear.LinearController`) this is one more block input
per plant input, the bus channel ``ff_<input>`` with a unit column of D (and a zero column of B): the same
matrices, sampled or continuous (a sampled controller holds u_ff with its output, as a digital controller
does), and the same kernel on the compiled path, which evaluates the efforts' PPoly pieces beside the
reference's.

``controller.type = "open-loop"`` is the controller with no feedback at all, u = sat(u_ff(t)): a replay of
planned efforts (:mod:`flexarm.trajectory`) or of efforts measured on a real arm (identification).
"""

from __future__ import annotations

import numpy as np

from ..controllers.linear import LinearController
from ..errors import ParameterError
from .implementation import implement, rebuild

__all__ = ["with_feedforward", "build_open_loop", "build", "OPEN_LOOP"]

#: The name of the controller plug-in with no feedback.
OPEN_LOOP = "open-loop"


def with_feedforward(controller, signal, input_names=None) -> LinearController:
    """``controller`` with the feed-forward efforts ``signal`` (a ReferenceSignal, one axis per input) added to
    its output before the limits: a new :class:`LinearController` (the report's servo by its ``to_linear()``).

    Raises
    ------
    ParameterError
        If the controller has no linear-block form (a custom controller: add the efforts in its own output).
    """
    block = controller.linear_form()  # the controller's own answer (the servo: its to_linear())
    if block is None:
        raise ParameterError(f"feedforward.table needs a controller in the linear-block form (every shipped "
                             f"controller); {type(controller).__name__} has none: add the efforts in its output")
    if input_names is not None and tuple(input_names) != tuple(block.input_names):
        block = rebuild(block, input_names=tuple(input_names))
    if block.feedforward is not None:
        raise ParameterError("the controller has feed-forward efforts already")
    nu = len(block.input_names)
    inputs = list(block.inputs) + [(f"ff_{u}", 0.0) for u in block.input_names]
    D = np.hstack([block.D.reshape(nu, len(block.inputs)), np.eye(nu)])
    B = np.hstack([block.B.reshape(block.A.shape[0], len(block.inputs)), np.zeros((block.A.shape[0], nu))])
    description = dict(block._description)
    description["feedforward"] = signal.describe()
    return rebuild(block, inputs=inputs, B=B, D=D, feedforward=signal, description=description)


def build_open_loop(config, plant, reference) -> LinearController:
    """The ``open-loop`` plug-in: no states, no sensors, no feedback; :func:`~flexarm.controllers.feedforward.
    with_feedforward` (which :func:`flexarm.design.configured.build_controller` applies to every controller) adds
    the efforts, and ``[limits]`` clip them.  ``reference`` only names the goal (the metrics'); a plant that
    follows no reference (the two-mass model) gets its own goal as a step (:meth:`flexarm.plant_protocol.Plant.goal`;
    a plant without a goal of its own, ``()``, a step of no axes: no error is measured)."""
    if not config.feedforward.active:
        raise ParameterError("controller.type = 'open-loop' applies the efforts of feedforward.table with no "
                             "feedback, but feedforward.table = '' names none: give a CSV file of t and efforts")
    from ..references import StepReference

    if reference is None:
        reference = StepReference([float(v) for v in plant.goal(config)])
    names = tuple(plant.input_names)
    nu = len(names)
    axes = ("r", "theta", "phi") if reference.n_axes == 3 else tuple(plant.coordinate_labels[: reference.n_axes])
    block = LinearController(reference, [], [], np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((nu, 0)),
                             np.zeros((nu, 0)), input_names=names, name=OPEN_LOOP, axes=axes,
                             description={"feedback": "none"})
    return implement(block, config)  # the limits of [limits]; sampled: the efforts held at the sample instants


build = build_open_loop
