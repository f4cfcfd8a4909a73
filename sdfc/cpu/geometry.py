"""Differential geometry of a scene's surface S = {p : f(p) = 0}, on the CPU.

Everything here evaluates the field in float64 with the numpy reference
(``reference.evaluate`` of the compiled lines, the field ``scene.distance``
returns and the renderer traces), so finite differences are not drowned by
float32 rounding and agree with the analytic gradient of ``sdfc.cpu.gradient``,
which differentiates the same lines.  (The tree walk ``reference.eval_tree``
gives the same field except under a fused chain of non-uniform scales, whose
distance factor is the smallest singular value of the product rather than the
product of each transform's.)

Sign convention: f < 0 inside, so the unit normal n = grad f / |grad f| points
outwards.  The mean curvature is H = div(n) / 2 (half the sum of the principal
curvatures), positive where the surface bends away from its normal as on a
convex body: a sphere of radius r has H = 1/r and Gaussian curvature K = 1/r^2.
"""

from __future__ import annotations

import numpy as np

from ..compiler.interface import Frame
from ..core.errors import UsageError
from .reference import evaluate

GRAD_STEP = 1e-5
HESS_STEP = 1e-3


def field(scene: Frame, points: np.ndarray) -> np.ndarray:
    """f at ``points`` ((N, 3)), float64, from the compiled lines."""
    return evaluate(scene.program, np.asarray(points, np.float64))[:, 0]


def gradient(scene: Frame, points: np.ndarray, h: float = GRAD_STEP) -> np.ndarray:
    """grad f at ``points`` by central differences: (f(p + h e_i) - f(p - h e_i)) / 2h."""
    p = np.asarray(points, np.float64)
    taps = np.concatenate([p + h * e for e in np.eye(3)] + [p - h * e for e in np.eye(3)])
    f = field(scene, taps).reshape(6, len(p))
    return ((f[:3] - f[3:]) / (2 * h)).T


def hessian(scene: Frame, points: np.ndarray, h: float = HESS_STEP) -> np.ndarray:
    """(N, 3, 3) second derivatives of f by central differences of step ``h``."""
    p = np.asarray(points, np.float64)
    e = np.eye(3) * h
    f0 = field(scene, p)
    out = np.zeros((len(p), 3, 3))
    for i in range(3):
        fp, fm = field(scene, p + e[i]), field(scene, p - e[i])
        out[:, i, i] = (fp - 2 * f0 + fm) / h**2
        for j in range(i + 1, 3):
            s = (field(scene, p + e[i] + e[j]) - field(scene, p + e[i] - e[j])
                 - field(scene, p - e[i] + e[j]) + field(scene, p - e[i] - e[j])) / (4 * h**2)
            out[:, i, j] = out[:, j, i] = s
    return out


def project(scene: Frame, points: np.ndarray, tol: float = 1e-9,
            max_iter: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps p <- p - f(p) grad f / |grad f|^2 from each point towards S.

    Returns the projected points and their residual |f| (float64)."""
    p = _points(points).copy()
    for _ in range(max_iter):
        f = field(scene, p)
        todo = np.abs(f) > tol
        if not todo.any():
            break
        g = gradient(scene, p[todo])
        gg = np.maximum(np.sum(g * g, -1), 1e-30)
        p[todo] -= (f[todo] / gg)[:, None] * g
    return p, np.abs(field(scene, p))


def curvature(scene: Frame, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian K and mean H curvature of the level set of f through each point.

    K = g^T adj(Hf) g / |g|^4 and H = (|g|^2 tr(Hf) - g^T Hf g) / (2 |g|^3), g =
    grad f and Hf its Hessian (see the module's sign convention)."""
    p = _points(points)
    g = gradient(scene, p)
    hf = hessian(scene, p)
    n2 = np.sum(g * g, -1)
    adj = _adjugate(hf)
    gauss = np.einsum("ni,nij,nj->n", g, adj, g) / n2**2
    ghg = np.einsum("ni,nij,nj->n", g, hf, g)
    mean = (n2 * np.trace(hf, axis1=1, axis2=2) - ghg) / (2 * n2**1.5)
    return gauss, mean


def _adjugate(m: np.ndarray) -> np.ndarray:
    """Adjugate (transposed cofactors) of each 3x3 matrix."""
    out = np.empty_like(m)
    for i in range(3):
        for j in range(3):
            rows = [r for r in range(3) if r != j]
            cols = [c for c in range(3) if c != i]
            minor = m[:, rows][:, :, cols]
            out[:, i, j] = (-1) ** (i + j) * (minor[:, 0, 0] * minor[:, 1, 1]
                                              - minor[:, 0, 1] * minor[:, 1, 0])
    return out


def _points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
        raise UsageError(f"points must be a finite (N, 3) array, got shape {pts.shape}")
    return pts
