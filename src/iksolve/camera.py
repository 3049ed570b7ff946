"""A pinhole camera, so solves can stop when the error is below a pixel on screen."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import InputError


class Camera:
    """A pinhole camera looking along its own +z axis (the OpenCV convention).

    Args:
        pose: (4, 4) T_world_camera, the camera's frame in world coordinates.
        focal: focal length [pixels].

    Raises:
        InputError: a pose that is not a finite rigid transform, or focal <= 0.
    """

    def __init__(self, pose: np.ndarray, focal: float):
        matrix = np.asarray(pose, dtype=float)
        if matrix.shape != (4, 4) or not np.isfinite(matrix).all():
            raise InputError("camera pose must be a finite 4x4 matrix")
        rot = matrix[:3, :3]
        if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
            raise InputError("camera pose rotation is not a rotation matrix")
        if not (np.isfinite(focal) and focal > 0):
            raise InputError(f"camera focal must be finite and > 0 pixels, got {focal!r}")
        self.pose = matrix
        self.focal = float(focal)

    def _local(self, points: np.ndarray | Sequence[float]) -> np.ndarray:
        """Camera coordinates (*batch, 3) of world points (*batch, 3)."""
        return (np.asarray(points, dtype=float) - self.pose[:3, 3]) @ self.pose[:3, :3]

    def depth(self, point: Sequence[float]) -> float:
        """Distance [model units] of a world point (3,) in front of the camera, along its axis."""
        return float(self._local(point)[2])

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel offsets (*batch, 2) from the image centre of world points (*batch, 3)."""
        local = self._local(points)
        return self.focal * local[..., :2] / local[..., 2:3]

    def world_tolerance(self, point: Sequence[float], pixels: float) -> float:
        """World distance at `point` that projects to at most `pixels` on screen.

        Pixels u = f (x, y) / z of a point at camera coordinates (x, y, z) move by at most
        ``(f / z) sqrt(1 + (x^2 + y^2) / z^2)`` per unit of motion (the largest singular
        value of du/dp; off the axis a motion along the view moves the image too), so an
        error of this length keeps the screen error within `pixels` to first order.

        Raises:
            InputError: the point is not in front of the camera.
        """
        local = self._local(point)
        depth = float(local[2])
        if depth <= 0:
            raise InputError(f"goal target {np.asarray(point).tolist()} is behind the camera")
        spread = np.sqrt(1.0 + (local[0] ** 2 + local[1] ** 2) / depth ** 2)
        return pixels * depth / (self.focal * spread)
