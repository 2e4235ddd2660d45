from pathlib import Path

import numpy as np
import pytest

from kinegen.geometry import load_geometry
from kinegen.robot import Robot, load_numpy_module

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session")
def robot():
    return Robot.default()


@pytest.fixture(scope="session")
def asym_robot(tmp_path_factory):
    """The second geometry (b_2 != b_3, other lengths, tilted rails), regenerated here."""
    g = load_geometry(EXAMPLES / "asymmetric.toml")
    return Robot(g, load_numpy_module(g, tmp_path_factory.mktemp("asym")))


@pytest.fixture(params=["default", "asymmetric"])
def any_robot(request, robot, asym_robot):
    return robot if request.param == "default" else asym_robot


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
