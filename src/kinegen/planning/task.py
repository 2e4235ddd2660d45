"""The needle task: an entry point and a target in {s}, and the straight line between.

The task is 5-DoF: the needle's axis (2) and its tip (3); the roll about the axis is
left to the planner.
"""

from dataclasses import dataclass

import numpy as np


@dataclass
class Task:
    entry: np.ndarray  # (3,) mm in {s}
    target: np.ndarray  # (3,) mm in {s}

    def __post_init__(self):
        self.entry = _point(self.entry, "entry")
        self.target = _point(self.target, "target")
        if self.depth < 1e-6:
            raise ValueError("target must differ from the entry point (insertion depth 0)")

    @property
    def depth(self):
        """Insertion depth |target - entry| (mm)."""
        return float(np.linalg.norm(self.target - self.entry))

    @property
    def axis(self):
        """u: unit vector from entry to target, the needle axis during the insertion."""
        return (self.target - self.entry) / self.depth

    def normals(self):
        """(e1, e2): an orthonormal pair perpendicular to the axis."""
        u = self.axis
        helper = np.eye(3)[np.argmin(np.abs(u))]
        e1 = np.cross(u, helper)
        e1 /= np.linalg.norm(e1)
        return e1, np.cross(u, e1)

    def line_deviation(self, tips):
        """Distance (mm) of points (..., 3) from the insertion line."""
        rel = np.asarray(tips) - self.entry
        along = rel @ self.axis
        return np.linalg.norm(rel - along[..., None] * self.axis, axis=-1)

    def progress(self, tips):
        """Advance (mm) of points (..., 3) along the axis from the entry."""
        return (np.asarray(tips) - self.entry) @ self.axis


def _point(value, name):
    p = np.asarray(value, dtype=float).reshape(-1)
    if p.shape != (3,):
        raise ValueError(f"{name} needs 3 coordinates (x, y, z in mm, frame {{s}}), got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} has a NaN or Inf coordinate: {p.tolist()}")
    return p


def default_task(robot):
    """The demo: entry 20 mm in front (+y_s) of the home needle tip, target 30 mm deeper
    along an axis tilted 15 deg from z_s towards +y_s and 10 deg about z_s."""
    tip = robot.needle_tip(robot.home)
    entry = tip + np.array([0.0, 20.0, 0.0])
    tilt, azimuth = np.radians(15.0), np.radians(100.0)
    axis = np.array([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)])
    return Task(entry, entry + 30.0 * axis)
