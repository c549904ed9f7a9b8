"""Arithmetic whose bytes are the same on every machine.

Decisions and log lines must not depend on the CPU a run lands on
(docs/determinism.md). numpy's dot products and
`linalg` go through BLAS and LAPACK, whose kernels (chosen per CPU, or by
`OPENBLAS_CORETYPE`) sum in different orders; numpy's own `exp` and `log`
loops take a SIMD path on CPUs that have AVX-512 and differ from libm in the
last bit. So what feeds a decision is computed here instead, in plain
Python floats: every sum is `math.fsum` (correctly rounded, so its order
does not matter), every product one IEEE multiplication, and the
transcendental functions the `math` module's (the C library's).

These are the small dense problems the models pose: a least-squares line,
and the normal equations of a least-squares fit of a few columns, with the
condition number numpy's `cond` would report for them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import mul

Matrix = list[list[float]]

_JACOBI_SWEEPS = 64  # a 4x4 converges in under ten; this only bounds a pathology


def mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values)


def dot(xs: Sequence[float], ys: Sequence[float]) -> float:
    if len(xs) != len(ys):
        raise ValueError(f"dot of {len(xs)} and {len(ys)} values")
    return math.fsum(map(mul, xs, ys))


def line_fit(xs: Sequence[float], ys: Sequence[float]) -> tuple[float, float]:
    """Least-squares (slope, intercept) of y = slope*x + intercept, by the
    centred closed form (n >= 2 and xs not all equal)."""
    x_mean, y_mean = mean(xs), mean(ys)
    xc = [x - x_mean for x in xs]
    slope = dot(xc, [y - y_mean for y in ys]) / dot(xc, xc)
    return slope, y_mean - slope * x_mean


def gram(columns: Sequence[Sequence[float]]) -> Matrix:
    """X^T X for X given by its columns, each entry once above the diagonal
    and mirrored (a product does not depend on the order of its factors,
    nor an fsum on the order of its terms)."""
    n = len(columns)
    product = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            product[i][j] = product[j][i] = dot(columns[i], columns[j])
    return product


def condition_number(symmetric: Matrix) -> float:
    """The 2-norm condition number of a symmetric positive semi-definite
    matrix: its largest eigenvalue over its smallest (inf when singular),
    the eigenvalues by cyclic Jacobi rotations in a fixed order."""
    a = [row[:] for row in symmetric]
    n = len(a)
    for _ in range(_JACOBI_SWEEPS):
        off = math.fsum(a[i][j] * a[i][j] for i in range(n) for j in range(n) if i != j)
        scale = math.fsum(a[i][i] * a[i][i] for i in range(n))
        if off <= 1e-30 * scale:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                if a[p][q] == 0.0:
                    continue
                theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q])
                t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for row in a:  # columns p and q
                    akp, akq = row[p], row[q]
                    row[p], row[q] = c * akp - s * akq, s * akp + c * akq
                row_p, row_q = a[p], a[q]
                for k in range(n):  # rows p and q
                    apk, aqk = row_p[k], row_q[k]
                    row_p[k], row_q[k] = c * apk - s * aqk, s * apk + c * aqk
    eigen = [abs(a[i][i]) for i in range(n)]
    smallest = min(eigen)
    return math.inf if smallest == 0.0 else max(eigen) / smallest


def inverse(square: Matrix) -> Matrix:
    """The inverse by Gauss-Jordan elimination with partial pivoting; a
    singular matrix raises ZeroDivisionError (callers check the condition
    number first)."""
    n = len(square)
    a = [[*row, *(1.0 if i == j else 0.0 for j in range(n))] for i, row in enumerate(square)]
    for col in range(n):
        pivot = max(range(col, n), key=lambda r: abs(a[r][col]))
        a[col], a[pivot] = a[pivot], a[col]
        head = a[col][col]
        a[col] = [v / head for v in a[col]]
        for r in range(n):
            if r != col and a[r][col] != 0.0:
                factor = a[r][col]
                a[r] = [v - factor * w for v, w in zip(a[r], a[col], strict=True)]
    return [row[n:] for row in a]


def apply(matrix: Matrix, vector: Sequence[float]) -> list[float]:
    return [dot(row, vector) for row in matrix]
