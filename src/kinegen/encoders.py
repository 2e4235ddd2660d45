"""What a real controller reads: the actuators through their encoders.

An encoder turns the true actuator position into an integer count; the controller
multiplies the count back by the resolution. The model here (defaults, see
docs/simulation.md):

- sliders d_1..d_3: linear encoders, 1 um per count (``linear_mm_per_count``);
- active joints theta_11..theta_31: rotary encoders, 2^17 counts per revolution
  (17-bit absolute, common on servo motors; ``rotary_counts_per_rev``);
- optional Gaussian noise of ``noise_counts`` counts (standard deviation) added
  before rounding, from a seeded generator so that runs repeat.

The count is zero at the actuator's zero, i.e. the encoders are ideally calibrated;
calibration and backlash errors are a separate problem and not modelled.
"""

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EncoderModel:
    linear_mm_per_count: float = 1e-3
    rotary_counts_per_rev: int = 2**17
    noise_counts: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if not self.linear_mm_per_count > 0.0:
            raise ValueError(
                f"linear encoder resolution must be > 0 mm, got {self.linear_mm_per_count}"
            )
        if not self.rotary_counts_per_rev >= 1:
            raise ValueError(
                "rotary encoder counts per revolution must be >= 1, "
                f"got {self.rotary_counts_per_rev}"
            )
        if not self.noise_counts >= 0.0:
            raise ValueError(f"encoder noise must be >= 0 counts, got {self.noise_counts}")

    @property
    def resolution(self):
        """(6,) actuator units per count: mm for d_1..d_3, rad for theta_11..theta_31."""
        rotary = 2.0 * math.pi / self.rotary_counts_per_rev
        return np.array([self.linear_mm_per_count] * 3 + [rotary] * 3)

    def counts(self, q, rng=None):
        """Integer counts (..., 6) of true actuator positions q (..., 6)."""
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != 6 or not np.isfinite(q).all():
            raise ValueError("encoder input must be finite actuator sets (..., 6)")
        raw = q / self.resolution
        if self.noise_counts > 0.0:
            rng = np.random.default_rng(self.seed) if rng is None else rng
            raw = raw + rng.normal(0.0, self.noise_counts, q.shape)
        return np.rint(raw).astype(np.int64)

    def read(self, q, rng=None):
        """The actuator positions (..., 6) the controller sees: counts times resolution."""
        return self.counts(q, rng) * self.resolution

    def describe(self):
        res = self.resolution
        noise = f", noise {self.noise_counts:g} counts (1 sigma, seed {self.seed})"
        return (
            f"linear {res[0] * 1e3:g} um/count, rotary 2^{math.log2(self.rotary_counts_per_rev):g} "
            f"counts/rev ({math.degrees(res[3]) * 3600:.2f} arcsec/count)"
            + (noise if self.noise_counts > 0 else ", no noise")
        )


def pose_per_count(j_pose, resolution):
    """Worst-case pose change (..., 6) when every encoder is off by one count.

    |d pose_i| <= sum_j |J_ij| res_j: the triangle inequality on pose_dot = J q_dot,
    reached when each count error has the sign of J_ij. Quantization by rounding is
    half a count, so half of this bounds the pose error of a noise-free reading.
    """
    return np.abs(j_pose) @ resolution


def tip_per_count(j_twist, resolution):
    """Worst-case needle-tip displacement (mm) when every encoder is off by one count.

    J_twist rows 3..5 are the tip velocity; sum_j ||column j|| res_j bounds ||d tip||.
    """
    return (np.linalg.norm(j_twist[..., 3:, :], axis=-2) * resolution).sum(-1)


# A box around the default workspace (mm, rad); samples outside the real workspace
# are dropped by the IK, so the box only needs to contain it.
SAMPLE_BOX = np.array(
    [
        [-120.0, 100.0],  # p_x
        [-250.0, 450.0],  # p_y
        [math.radians(-45.0), math.radians(90.0)],  # phi
        [100.0, 390.0],  # q_z
        [math.radians(-30.0), math.radians(30.0)],  # psi_x
        [math.radians(-30.0), math.radians(30.0)],  # psi_y
    ]
)
POSE_UNITS = (
    ("p_x", "mm"),
    ("p_y", "mm"),
    ("phi", "deg"),
    ("q_z", "mm"),
    ("psi_x", "deg"),
    ("psi_y", "deg"),
)


def workspace_sensitivity(robot, encoder, n=20000, seed=1):
    """Pose and tip change per encoder count (worst case) over the reachable workspace.

    Poses are drawn uniformly from SAMPLE_BOX with a seeded generator; those the IK
    rejects (any limit, or outside the working mode) are dropped. Returns
    {name: {"home", "median", "p99", "max"}} in mm or deg per count, "tip" in mm per
    count, and "samples", the number of reachable poses used. The max comes from poses
    near the workspace's singular edges (see kinegen.workspace); p99 is the robust figure.
    """
    rng = np.random.default_rng(seed)
    lo, hi = SAMPLE_BOX[:, 0], SAMPLE_BOX[:, 1]
    poses = lo + (hi - lo) * rng.random((n, 6))
    r = robot.ik(poses, check=False)
    ok = r.status == 0
    poses = np.vstack([robot.home, poses[ok]])
    q = np.vstack([robot.ik(robot.home), r.value[ok]])
    j_pose, j_twist, _ = robot.jacobian(q, poses)
    per = pose_per_count(j_pose, encoder.resolution)
    tip = tip_per_count(j_twist, encoder.resolution)
    out = {"samples": int(ok.sum())}
    for k, (name, unit) in enumerate(POSE_UNITS):
        col = np.degrees(per[:, k]) if unit == "deg" else per[:, k]
        out[name] = _stats(col)
    out["tip"] = _stats(tip)
    return out


def _stats(col):
    """home (row 0), then median, 99th percentile and max over the samples."""
    rest = col[1:]
    return {
        "home": float(col[0]),
        "median": float(np.median(rest)),
        "p99": float(np.percentile(rest, 99)),
        "max": float(rest.max()),
    }
