"""``python -m benchmarks.tools.fit_atan``: the partial-fraction coefficients of ``sensorframes.kernels.fastmath``.

``atan(t) = t + t z g(z)`` with ``z = t²`` in [0, 1]; ``g(z) = (atan(sqrt z)/sqrt z - 1)/z`` is
fitted by a rational function ``P/Q`` of type (q-1, q), weighted so that its error is measured as
the relative error it causes in ``atan(t)`` (weight ``z / (1 + z g)``), by Lawson's iteration
(iteratively reweighted least squares, which converges to the minimax fit) on Chebyshev points in
150-bit arithmetic. The poles of ``P/Q`` (real and negative: ``g`` is a Stieltjes function) and
their residues give ``g = sum_i w_i / (z + b_i)``; the printed coefficients are rounded to float64
and the maximum relative error of ``atan`` with them is computed in exact arithmetic. q = 6 for
float64, 3 for float32. Needs ``mpmath`` (``pip install mpmath``).
"""

from __future__ import annotations

import argparse


def fit(q: int, points: int = 400, iterations: int = 100):
    """``(max relative atan error, [(b_i, w_i), ...])`` of the type (q-1, q) fit, coefficients as mpf."""
    import mpmath as mp

    mp.mp.prec = 150

    def g(z):
        s = mp.sqrt(z)
        return (mp.atan(s) / s - 1) / z if z else mp.mpf(-1) / 3

    zs = [(1 - mp.cos(mp.pi * (k + mp.mpf(1) / 2) / points)) / 2 for k in range(points)]
    gs = [g(z) for z in zs]
    scale = [z / (1 + z * v) for z, v in zip(zs, gs)]
    weights = [mp.mpf(1)] * points
    best = None
    for _ in range(iterations):
        # unknowns p_0..p_{q-1}, c_1..c_q of P(z) - g(z) (1 + sum c_k z^k) = 0, weighted
        rows, rhs = [], []
        for z, v, wt in zip(zs, gs, weights):
            r = mp.sqrt(wt)
            rows.append([r * z**k for k in range(q)] + [-r * v * z**k for k in range(1, q + 1)])
            rhs.append(r * v)
        A, b = mp.matrix(rows), mp.matrix(rhs)
        sol = mp.lu_solve(A.T * A, A.T * b)
        P = [sol[k] for k in range(q)]
        Q = [mp.mpf(1)] + [sol[q + k - 1] for k in range(1, q + 1)]
        errors = [abs(mp.polyval(P[::-1], z) / mp.polyval(Q[::-1], z) - v) * s for z, v, s in zip(zs, gs, scale)]
        worst = max(errors)
        if best is None or worst < best[0]:
            best = (worst, P, Q)
        total = sum(e * wt for e, wt in zip(errors, weights))
        weights = [max(wt * e / total, mp.mpf(10) ** -40) for wt, e in zip(weights, errors)]
    _, P, Q = best
    dQ = [k * Q[k] for k in range(1, len(Q))]
    terms = sorted((-mp.re(r), mp.re(mp.polyval(P[::-1], r) / mp.polyval(dQ[::-1], r)))
                   for r in mp.polyroots(Q[::-1], maxsteps=300, extraprec=300))
    worst = mp.mpf(0)
    for k in range(1, 4001):  # the atan error with the coefficients rounded to float64
        t = mp.mpf(k) / 4000
        z = t * t
        approx = t + t * z * sum(mp.mpf(float(w)) / (z + mp.mpf(float(b))) for b, w in terms)
        worst = max(worst, abs(approx / mp.atan(t) - 1))
    return worst, terms


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terms", type=int, nargs="*", default=[6, 3], help="partial-fraction terms (default 6 3)")
    args = parser.parse_args(argv)
    for q in args.terms:
        worst, terms = fit(q)
        print(f"# {q} terms: max relative error of atan on [0, 1] {float(worst):.2e}")
        print("(" + "".join(f"\n    ({float(b)!r}, {float(w)!r})," for b, w in terms) + "\n)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
