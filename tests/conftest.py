import os
from pathlib import Path

import numpy as np
import pytest

from kinegen import render
from kinegen.geometry import load_geometry
from kinegen.robot import Robot, load_numpy_module

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session")
def robot():
    return Robot.default()


@pytest.fixture(scope="session")
def descriptions():
    """Each example geometry's Description, derived once per session (the per-leg one
    takes about 25 s): {example file stem: (Geometry, Description)}. Tests render their
    backends from it instead of deriving the same geometry again."""
    from kinegen.derivation.description import describe

    cache = {}

    def get(stem):
        if stem not in cache:
            g = load_geometry(EXAMPLES / f"{stem}.toml")
            cache[stem] = (g, describe(g))
        return cache[stem]

    return get


@pytest.fixture(scope="session")
def default_description():
    """The default geometry's Description, derived once per session (the committed
    generated/ is compared with a full render in test_generated)."""
    from kinegen.derivation.description import describe
    from kinegen.geometry import default_geometry

    return describe(default_geometry())


def _example_robot(descriptions, stem, out):
    g, desc = descriptions(stem)
    render.generate(g, out, backends=["python"], describe=lambda _: desc)
    return Robot(g, load_numpy_module(g, out))


@pytest.fixture(scope="session")
def asym_robot(tmp_path_factory, descriptions):
    """The second geometry (b_2 != b_3, other lengths, tilted rails), regenerated here."""
    return _example_robot(descriptions, "asymmetric", tmp_path_factory.mktemp("asym"))


@pytest.fixture(scope="session")
def per_leg_robot(tmp_path_factory, descriptions):
    """A built robot's geometry: every top leg its own radii, links, angles and encoder
    zero, slider zeros, no tilt limit (examples/per_leg.toml), regenerated here."""
    return _example_robot(descriptions, "per_leg", tmp_path_factory.mktemp("per_leg"))


@pytest.fixture(params=["default", "asymmetric", "per_leg"])
def any_robot(request, robot, asym_robot, per_leg_robot):
    return {"default": robot, "asymmetric": asym_robot, "per_leg": per_leg_robot}[request.param]


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# CI installs every toolchain the tests use (.ci/install-toolchains.sh): there a skipped
# test means a missing install step, so with CI=true every skip is reported as a failure.
_CI = os.environ.get("CI") == "true"


def _fail_skip(report):
    if _CI and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[-1] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"CI=true: a skipped test fails here (toolchain missing?): {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _fail_skip(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_skip(outcome.get_result())
