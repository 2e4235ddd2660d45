"""Building the generated C: no warning under gcc and clang (C99, -Wall -Wextra
-Wpedantic -Werror -Wshadow -Wconversion, -Wdouble-promotion in float), the header
from C++ (extern "C"), the rendered Makefile's library and example, and the Cortex-M4F
cross build: float only (no double helper or libm double call in the object), no
dynamic stack, sizes and worst stack printed."""

import shutil
import subprocess

import pytest

from kinegen import cbuild, paths

FOLDER = paths.GENERATED / "paper_table1" / "c"
COMPILERS = [cc for cc in ("gcc", "clang") if shutil.which(cc)]


def _run(cmd, **kw):
    res = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res


@pytest.mark.skipif(not COMPILERS, reason="no gcc or clang")
@pytest.mark.parametrize("cc", COMPILERS)
@pytest.mark.parametrize("real", ["double", "float"])
def test_no_warnings(tmp_path, cc, real):
    flags = list(cbuild.WARN) + ["-O2", "-c"]
    if real == "float":
        flags += ["-DKG_USE_FLOAT", "-Wdouble-promotion"]
    if cc == "clang":
        flags += ["-Weverything", "-Wno-padded", "-Wno-unknown-warning-option"]
        flags += [
            "-Wno-declaration-after-statement",
            "-Wno-float-equal",
            "-Wno-unsafe-buffer-usage",
            "-Wno-unused-macros",
        ]
    src = FOLDER / "paper_table1_kinematics.c"
    res = _run([cc, *flags, str(src), "-o", str(tmp_path / "k.o")])
    assert res.stderr == ""


@pytest.mark.skipif(shutil.which("g++") is None, reason="no g++")
def test_header_from_cpp(tmp_path):
    """extern "C": a C++ translation unit links against the C object."""
    cpp = tmp_path / "use.cpp"
    cpp.write_text(
        '#include "paper_table1_kinematics.h"\n'
        "int main() { kg_real pose[6] = {0, 0, 0, 250, 0, 0}; kg_real q[6];\n"
        "  paper_table1_fail f; return paper_table1_ik(pose, q, &f); }\n"
    )
    _run(
        [
            "gcc",
            "-std=c99",
            "-O1",
            "-c",
            str(FOLDER / "paper_table1_kinematics.c"),
            "-o",
            str(tmp_path / "k.o"),
        ]
    )
    _run(
        [
            "g++",
            "-Wall",
            "-Wextra",
            "-Werror",
            f"-I{FOLDER}",
            str(cpp),
            str(tmp_path / "k.o"),
            "-lm",
            "-o",
            str(tmp_path / "use"),
        ]
    )
    assert subprocess.run([str(tmp_path / "use")]).returncode == 0


@pytest.mark.skipif(shutil.which("make") is None or not COMPILERS, reason="no make or cc")
@pytest.mark.parametrize("real", ["double", "float"])
def test_makefile_library_and_example(tmp_path, real):
    work = tmp_path / "c"
    shutil.copytree(FOLDER, work)
    _run(["make", f"REAL={real}", f"CC={COMPILERS[0]}"], cwd=work)
    assert (work / "build" / real / "libpaper_table1_kinematics.a").is_file()
    res = subprocess.run(
        [str(work / "build" / real / "paper_table1_example")], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert "IK of q_z + 1000: UNREACHABLE, leg 4" in res.stdout
    # The example's FK gives back its pose (printed with 6 decimals).
    lines = [ln.split()[-6:] for ln in res.stdout.splitlines() if ln.startswith(("pose", "FK"))]
    for pose, back in zip(lines[0::2], lines[1::2], strict=True):
        assert max(abs(float(a) - float(b)) for a, b in zip(pose, back, strict=True)) < 1e-3


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="no arm-none-eabi-gcc")
def test_cortex_m4_float(tmp_path):
    report = cbuild.cortex_m4_report(FOLDER, tmp_path)
    undefined = set(report["undefined"])
    # Single precision only: no soft-double helpers, no double libm entry points.
    assert not [u for u in undefined if u.startswith("__aeabi_d") or u.startswith("__aeabi_f2d")]
    assert not undefined & {"sin", "cos", "sqrt", "acos", "atan", "atan2", "fmod", "fabs"}
    su = (tmp_path / "paper_table1_kinematics.su").read_text()
    assert "dynamic" not in su, su  # every frame has a static size
    funcs = report["functions"]
    public = {f: v for f, v in funcs.items() if f.startswith("paper_table1_") and "_k_" not in f}
    print(f"\nCortex-M4F -Os float: .text total {report['text_total']} bytes")
    print(f"{'function':42s} {'.text':>6s} {'+callees':>8s} {'frame':>6s} {'worst stack':>11s}")
    for f, (text, frame, worst, code) in sorted(public.items()):
        print(f"{f:42s} {text:6d} {code:8d} {frame:6d} {worst:11d}")
    assert report["text_total"] < 64 * 1024
    assert max(v[2] for v in funcs.values()) < 4096


@pytest.mark.skipif(
    shutil.which("valgrind") is None or shutil.which("make") is None or not COMPILERS,
    reason="no valgrind, make or cc",
)
def test_example_under_valgrind(tmp_path):
    """memcheck on the example (IK, FK, tip, a failure): no invalid access, no leak."""
    work = tmp_path / "c"
    shutil.copytree(FOLDER, work)
    _run(["make", "example", f"CC={COMPILERS[0]}", "OPT=-O1 -g"], cwd=work)
    exe = work / "build" / "double" / "paper_table1_example"
    cmd = ["valgrind", "--error-exitcode=3", "--leak-check=full", "-q", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "UNREACHABLE, leg 4" in res.stdout
