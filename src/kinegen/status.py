"""Status codes shared by every backend (rendered into the C enum and the Python module).

One table so that C, NumPy and CasADi callers read the same numbers; ``LIMITS`` names
what a JOINT_LIMIT or UNREACHABLE status refers to.
"""

STATUS = [
    ("OK", "success"),
    (
        "BAD_INPUT",
        "an input is NaN or Inf (or, in the IK and the pose maps, an angle beyond 64 rad)",
    ),
    ("UNREACHABLE", "a leg cannot close its loop (the pose or actuator set is out of reach)"),
    ("JOINT_LIMIT", "a stroke, active-angle, S-joint cone or tilt limit is exceeded"),
    ("SINGULAR", "a Jacobian is singular (or an elimination degenerates)"),
    ("NO_CONVERGENCE", "Newton's method did not converge within its iteration bound"),
    ("WRONG_MODE", "no solution in the working mode (or Newton left it)"),
    ("AMBIGUOUS", "more than one solution satisfies the working-mode rules"),
]

LIMITS = [
    ("NONE", "nothing"),
    ("STROKE", "slider stroke d_i"),
    ("ACTIVE_ANGLE", "active angle theta_i1"),
    ("CONE", "S-joint cone"),
    ("TILT", "platform tilt"),
    ("RAIL_REACH", "rod cannot reach its rail"),
    ("LEG_REACH", "top leg cannot reach its spherical joint"),
]

CODE = {name: i for i, (name, _) in enumerate(STATUS)}
LIMIT = {name: i for i, (name, _) in enumerate(LIMITS)}


def describe_status(status: int, leg: int = 0, limit: int = 0) -> str:
    """A sentence for a status: 'JOINT_LIMIT: leg 2: slider stroke d_i'."""
    name, text = STATUS[status]
    parts = [name]
    if leg:
        parts.append(f"leg {leg}")
    parts.append(LIMITS[limit][1] if limit else text)
    return ": ".join(parts)
