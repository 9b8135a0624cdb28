"""Everything the FMU export takes from the rest of flexarm, in one place.

The exporter stands above the model it exports.  It builds the configuration's plant and controller through the
runner (the only composer) and reads them as the compiled kernel reads them: the kernel's layout and codes, its
packers of the plant (drives, inertias, motions), force elements and sensors, its DOP853 tableau and step-size
rules, and the text of the kernel itself, which :mod:`.kernel_c` prints as C, so that the FMU computes what the
kernel computes; the few other names are where flexarm defines what the FMU must do alike (where an event is
located, which events only record, how a reference's derivatives are taken, the labels and parameter docs).
Nothing else of flexarm is imported by ``flexarm.export.fmu``; a move of these names is mended here.
"""

from __future__ import annotations

from ...version import __version__ as flexarm_version  # noqa: F401
from ...compiled import _dop853 as dop853  # noqa: F401  (the kernel's DOP853 tableau, checked equal to SciPy's)
from ...compiled import _layout as layout  # noqa: F401  (the kernel's array layout and codes)
from ...compiled._intrinsics import parse_block  # noqa: F401  (the generated equations, parsed)
from ...compiled.build import TEMPLATE as KERNEL_TEMPLATE  # noqa: F401  (the kernel's numba source)
from ...compiled.loop import SCIPY_STEP_CONTROL, STEP_CONTROL  # noqa: F401
from ...compiled.loop import _nonzero_entries as nonzero_entries  # noqa: F401  (a matrix in the kernel's order)
from ...compiled.loop import _plant_tables as kernel_plant_tables  # noqa: F401  (drives, inertias, motions)
from ...compiled.packing import MOTION_KINDS as KERNEL_MOTIONS  # noqa: F401  (motion class name -> kernel code)
from ...compiled.packing import UnsupportedByKernel as KernelUnsupported  # noqa: F401
from ...compiled.packing import drive_kinds as kernel_drive_kinds  # noqa: F401  (drive class -> kernel code)
from ...compiled.packing import kernel_element  # noqa: F401
from ...compiled.packing import linear_form as kernel_linear_form  # noqa: F401  (the controller as the kernel runs it)
from ...compiled.packing import sensor_packers as kernel_sensor_packers  # noqa: F401  (sensor class -> packer)
from ...compiled.support import select_backend  # noqa: F401  (which path flexarm run takes)
from ...elements.contact import recording_event  # noqa: F401  (an event that only records: the stops' contacts)
from ...errors import ParameterError, format_value, range_text  # noqa: F401
from ...fileio import check_replaceable  # noqa: F401  (a user's file or link at out is never replaced)
from ...events import CROSSING_XTOL, SIMULTANEOUS_TOL  # noqa: F401  (where flexarm locates an event)
from ...labels import describe as column_description  # noqa: F401
from ...parameters import PARAMETER_BOUNDS, PARAMETER_DOCS  # noqa: F401
from ...plant import SINGULAR_PIVOT_RATIO  # noqa: F401
from ...plants import require_config  # noqa: F401  (export_fmu's config is a RunConfig)
from ...references.profiles import _derivative as reference_derivative  # noqa: F401  (PPolyReference's)
from ...runner import build_controller, build_plant, initial_controller_state, initial_state  # noqa: F401
from ...sensors import RootStrainGauges  # noqa: F401  (the strain outputs)
from ...integration import MAX_FORCED_STEPS, STABILITY_LIMITS, fastest_rate_of  # noqa: F401  (the stiffness rule)
from ...simulator import ClosedLoop  # noqa: F401  (the closed loop whose eigenvalues the rule reads)

__all__ = ["ClosedLoop", "MAX_FORCED_STEPS", "STABILITY_LIMITS", "fastest_rate_of", "build_controller", "build_plant",
           "column_description", "CROSSING_XTOL", "dop853", "flexarm_version",
           "initial_controller_state", "initial_state", "kernel_drive_kinds", "kernel_element", "kernel_linear_form",
           "KERNEL_MOTIONS",
           "kernel_plant_tables", "kernel_sensor_packers", "KERNEL_TEMPLATE", "KernelUnsupported", "layout",
           "nonzero_entries", "PARAMETER_BOUNDS", "PARAMETER_DOCS", "ParameterError", "range_text", "parse_block",
           "recording_event",
           "reference_derivative", "RootStrainGauges", "SCIPY_STEP_CONTROL", "select_backend", "SIMULTANEOUS_TOL",
           "SINGULAR_PIVOT_RATIO", "STEP_CONTROL"]
