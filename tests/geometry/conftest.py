"""Synthetic scans shared by the geometry tests (noise-free unless a test adds noise)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from teleosand.geometry.synthetic import Surface


def grid_cloud(surface: Surface, half: float = 0.1, spacing: float = 1e-3) -> np.ndarray:
    """Exact points of ``surface`` on a square x-y grid, m."""
    n = round(2 * half / spacing) + 1
    x, y = np.meshgrid(np.linspace(-half, half, n), np.linspace(-half, half, n))
    return np.column_stack([x.ravel(), y.ravel(), surface.height(x, y).ravel()])


def on_surface(surface: Surface, x: float, y: float) -> np.ndarray:
    return np.array([x, y, float(surface.height(x, y))])


def axis_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two axes (sign-free), deg."""
    c = abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(min(c, 1.0))))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def closed_slab(surface: Surface, thickness: float, size: tuple[float, float] = (0.3, 0.2),
                spacing: float = 4e-3) -> trimesh.Trimesh:  # fmt: skip
    """A closed, outward-wound slab whose top is ``surface`` and whose bottom is the top
    moved ``thickness`` (m) down: a thin part's two sides, as a CAD export or a merged scan
    holds them."""
    box = trimesh.creation.box(extents=(*size, thickness)).subdivide_to_size(spacing, 20)
    v = np.array(box.vertices)
    v[:, 2] += surface.height(v[:, 0], v[:, 1]) - 0.5 * thickness
    return trimesh.Trimesh(v, box.faces, process=True)
