"""kinegen: derivation and code generation for the 3-PRR + 3-RRS surgical robot."""

__version__ = "0.1.0"


def __getattr__(name: str) -> object:
    # Robot pulls in NumPy and the generated module: import it only when asked for.
    if name in {"Robot", "KinematicsError"}:
        from . import robot

        return getattr(robot, name)
    raise AttributeError(name)
