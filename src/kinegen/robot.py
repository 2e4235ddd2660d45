"""The package users import: ``Robot`` wraps one geometry's generated NumPy module.

``Robot.default()`` imports the committed module in generated/paper_table1/python;
``Robot.from_file(path)`` renders the module for that geometry (cached by the inputs
hash under ``$KINEGEN_CACHE`` or ~/.cache/kinegen) and imports it. Single calls
raise ``KinematicsError`` naming the leg and the limit; ``check=False`` returns the
module's ``Result`` with a per-row status instead.
"""

import importlib.util
import json
import os
from pathlib import Path

import numpy as np

from . import paths, render
from .geometry import Geometry, default_geometry, load_geometry
from .status import CODE, describe_status


class KinematicsError(ValueError):
    """A pose or actuator set the robot cannot realise; ``status``, ``leg``, ``row``."""

    def __init__(self, what, status, leg, limit, row=None):
        self.status, self.leg, self.limit, self.row = int(status), int(leg), int(limit), row
        where = f" (row {row})" if row is not None else ""
        super().__init__(f"{what}{where}: {describe_status(self.status, self.leg, self.limit)}")


def _cache_root():
    return Path(os.environ.get("KINEGEN_CACHE", Path.home() / ".cache" / "kinegen"))


def _import_module(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_numpy_module(geometry, out_root=None):
    """Generate (if stale) and import the NumPy module of ``geometry``."""
    digest = render.inputs_hash(geometry)
    if out_root is None:
        manifest = paths.GENERATED / geometry.name / render.MANIFEST
        if manifest.is_file() and json.loads(manifest.read_text())["inputs_sha256"] == digest:
            out_root = paths.GENERATED  # the committed module is current: import it as is
        else:
            out_root = _cache_root() / digest[:16]
            render.generate(geometry, out_root, backends=["python"])
    else:
        render.generate(geometry, out_root, backends=["python"])
    path = Path(out_root) / geometry.name / "python" / f"{geometry.name}_kinematics.py"
    return _import_module(path, f"{geometry.name}_kinematics")


def _raise_on_failure(what, result):
    status = np.asarray(result.status)
    bad = np.flatnonzero(status.ravel() != CODE["OK"])
    if bad.size:
        i = bad[0]
        row = None if status.ndim == 0 else int(i)
        leg, limit = np.ravel(result.leg)[i], np.ravel(result.limit)[i]
        raise KinematicsError(what, status.ravel()[i], leg, limit, row)
    return result.value


class Module:
    """One module of the robot (bottom or top): its solvers with error checking."""

    def __init__(self, kin, which):
        self._kin, self._which = kin, which

    def ik(self, pose, check=True):
        r = getattr(self._kin, f"{self._which}_ik")(pose)
        return _raise_on_failure(f"{self._which} IK", r) if check else r

    def fk(self, actuators, previous=None, check=True):
        r = getattr(self._kin, f"{self._which}_fk")(actuators, previous)
        return _raise_on_failure(f"{self._which} FK", r) if check else r

    def fk_all(self, d):
        """Bottom only: (poses (..., m, 3), valid (..., m), status) of every real mode."""
        if self._which != "bottom":
            raise AttributeError("fk_all: the top module's FK is Newton from a seed")
        return self._kin.bottom_fk_all(d)


class Robot:
    """The 6-DoF robot of one geometry.

    pose (..., 6) = p_x, p_y, phi, q_z, psi_x, psi_y (mm, rad);
    q (..., 6) = d_1, d_2, d_3, theta_11, theta_21, theta_31 (mm, rad).
    """

    def __init__(self, geometry: Geometry, kinematics=None):
        self.geometry = geometry
        self.kin = kinematics if kinematics is not None else load_numpy_module(geometry)
        self.bottom = Module(self.kin, "bottom")
        self.top = Module(self.kin, "top")

    @classmethod
    def default(cls):
        return cls(default_geometry())

    @classmethod
    def from_file(cls, path):
        return cls(load_geometry(path))

    @property
    def home(self):
        return self.kin.HOME_POSE.copy()

    def ik(self, pose, check=True):
        r = self.kin.ik(pose)
        return _raise_on_failure("IK", r) if check else r

    def fk(self, q, previous=None, check=True):
        r = self.kin.fk(q, previous)
        return _raise_on_failure("FK", r) if check else r

    def parasitic(self, pose):
        """(q_x, q_y, psi_z) following from the pose."""
        return self.kin.parasitic(pose)

    def transform(self, pose):
        """T_sc (..., 4, 4)."""
        return self.kin.transform(pose)

    def needle_tip(self, pose):
        """Needle tip in {s} (..., 3)."""
        return self.kin.needle_tip(pose)

    def jacobian(self, q, pose):
        """(J_pose, J_twist, dets): see the generated module's ``jacobian``."""
        return self.kin.jacobian(q, pose)

    def conditioning(self, q, pose):
        """Condition numbers (..., 2) of the bottom and top pose Jacobians.

        Angular rows are scaled to lengths (by |b| for phi, r_c for psi) so that the
        number compares like with like; it grows without bound at a singularity.
        """
        kin = self.kin
        rows = np.r_[1.0, 1.0, kin.METRIC_B, 1.0, kin.METRIC_R_C, kin.METRIC_R_C]
        cols = np.r_[1.0, 1.0, 1.0, kin.L_1, kin.L_1, kin.L_1]  # theta_i1 as knee travel
        scaled = self.kin.jacobian(q, pose)[0] * rows[:, None] / cols[None, :]
        blocks = (scaled[..., :3, :3], scaled[..., 3:, 3:])
        return np.stack([np.linalg.cond(b) for b in blocks], -1)
