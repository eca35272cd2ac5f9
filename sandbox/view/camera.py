"""Zooming the view about the pointer (viser's wheel zooms about the view's centre): for the
straight-down camera, where the camera and its look-at point go so that the ground point
under the pointer stays under it."""

from __future__ import annotations

import numpy as np

LOWEST, HIGHEST = 3.0, 400.0  # scene units above the look-at point


def zoom_about(
    position: np.ndarray, look_at: np.ndarray, fov: float, aspect: float, x: float, y: float,
    factor: float,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The camera's new position and look-at point; (x, y) is the pointer in [-1, 1] across
    the view (x right, y up), factor < 1 zooms in. The camera looks straight down with north
    up, as the view starts; the height stays between LOWEST and HIGHEST."""
    position, look_at = np.asarray(position, float), np.asarray(look_at, float)
    height = position[2] - look_at[2]
    half_h = height * np.tan(fov / 2)
    under = look_at[:2] + [x * half_h * aspect, y * half_h]  # the ground point at the pointer
    new_height = float(np.clip(height * factor, LOWEST, HIGHEST))
    k = new_height / height
    centre = under + (look_at[:2] - under) * k
    new_look = np.array([*centre, look_at[2]])
    return new_look + [0.0, position[1] - look_at[1], new_height], new_look


def framing(
    points: np.ndarray, fov: float, aspect: float = 1.0, least: float = 15.0, margin: float = 1.2
) -> tuple[np.ndarray, np.ndarray]:
    """The straight-down camera (position, look-at point) that shows every ground point of
    `points` ((n, 2), scene units) with a margin, over at least `least` units each way."""
    points = np.asarray(points, dtype=np.float64)
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2.0
    half = np.maximum((hi - lo) / 2.0 * margin, least / 2.0)
    height = np.clip(max(half[1], half[0] / aspect) / np.tan(fov / 2.0), LOWEST, HIGHEST)
    return np.array([centre[0], centre[1] - 0.01, height]), np.array([*centre, 0.0])
