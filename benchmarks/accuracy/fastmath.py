"""``python -m benchmarks.accuracy.fastmath``: the error of the vectorised atan2 and of the kernels built on it.

1. ``sensorframes.kernels.fastmath.atan2`` against ``np.arctan2`` (this platform's libm) and against the
   exact value (``np.arctan2`` in ``np.longdouble``, 64-bit mantissa, where the platform has it),
   float64 and float32, over ``-n`` random pairs drawn four ways (every magnitude from 1e-20 to
   1e20 and sign; |y| within 1e-7 of |x|, the octant boundary; y/x uniform in [-1, 1]; y/x within
   1e-12 of an axis) and over the grid of special values (±0, subnormals, ±1, huge, ±inf, NaN),
   where the results must equal libm's bit for bit, sign of zero included.
2. Each frame's angle kernel (``_euler_kernels.natural_block``) against the same kernel with
   libm's ``arctan2`` (``libm_atan2_into``): identical atan2 arguments, so the difference is the
   atan2 alone, in ulp of the angle in degrees; on random rotations, matrices at and near gimbal
   lock and at ±90/±180-degree angles, float64 and float32.
3. The eCompass inclination (the half-angle ``2 atan((m.D) / (|m| + |D x m|))`` with the vectorised
   atan) and the same inclination by libm, ``arctan2(m.D, |D x m|)`` in float64, both against the
   value computed in ``np.longdouble`` from the same readings: the largest error in degrees.

An error in ulp is ``|ours - reference| / spacing(reference)`` in the result's dtype.
"""

from __future__ import annotations

import argparse

import numpy as np

import sensorframes as sf
from sensorframes._arrays import RAD
from sensorframes.kernels import euler as _euler_kernels
from sensorframes.kernels import fastmath as _fastmath

from ..tools import environment

SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 1e-310, 1e-300, -1e-300, 1e-30, 0.5, 1.0, -1.0, 2.0, 1e30, -1e30, 1e300,
           1.7e308, -1.7e308, np.inf, -np.inf, np.nan]


def ulps(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """``|got - ref|`` in units of the spacing of ``ref`` in ``got``'s dtype (0 where both are equal or NaN)."""
    dtype = got.dtype
    r = ref.astype(dtype)
    spacing = np.spacing(np.abs(r)).astype(np.longdouble)
    diff = np.abs(got.astype(np.longdouble) - ref.astype(np.longdouble))
    same = (got == r) | (np.isnan(got) & np.isnan(r))
    return np.where(same, 0.0, diff / np.where(spacing > 0, spacing, 1.0)).astype(np.float64)


def pairs(n: int, kind: int, rng) -> tuple[np.ndarray, np.ndarray]:
    x = rng.normal(size=n) * np.exp(rng.uniform(-46, 46, n))
    if kind == 0:
        y = rng.normal(size=n) * np.exp(rng.uniform(-46, 46, n))
    elif kind == 1:
        y = x * rng.choice([-1.0, 1.0], n) * (1 + rng.normal(size=n) * 1e-7)
    elif kind == 2:
        y = x * rng.uniform(-1, 1, n)
    else:
        y = x * rng.normal(size=n) * 1e-12
    swap = rng.random(n) < 0.5
    return np.where(swap, x, y), np.where(swap, y, x)


def atan2_errors(n: int, rng) -> list[str]:
    lines = []
    exact_available = np.finfo(np.longdouble).nmant > 52
    for dtype in (np.float64, np.float32):
        worst_libm = worst_exact = worst_libm_itself = 0.0
        exact_share = 0.0
        chunk = 1_000_000
        for lo in range(0, n, chunk):
            m = min(chunk, n - lo)
            y, x = pairs(m, (lo // chunk) % 4, rng)
            y, x = y.astype(dtype), x.astype(dtype)
            ours, libm = _fastmath.atan2(y, x), np.arctan2(y, x)
            e = ulps(ours, libm)
            worst_libm = max(worst_libm, float(e.max()))
            exact_share += float((e == 0).sum())
            if exact_available:
                exact = np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble))
                worst_exact = max(worst_exact, float(ulps(ours, exact).max()))
                worst_libm_itself = max(worst_libm_itself, float(ulps(libm, exact).max()))
        with np.errstate(over="ignore"):
            grid = np.array(SPECIAL).astype(dtype)  # float32: the huge ones become inf, the tiny ones 0
        Y, X = (v.ravel() for v in np.meshgrid(grid, grid))
        ours, libm = _fastmath.atan2(Y, X), np.arctan2(Y, X)
        special = ~np.isfinite(Y) | ~np.isfinite(X) | (Y == 0) | (X == 0)
        same = (ours == libm) & (np.signbit(ours) == np.signbit(libm)) | (np.isnan(ours) & np.isnan(libm))
        exact_txt = (f"; vs exact {worst_exact:.2f} ulp (libm itself {worst_libm_itself:.2f})"
                     if exact_available else "")
        lines.append(f"atan2 {np.dtype(dtype).name}: {n:,} pairs, max {worst_libm:.2f} ulp vs libm "
                     f"({exact_share / n:.1%} identical){exact_txt}; special grid: {int((same & special).sum())} of "
                     f"{int(special.sum())} pairs with a zero, inf or NaN identical to libm, the other "
                     f"{int((~special).sum())} within {float(ulps(ours, libm)[~special].max()):.2f} ulp")
    return lines


def kernel_inputs(frame: sf.Frame, n: int, rng) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    R = sf.matrix_from_quaternion(q)
    m = n // 4
    free, yaw = rng.uniform(-180, 180, m), rng.uniform(0, 360, m)
    lock = rng.choice([-90.0, 90.0, 89.9999999, -89.9999999], m)
    edge = rng.choice([0.0, 90.0, -90.0, 180.0, -180.0, 45.0], (3, m))
    roll, pitch = (free, lock) if frame.outer == "roll" else (lock, free)
    return np.concatenate([R, frame.matrix(roll, pitch, yaw), frame.matrix(*edge)])


def kernel_errors(n: int, rng) -> list[str]:
    """Per frame and dtype: the largest error of each angle in ulp of the angle, and, for the samples
    above 3 ulp (the range rule moved them by 180 or 360, rounding at that size), in ulp of 360."""
    lines = []
    names = ("outer", "middle", "yaw", "tilt")
    for frame in (sf.NED, sf.ANDROID, sf.WIN8):
        R64 = kernel_inputs(frame, n, rng)
        for dtype in (np.float64, np.float32):
            R = R64.astype(dtype)
            worst, over, worst360 = np.zeros(4), np.zeros(4, int), np.zeros(4)
            for lo in range(0, R.shape[0], 4096):
                E = R[lo:lo + 4096].transpose(1, 2, 0)
                outs = [_euler_kernels.natural_angles(frame, E, atan2_into)
                        for atan2_into in (_fastmath.atan2_into, _euler_kernels.libm_atan2_into)]
                e = ulps(outs[0], outs[1])
                worst = np.maximum(worst, e.max(axis=1))
                big = e > 3
                over += big.sum(axis=1)
                e360 = np.where(big, np.abs(outs[0] - outs[1]) / np.spacing(dtype(360.0)), 0.0)
                worst360 = np.maximum(worst360, e360.max(axis=1))
            txt = ", ".join(f"{a} {w:.2f}" + (f" ({c} over 3 ulp, within {w3:.2f} ulp of 360)" if c else "")
                            for a, w, c, w3 in zip(names, worst, over, worst360))
            lines.append(f"kernel {frame.name} {np.dtype(dtype).name}: {R.shape[0]:,} matrices, max ulp vs libm: {txt}")
    return lines


def inclination_errors(n: int, rng) -> list[str]:
    accel = rng.normal(size=(n, 3)) * rng.uniform(0.5, 2.0, (n, 1))
    mag = rng.normal(size=(n, 3)) * 50.0
    a, m = accel.astype(np.longdouble), mag.astype(np.longdouble)

    def inclination(a, m, atan2):
        down = a / np.sqrt((a * a).sum(axis=1, keepdims=True))
        across = np.cross(down, m)
        return np.degrees(atan2((m * down).sum(axis=1), np.sqrt((across * across).sum(axis=1))))

    exact = inclination(a, m, np.arctan2)
    ours = sf.NED.ecompass(accel, mag)[1]
    libm = inclination(accel, mag, np.arctan2)
    ok = np.isfinite(ours)
    e_ours, e_libm = (float(np.abs(v[ok] - exact[ok]).max()) for v in (ours, libm))
    return [f"ecompass inclination float64: {int(ok.sum()):,} readings, max error {e_ours:.1e} degrees "
            f"(libm's arctan2 on the same float64 steps: {e_libm:.1e})"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=float, default=1e7, help="random atan2 pairs per dtype (default 1e7)")
    parser.add_argument("--matrices", type=float, default=1e6, help="random matrices per frame (default 1e6)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    print(*environment.describe(environment.machine()), sep="\n")
    for line in atan2_errors(int(args.n), rng):
        print(line, flush=True)
    for line in kernel_errors(int(args.matrices), rng):
        print(line, flush=True)
    for line in inclination_errors(int(args.matrices), rng):
        print(line, flush=True)
    print(f"(degrees per radian {RAD!r})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
