"""Names and units of the robot's coordinates and the command line's exit statuses.

One definition for every module that prints, parses or plots them (the CLI, simulate,
drawing, planning, calibration), so a renamed column cannot drift between them.
"""

POSE_NAMES = ("p_x", "p_y", "phi", "q_z", "psi_x", "psi_y")  # the six controlled DoF
ACTUATOR_NAMES = ("d_1", "d_2", "d_3", "theta_11", "theta_21", "theta_31")
PARASITIC_NAMES = ("q_x", "q_y", "psi_z")  # the top module's dependent coordinates
POSE_UNITS = ("mm", "mm", "rad", "mm", "rad", "rad")
ACTUATOR_UNITS = ("mm", "mm", "mm", "rad", "rad", "rad")

# Exit statuses of ``kinegen`` (docs/tutorial.md lists them).
EXIT_OK = 0
EXIT_KINEMATICS = 1
EXIT_GEOMETRY = 2
EXIT_CHECK_FAILED = 3
EXIT_OUTPUT = 4
EXIT_USAGE = 64  # sysexits.h EX_USAGE: argparse's own 2 would collide with EXIT_GEOMETRY
EXIT_INTERRUPTED = 130
