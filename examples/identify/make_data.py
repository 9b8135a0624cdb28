"""Make recorded experiments to try ``flexarm identify`` on: the base arm's move, and a ring-down of the same arm,
as a data logger records them.

    python3 examples/identify/make_data.py results/arm_data
    flexarm identify results/arm_data/spec.toml --out results/identify

The arm is not the one flexarm is told (EI 1050 N·m², payload 0.085 kg, damping ratio 0.02) and has four assumed
modes where the fit has two; the recording has quantized encoders, a noisy strain gauge and accelerometer, and
the efforts the servo applied (flexarm.identification.synthetic.base_arm_experiment).  OUT/spec.toml is the spec
that fits EI, the payload and the damping ratio to OUT/move.csv (docs/identification.md explains every line).

OUT/ringdown.csv is the same arm held still at r = 1.8 m (θ = φ = 0), its beam let go from straight under gravity
at t = 0, recorded alike (the same columns, units and noise: r in mm, the gauge in microstrain, t in s) for 3 s:
a free vibration where the model holds (r within L2 = 2 m; the move's r overshoots beyond it), for
``flexarm identify --modal`` (flexarm.identification.synthetic.base_arm_ringdown).
"""

import sys

from flexarm.identification.synthetic import base_arm_experiment, base_arm_ringdown

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python3 examples/identify/make_data.py OUT_FOLDER")
    print(base_arm_experiment(sys.argv[1]))
    print(base_arm_ringdown(sys.argv[1]))
