"""The firmware's 32-bit compressed quaternion (quatcompress.h; cflib/utils/encoding.py).

Layout, most significant bits first: 2 bits index of the largest-magnitude
component, then the other three components in order, each as a sign bit and a
9-bit magnitude scaled so that 511 means 1/sqrt(2) (the largest possible value
of a non-largest component of a unit quaternion). The largest component is
rebuilt from the unit norm and is made positive (q and -q are one rotation).

Component order is (x, y, z, w). The arithmetic mirrors cflib's numpy code so
that the bits are identical.
"""

from __future__ import annotations

import numpy as np

_MASK9 = (1 << 9) - 1


def compress_quaternion(quat: tuple[float, float, float, float]) -> int:
    """(x, y, z, w), any non-zero norm -> uint32. Raises ValueError for a zero or non-finite quaternion."""
    q = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(q)
    if q.shape != (4,) or not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"orientation must be a finite non-zero quaternion (x, y, z, w), found {tuple(quat)}")
    q = q / norm
    i_largest = 0
    for i in range(1, 4):
        if abs(q[i]) > abs(q[i_largest]):
            i_largest = i
    negate = q[i_largest] < 0
    m_sqrt1_2 = 1.0 / np.sqrt(2)
    comp = i_largest
    for i in range(4):
        if i != i_largest:
            negbit = int((q[i] < 0) ^ negate)
            mag = int(_MASK9 * (abs(q[i]) / m_sqrt1_2) + 0.5)
            comp = (comp << 10) | (negbit << 9) | mag
    return comp


def decompress_quaternion(comp: int) -> tuple[float, float, float, float]:
    """uint32 -> unit quaternion (x, y, z, w) with the largest component positive."""
    q = [0.0, 0.0, 0.0, 0.0]
    i_largest = (comp >> 30) & 0x3
    sum_squares = 0.0
    for i in range(3, -1, -1):
        if i != i_largest:
            mag = comp & _MASK9
            negbit = (comp >> 9) & 0x1
            comp >>= 10
            value = mag / _MASK9 / np.sqrt(2)
            q[i] = float(-value if negbit else value)
            sum_squares += q[i] * q[i]
    q[i_largest] = float(np.sqrt(max(0.0, 1.0 - sum_squares)))
    return (q[0], q[1], q[2], q[3])
