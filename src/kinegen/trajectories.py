"""Commanded trajectories for the paper's simulation experiments (Figs. 6 and 7).

The paper shows its trajectories only as pictures, so these are designed here (see
docs/simulation.md): straight lines in pose space with quintic time scaling
(Lynch & Park, Modern Robotics, Sec. 9.2.2), sampled at a fixed rate (1 kHz by
default), all inside the default geometry's workspace. A quintic starts and ends
at rest with zero acceleration, so the actuators see no velocity or acceleration
jumps at the segment joins.

Poses are (..., 6) = p_x, p_y, phi, q_z, psi_x, psi_y in mm and rad.
"""

from dataclasses import dataclass, field

import numpy as np

RATE = 1000.0  # Hz: a typical servo rate, and the rate the branch-tracking test uses

# The designed experiments (mm, rad). Fig. 6: the bottom module leaves home for a
# target 40 mm across the rails, 150 mm along them, turned by 20 deg; the top stays at
# its home pose. Fig. 7: with the bottom at that target, the top lowers to q_z = 230
# and tilts the needle by (12, -8) deg; then the needle is inserted 40 mm along its
# own axis at fixed orientation.
BOTTOM_TARGET = (40.0, 150.0, np.radians(20.0))
TOP_TARGET = (230.0, np.radians(12.0), np.radians(-8.0))
INSERTION_DEPTH = 40.0  # mm along +z_c, the needle's axis
DURATIONS = {"bottom": 4.0, "top": 3.0, "insertion": 2.0}  # s


@dataclass
class Trajectory:
    """A sampled trajectory: times t (N,), poses (N, 6), and a phase label per sample."""

    name: str
    t: np.ndarray
    pose: np.ndarray
    phase: np.ndarray = field(default=None)
    doc: str = ""

    def __len__(self):
        return len(self.t)


def quintic(tau):
    """Quintic time scaling s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau in [0, 1].

    Modern Robotics Eq. 9.16: s(0) = 0, s(1) = 1, and zero velocity and acceleration
    at both ends.
    """
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def segment(start, goal, duration, rate=RATE):
    """Straight line start -> goal in pose space, quintic in time: (t (N,), pose (N, 6)).

    N = round(duration * rate) + 1 samples, both ends included.
    """
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    if not duration > 0.0:
        raise ValueError(f"segment duration must be positive, got {duration}")
    n = int(round(duration * rate)) + 1
    t = np.linspace(0.0, duration, n)
    s = quintic(t / duration)[:, None]
    return t, start + s * (goal - start)


def concatenate(name, parts, doc=""):
    """Join (label, t, pose) segments end to end, dropping each repeated join sample."""
    ts, poses, phases, offset = [], [], [], 0.0
    for k, (label, t, pose) in enumerate(parts):
        keep = slice(1, None) if k else slice(None)
        ts.append(t[keep] + offset)
        poses.append(pose[keep])
        phases.append(np.full(len(t[keep]), label))
        offset += t[-1]
    return Trajectory(name, np.concatenate(ts), np.concatenate(poses), np.concatenate(phases), doc)


def insertion_goal(robot, pose, depth):
    """The pose that moves the needle tip ``depth`` mm along its own axis (+z_c).

    Orientation stays fixed, so phi, psi_x, psi_y and with them the parasitic q_x, q_y,
    psi_z do not change; the platform origin must move by depth * z_c in {s}. Its
    z part is q_z, its x-y part is the bottom module's p: a tilted needle can only
    go straight along its axis if the bottom moves too (by depth * sin(tilt)).
    """
    pose = np.asarray(pose, dtype=float)
    axis = robot.transform(pose)[:3, 2]  # z_c in {s}
    goal = pose.copy()
    goal[:2] += depth * axis[:2]
    goal[3] += depth * axis[2]
    return goal


def bottom_experiment(robot, rate=RATE, target=BOTTOM_TARGET, duration=None):
    """Fig. 6: the bottom module moves home -> target; the top stays at its home pose."""
    home = robot.home
    goal = home.copy()
    goal[:3] = target
    t, pose = segment(home, goal, duration or DURATIONS["bottom"], rate)
    x, y, phi = target[0], target[1], np.degrees(target[2])
    doc = f"home -> (p_x, p_y, phi) = ({x:.0f} mm, {y:.0f} mm, {phi:.0f} deg), quintic"
    return concatenate("bottom", [("bottom", t, pose)], doc)


def top_experiment(robot, rate=RATE, bottom=BOTTOM_TARGET, target=TOP_TARGET, depth=None):
    """Fig. 7: bottom at its target; the top moves, then the needle is inserted."""
    start = robot.home
    start[:3] = bottom
    aim = start.copy()
    aim[3:] = target
    t1, p1 = segment(start, aim, DURATIONS["top"], rate)
    depth = INSERTION_DEPTH if depth is None else depth
    t2, p2 = segment(aim, insertion_goal(robot, aim, depth), DURATIONS["insertion"], rate)
    z, px, py = target[0], np.degrees(target[1]), np.degrees(target[2])
    doc = (
        f"(q_z, psi_x, psi_y) = (250 mm, 0, 0) -> ({z:.0f} mm, {px:.0f} deg, {py:.0f} deg), "
        f"then {depth:.0f} mm needle insertion along z_c; quintic segments"
    )
    return concatenate("top", [("top", t1, p1), ("insertion", t2, p2)], doc)


def paper_experiments(robot, rate=RATE):
    """The two designed experiments, in the paper's order."""
    return [bottom_experiment(robot, rate), top_experiment(robot, rate)]
