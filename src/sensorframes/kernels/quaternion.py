"""Tables of the quaternion -> matrix formula shared by the block kernels (quaternion.py, _euler_kernels.py).

With ``|q|² = q0² + q1² + q2² + q3²`` the global->sensor matrix of ``q`` (the module docstring of
:mod:`sensorframes.quaternion`) times ``|q|²`` is a quadratic form in q, exact without a square
root; the kernels compute it and divide (or not: Euler angles do not change under a positive
scale).
"""

OFF_DIAGONAL = {
    (0, 1): (1, 2, (0, 3), +1),
    (1, 0): (1, 2, (0, 3), -1),
    (0, 2): (1, 3, (0, 2), -1),
    (2, 0): (1, 3, (0, 2), +1),
    (1, 2): (2, 3, (0, 1), +1),
    (2, 1): (2, 3, (0, 1), -1),
}
"""``(m, n) -> (u, v, (w0, w1), sign)``: ``|q|² R[m, n] = 2 (q_u q_v + sign q_w0 q_w1)``."""

SAFE_SQUARED = {"d": (1e-290, 1e290), "f": (1e-30, 1e30)}
"""By dtype character, the open range of ``|q|²`` in which the squares are exact (no over- or
underflow); rows outside it are normalised first."""
