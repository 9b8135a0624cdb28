"""What a controller may measure: sensors as objects that map the plant's state to named channels.

- :mod:`.base`: the interface (:class:`Sensor`) and the ideal :class:`CoordinateSensor`;
- :mod:`.encoders`: joint encoders (positions, optionally rates) with resolution and noise;
- :mod:`.strain`: root strain gauges in both bending planes (and their rates);
- :mod:`.accelerometer`: a tip accelerometer (sampled controllers only: it needs q̈);
- :mod:`.calibration`: gain and offset of a recorded channel (what a data logger writes).
"""

from .accelerometer import TipAccelerometer
from .base import CoordinateSensor, Sensor, sensor_jacobian
from .calibration import calibrated, calibration
from .encoders import JointEncoders
from .strain import RootStrainGauges

__all__ = ["Sensor", "CoordinateSensor", "JointEncoders", "RootStrainGauges", "TipAccelerometer", "calibrated",
           "calibration", "sensor_jacobian"]
