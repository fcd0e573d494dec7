"""What the tests of the kernels built ahead of time compare, step by step, between a run on the extension and
the same run on numba's JIT (tests/test_aot_*_kernels.py): every bit."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def array_bytes(*owners: Any) -> dict[str, bytes]:
    """The bytes of every array (and array in a tuple) each owner holds as an attribute: every bit, NaNs'
    too. Read anew at each step: a law may replace an array rather than write into it."""
    out = {}
    for i, owner in enumerate(owners):
        for key, v in vars(owner).items():
            values = v if isinstance(v, tuple) else (v,)
            for j, a in enumerate(values):
                if isinstance(a, np.ndarray):
                    out[f"{i}.{key}.{j}"] = a.tobytes()
    return out


def same_bits(a: Any, b: Any) -> bool:
    """Two diagnostics or estimates, equal to the bit: mappings key by key, arrays byte by byte, a NaN
    equal to a NaN."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same_bits(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.asarray(a).tobytes() == np.asarray(b).tobytes()
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))
