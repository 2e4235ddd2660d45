"""The generated CMakeLists.txt: a firmware or host project adds the C with
add_subdirectory and links kinegen::<name>; the program built that way gives the
NumPy backend's IK (an independent implementation of the same derivation)."""

import os
import shutil
import subprocess

import numpy as np
import pytest

from kinegen import paths

FOLDER = paths.GENERATED / "paper_table1" / "c"
POSE = [10.0, -5.0, 0.05, 260.0, 0.1, -0.05]

MAIN = r"""
#include <stdio.h>
#include "paper_table1_kinematics.h"
int main(void) {
    const kg_real pose[6] = {10.0, -5.0, 0.05, 260.0, 0.1, -0.05};
    kg_real q[6];
    paper_table1_fail fail;
    int i, s = paper_table1_ik(pose, q, &fail);
    if (s != 0) { printf("status %d leg %d\n", s, fail.leg); return 1; }
    for (i = 0; i < 6; ++i) printf("%.17g\n", (double)q[i]);
    return 0;
}
"""


def _need_cmake():
    if shutil.which("cmake") and shutil.which("cc"):
        return
    if os.environ.get("CI") == "true":
        pytest.fail("cmake or cc missing on CI (.ci/install-toolchains.sh installs them)")
    pytest.skip("cmake or a C compiler is not installed")


@pytest.mark.parametrize("real", ["double", "float"])
def test_add_subdirectory_builds_and_matches_numpy(tmp_path, robot, real):
    _need_cmake()
    app = tmp_path / "app"
    app.mkdir()
    (app / "main.c").write_text(MAIN)
    (app / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(app C)\n"
        f'add_subdirectory("{FOLDER.as_posix()}" kinematics)\n'
        "add_executable(app main.c)\n"
        "target_link_libraries(app PRIVATE kinegen::paper_table1)\n"
    )
    build = tmp_path / "build"
    flag = "ON" if real == "float" else "OFF"
    for cmd in (
        ["cmake", "-S", str(app), "-B", str(build), f"-DKG_USE_FLOAT={flag}"],
        ["cmake", "--build", str(build)],
    ):
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    assert not (build / "kinematics" / "paper_table1_example").exists()  # not top-level
    out = subprocess.run([str(build / "app")], capture_output=True, text=True, check=True)
    q = np.array([float(x) for x in out.stdout.split()])
    tol = 1e-9 if real == "double" else 2e-3  # float: ~1e-7 relative of |d| ~ 250 mm
    assert np.abs(q - robot.ik(np.array(POSE))).max() < tol
