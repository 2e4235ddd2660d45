"""Two robots' generated C in one program: no symbol of one can be a symbol of the other.

The scheme (kinegen.geometry): every identifier is ``{name}_{f}`` / ``{NAME}_{F}``; a name
is lowercase words joined by single underscores, none after the first in
RESERVED_WORDS, the first words of every f. Then ``n1_f1 == n2_f2`` is impossible for
n1 != n2. Checked here: the reserved list covers the generated files, the loader refuses
the colliding pair of issue 9 (``a``, ``a_bottom``), and a program (C++, as firmware
test benches are) links the static libraries of ``paper_table1`` and
``paper_table1_rig`` (the prefix relation of that pair) and gets each robot's own IK.
"""

import re
import shutil
import subprocess

import numpy as np
import pytest

from kinegen import cbuild, paths, render
from kinegen.geometry import RESERVED_WORDS, GeometryError, geometry_from_dict, load_geometry
from kinegen.robot import Robot, load_numpy_module

DEFAULT_C = paths.GENERATED / "paper_table1" / "c"


def _header_ids(folder, name):
    """Every prefixed identifier of the header (functions, types, macros): what two
    robots' files can collide on (static functions of the .c files cannot)."""
    text = (folder / f"{name}_kinematics.h").read_text()
    return set(re.findall(rf"\b(?:{name}|{name.upper()})_[A-Za-z0-9_]+", text))


def test_reserved_words_cover_every_generated_identifier():
    ids = _header_ids(DEFAULT_C, "paper_table1")
    used = {i[len("paper_table1_") :].split("_")[0].lower() for i in ids}
    assert used, "no prefixed identifier found"
    assert used <= RESERVED_WORDS, (
        f"add to geometry.RESERVED_WORDS: {sorted(used - RESERVED_WORDS)}"
    )


def test_loader_refuses_names_that_could_collide():
    import tomllib
    from importlib import resources

    data = tomllib.loads(resources.files("kinegen").joinpath("data/paper_table1.toml").read_text())
    for name in ["a_bottom", "a_top", "rig_ik", "x_fk", "paper_table1_ok", "a__b", "a_", "_a"]:
        data["name"] = name
        with pytest.raises(GeometryError) as err:
            geometry_from_dict(data, "<test>", "0")
        assert err.value.key == "name"


@pytest.fixture(scope="module")
def two_robots(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("symbols")
    text = (paths.REPO / "examples" / "asymmetric.toml").read_text()
    text = re.sub(r'(?m)^name = "asymmetric"', 'name = "paper_table1_rig"', text)
    assert 'name = "paper_table1_rig"' in text
    (tmp / "rig.toml").write_text(text)
    rig = load_geometry(tmp / "rig.toml")
    render.generate(rig, tmp / "gen", backends=["c", "python"])
    return tmp, DEFAULT_C, tmp / "gen" / "paper_table1_rig" / "c", rig


def _static_lib(cc, folder, name, out):
    obj = out / f"{name}.o"
    subprocess.run(
        [
            cc,
            "-std=c99",
            "-O1",
            "-Wall",
            "-Werror",
            "-c",
            str(folder / f"{name}_kinematics.c"),
            "-I",
            str(folder),
            "-o",
            str(obj),
        ],
        check=True,
    )
    lib = out / f"lib{name}.a"
    subprocess.run(["ar", "rcs", str(lib), str(obj)], check=True)
    return lib


def _defined(lib):
    out = subprocess.run(
        ["nm", "-g", "--defined-only", str(lib)], capture_output=True, text=True, check=True
    )
    return {line.split()[-1] for line in out.stdout.splitlines() if len(line.split()) == 3}


MAIN = r"""
#include <cstdio>
#include "paper_table1_kinematics.h"
#include "paper_table1_rig_kinematics.h"
int main(int argc, char **argv)
{
    double pose[6], q[6];
    paper_table1_fail fa;
    paper_table1_rig_fail fb;
    int i, sa, sb;
    for (i = 0; i < 6; ++i) pose[i] = std::atof(argv[1 + i]);
    sa = paper_table1_ik(pose, q, &fa);
    std::printf("%d", sa);
    for (i = 0; i < 6; ++i) std::printf(" %.17g", q[i]);
    for (i = 0; i < 6; ++i) q[i] = 1e300; /* a robot that skipped writing would show it */
    sb = paper_table1_rig_ik(pose, q, &fb);
    std::printf(" %d", sb);
    for (i = 0; i < 6; ++i) std::printf(" %.17g", q[i]);
    std::printf(" %d %d\n", PAPER_TABLE1_OK, PAPER_TABLE1_RIG_OK);
    return argc == 7 ? 0 : 1;
}
"""


CXX = shutil.which("g++") or shutil.which("clang++")


@pytest.mark.skipif(cbuild.find_compiler() is None or CXX is None, reason="no C and C++ compiler")
def test_two_robots_link_into_one_program(two_robots, tmp_path):
    cc, cxx = cbuild.find_compiler(), CXX
    tmp, folder_a, folder_b, rig = two_robots
    lib_a = _static_lib(cc, folder_a, "paper_table1", tmp_path)
    lib_b = _static_lib(cc, folder_b, "paper_table1_rig", tmp_path)
    common = _defined(lib_a) & _defined(lib_b)
    assert not common, f"symbols defined by both robots: {sorted(common)}"
    # Every external symbol is a header identifier, so the reserved words cover it.
    assert _defined(lib_a) <= _header_ids(folder_a, "paper_table1"), _defined(lib_a)
    assert _defined(lib_b) <= _header_ids(folder_b, "paper_table1_rig")
    (tmp_path / "main.cpp").write_text(MAIN.replace("<cstdio>", "<cstdio>\n#include <cstdlib>"))
    exe = tmp_path / "two"
    subprocess.run(
        [
            cxx,
            "-O1",
            "-Wall",
            "-Werror",
            str(tmp_path / "main.cpp"),
            "-I",
            str(folder_a),
            "-I",
            str(folder_b),
            str(lib_a),
            str(lib_b),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
    )
    kin_a = Robot.default().kin
    kin_b = load_numpy_module(rig, tmp / "gen")
    pose = np.array([5.0, -3.0, 0.02, 245.0, 0.03, -0.02])
    ra, rb = kin_a.ik(pose), kin_b.ik(pose)
    assert ra.status == 0 and rb.status == 0
    assert np.max(np.abs(ra.value - rb.value)) > 1.0  # different robots, different IK
    out = subprocess.run(
        [str(exe), *(repr(float(x)) for x in pose)], capture_output=True, text=True, check=True
    )
    v = np.array(out.stdout.split(), float)
    assert v[0] == 0 and v[7] == 0 and v[-2:].tolist() == [0, 0]
    np.testing.assert_allclose(v[1:7], ra.value, atol=1e-9)
    np.testing.assert_allclose(v[8:14], rb.value, atol=1e-9)
