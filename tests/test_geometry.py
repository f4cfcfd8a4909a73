"""Differential geometry: projection onto the surface, curvature against
closed forms (sphere, torus, cylinder)."""

from __future__ import annotations

import numpy as np

import sdfc
from sdfc.cpu import geometry


def _dirs(n, seed=0):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_sphere_curvature_and_projection():
    r = 0.7
    scene = sdfc.Scene(sdfc.sphere(radius=r))
    start = _dirs(200) * np.random.default_rng(1).uniform(0.3, 2.0, (200, 1))
    p, res = scene.project(start)
    assert np.all(res < 1e-6)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), r, atol=1e-6)
    k, h = scene.curvature(p)
    np.testing.assert_allclose(k, 1 / r**2, rtol=1e-3)
    np.testing.assert_allclose(h, 1 / r, rtol=1e-3)


def test_gradient_is_the_unit_normal_of_a_sphere():
    scene = sdfc.Scene(sdfc.sphere(radius=1.0))
    p = _dirs(50) * 1.3
    np.testing.assert_allclose(geometry.gradient(scene, p), p / 1.3, atol=1e-6)


def test_torus_curvature_closed_form():
    big, small = 1.0, 0.3
    scene = sdfc.Scene(sdfc.torus(major_radius=big, minor_radius=small))
    rng = np.random.default_rng(2)
    u, v = rng.uniform(0, 2 * np.pi, 100), rng.uniform(0, 2 * np.pi, 100)
    ring = big + small * np.cos(v)
    p = np.stack([ring * np.cos(u), small * np.sin(v), ring * np.sin(u)], -1)
    p, res = scene.project(p + rng.normal(0, 0.01, p.shape))
    assert np.all(res < 1e-6)
    # The angle round the tube of the projected points.
    radial = np.hypot(p[:, 0], p[:, 2]) - big
    cv = radial / small
    k, h = scene.curvature(p)
    np.testing.assert_allclose(k, cv / (small * (big + small * cv)), atol=2e-3)
    np.testing.assert_allclose(h, (big + 2 * small * cv) / (2 * small * (big + small * cv)),
                               atol=2e-3)


def test_cylinder_curvature_closed_form():
    r = 0.5
    scene = sdfc.Scene(sdfc.cylinder(radius=r, height=4.0))
    ang = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    p = np.stack([np.cos(ang) * 0.8, np.linspace(-1, 1, 40), np.sin(ang) * 0.8], -1)
    p, res = scene.project(p)
    assert np.all(res < 1e-6)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 2]), r, atol=1e-6)
    k, h = scene.curvature(p)
    np.testing.assert_allclose(k, 0, atol=1e-4)
    np.testing.assert_allclose(h, 1 / (2 * r), rtol=1e-3)
