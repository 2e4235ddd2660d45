"""The package users import: ``Robot`` wraps one geometry's generated NumPy module.

``Robot.default()`` imports the committed module in generated/paper_table1/python;
``Robot.from_file(path)`` renders the module for that geometry (cached by the inputs
hash under ``$KINEGEN_CACHE`` or ~/.cache/kinegen) and imports it. Single calls
raise ``KinematicsError`` naming the leg and the limit; ``check=False`` returns the
module's ``Result`` with a per-row status instead.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from types import ModuleType
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import cache
from .geometry import Geometry, default_geometry, load_geometry
from .status import CODE, describe_status


class Result(NamedTuple):
    """What a solver returns with ``check=False`` (the generated module's ``Result``).

    ``value`` (..., n): the solution, NaN on failed rows; ``status`` (...): a code of
    :mod:`kinegen.status` per row (0 = OK); ``leg`` (...): the leg to blame (bottom
    1..3, top 4..6 in whole-robot calls, 1..3 in a module's own, 0 none); ``limit``
    (...): the ``LIMITS`` code of the limit that failed (0 none).
    """

    value: NDArray[np.float64]
    status: NDArray[np.int_]
    leg: NDArray[np.int_]
    limit: NDArray[np.int_]


class _ResultLike(Protocol):
    value: Any
    status: Any
    leg: Any
    limit: Any


class KinematicsError(ValueError):
    """A pose or actuator set the robot cannot realise.

    Attributes: ``status`` (a :mod:`kinegen.status` code), ``leg`` (bottom 1..3, top
    4..6 in whole-robot calls, 0 none), ``limit`` (a ``LIMITS`` code), ``row`` (the
    first failing row of a batch, None for a single call). The message names them:
    ``IK (row 2): JOINT_LIMIT: leg 2: slider stroke d_i``.
    """

    def __init__(
        self, what: str, status: int, leg: int, limit: int, row: int | None = None
    ) -> None:
        self.status, self.leg, self.limit, self.row = int(status), int(leg), int(limit), row
        where = f" (row {row})" if row is not None else ""
        super().__init__(f"{what}{where}: {describe_status(self.status, self.leg, self.limit)}")


def _import_module(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_numpy_module(geometry: Geometry, out_root: str | Path | None = None) -> ModuleType:
    """Generate (if stale) and import the NumPy module of ``geometry``.

    Without ``out_root``: the committed module when its inputs hash is current, else
    one rendered once into ``$KINEGEN_CACHE`` (default ~/.cache/kinegen/<hash>/); the
    rule is kinegen.cache's, the planner's CasADi module's too.
    """
    path = cache.module_path(geometry, "python", out_root)
    return _import_module(path, f"{geometry.name}_kinematics")


def _raise_on_failure(what: str, result: _ResultLike) -> Any:
    status = np.asarray(result.status)
    bad = np.flatnonzero(status.ravel() != CODE["OK"])
    if bad.size:
        i = bad[0]
        row = None if status.ndim == 0 else int(i)
        leg, limit = np.ravel(result.leg)[i], np.ravel(result.limit)[i]
        raise KinematicsError(what, status.ravel()[i], leg, limit, row)
    return result.value


class Module:
    """One module of the robot (``robot.bottom`` or ``robot.top``) with error checking.

    Bottom: pose (..., 3) = p_x, p_y, phi; actuators (..., 3) = d_1, d_2, d_3.
    Top: pose (..., 3) = q_z, psi_x, psi_y; actuators (..., 3) = theta_11..theta_31.
    Legs are numbered 1..3 in a module's own failures.
    """

    def __init__(self, kin: ModuleType, which: str) -> None:
        self._kin, self._which = kin, which

    def ik(self, pose: ArrayLike, check: bool = True) -> Any:
        """This module's actuators (..., 3) of ``pose`` (..., 3).

        Raises KinematicsError on the first failing row; ``check=False`` returns a
        :class:`Result` with a status per row instead.
        """
        r = getattr(self._kin, f"{self._which}_ik")(pose)
        return _raise_on_failure(f"{self._which} IK", r) if check else r

    def fk(
        self, actuators: ArrayLike, previous: ArrayLike | None = None, check: bool = True
    ) -> Any:
        """This module's pose (..., 3) of ``actuators`` (..., 3): the working mode
        (docs/conventions.md), or the solution nearest ``previous`` (..., 3).

        Raises KinematicsError; ``check=False`` returns a :class:`Result`.
        """
        r = getattr(self._kin, f"{self._which}_fk")(actuators, previous)
        return _raise_on_failure(f"{self._which} FK", r) if check else r

    def fk_all(self, actuators: ArrayLike, details: bool = False) -> Any:
        """(poses (..., m, 3), valid (..., m), status) of every real assembly mode.

        Bottom: actuators d, poses (p_x, p_y, phi). Top: actuators theta_i1, poses
        (q_z, psi_x, psi_y) with psi_z on its principal branch. details=True (top only)
        returns the generated module's TopModes instead: also the six pose values, the
        passive angles, docs/conventions.md's working-mode test, and each mode's residual and
        first-order error after the final polish.
        """
        if self._which == "bottom":
            if details:
                raise ValueError("fk_all(details=True): only the top module has details")
            return self._kin.bottom_fk_all(actuators)
        modes = self._kin.top_fk_modes(actuators)
        return modes if details else (modes.poses, modes.valid, modes.status)


class Robot:
    """The 6-DoF robot of one geometry.

    pose (..., 6) = p_x, p_y, phi, q_z, psi_x, psi_y (mm, rad);
    q (..., 6) = d_1, d_2, d_3, theta_11, theta_21, theta_31 (mm, rad).
    """

    geometry: Geometry  #: the loaded geometry file
    kin: ModuleType  #: the generated NumPy module itself
    bottom: Module  #: the bottom module's solvers
    top: Module  #: the top module's solvers

    def __init__(self, geometry: Geometry, kinematics: ModuleType | None = None) -> None:
        """The robot of ``geometry``; ``kinematics``: its generated NumPy module
        (default: imported, or rendered once and cached, by :func:`load_numpy_module`)."""
        self.geometry = geometry
        self.kin = kinematics if kinematics is not None else load_numpy_module(geometry)
        self.bottom = Module(self.kin, "bottom")
        self.top = Module(self.kin, "top")

    @classmethod
    def default(cls) -> Robot:
        """The paper's robot (Table I, ``kinegen/data/paper_table1.toml``), from the
        committed generated module (no derivation)."""
        return cls(default_geometry())

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Robot:
        """The robot of a geometry TOML file (docs/geometry.md).

        The first call for a new geometry renders its NumPy module (6-10 s) into
        ``~/.cache/kinegen`` (``$KINEGEN_CACHE``); later calls import it. Raises
        GeometryError naming the file, the key and the problem.
        """
        return cls(load_geometry(path))

    @property
    def home(self) -> NDArray[np.float64]:
        """The home pose (6,) of the geometry file: the working mode is the assembly
        mode there (a copy: changing it changes nothing)."""
        return self.kin.HOME_POSE.copy()

    def ik(self, pose: ArrayLike, check: bool = True) -> Any:
        """Actuators q (..., 6) = d_1, d_2, d_3, theta_11, theta_21, theta_31 (mm, rad)
        of poses (..., 6) = p_x, p_y, phi, q_z, psi_x, psi_y (mm, rad).

        Raises KinematicsError naming the first failing row, the leg and the limit;
        ``check=False`` returns a :class:`Result` with a status per row instead.
        """
        r = self.kin.ik(pose)
        return _raise_on_failure("IK", r) if check else r

    def fk(self, q: ArrayLike, previous: ArrayLike | None = None, check: bool = True) -> Any:
        """Poses (..., 6) of actuators q (..., 6): the working mode (docs/conventions.md),
        or with ``previous`` (..., 6) the solution nearest it (tracking a trajectory).

        Raises KinematicsError; ``check=False`` returns a :class:`Result`.
        """
        r = self.kin.fk(q, previous)
        return _raise_on_failure("FK", r) if check else r

    # No status for these: NaN/Inf input, or an angle beyond POSE_ANGLE_MAX (64 rad, the
    # C backend's BAD_INPUT), raises kinegen.arrays.ArrayInputError, unless
    # nan_rows=True (a batch's failed rows then come out as NaN rows).
    def parasitic(self, pose: ArrayLike, nan_rows: bool = False) -> NDArray[np.float64]:
        """(q_x, q_y, psi_z) following from the pose."""
        return self.kin.parasitic(pose, nan_rows)

    def transform(self, pose: ArrayLike, nan_rows: bool = False) -> NDArray[np.float64]:
        """T_sc (..., 4, 4)."""
        return self.kin.transform(pose, nan_rows)

    def needle_tip(self, pose: ArrayLike, nan_rows: bool = False) -> NDArray[np.float64]:
        """Needle tip in {s} (..., 3)."""
        return self.kin.needle_tip(pose, nan_rows)

    def jacobian(
        self, q: ArrayLike, pose: ArrayLike, nan_rows: bool = False
    ) -> tuple[Any, Any, Any]:
        """(J_pose, J_twist, dets): see the generated module's ``jacobian``."""
        return self.kin.jacobian(q, pose, nan_rows)

    def conditioning(self, q: ArrayLike, pose: ArrayLike) -> NDArray[np.float64]:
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
