"""The explicit pairs benchmarks/sampled_pairs.py compares (arrays of flexarm.compiled._verner's tables)."""

import numpy as np

from flexarm.compiled import _verner

PAIRS = {
    name: {key: (np.array(value) if isinstance(value, tuple) else value) for key, value in table.items()}
    for name, table in (("Verner 6(5) efficient", _verner.VERNER65), ("Verner 7(6) efficient", _verner.VERNER76))
}
