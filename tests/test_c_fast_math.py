"""The generated C refuses to compile under -ffast-math and its relatives.

Those flags let the compiler assume no NaN or Inf exists, which silently removes every
non-finite input check (BAD_INPUT would come back as OK). Compared against: the same
file compiled without them by the same compiler, which must succeed.
"""

import shutil
import subprocess

import pytest

from kinegen import paths

SOURCE = paths.GENERATED / "paper_table1" / "c" / "paper_table1_kinematics.c"
COMPILERS = [cc for cc in ("gcc", "clang", "arm-none-eabi-gcc") if shutil.which(cc)]
ARM = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-DKG_USE_FLOAT"]


def _compile(cc, flags, tmp_path):
    extra = ARM if cc.startswith("arm-") else []
    cmd = [cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", *extra, *flags]
    cmd += ["-c", str(SOURCE), "-o", str(tmp_path / "k.o")]
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.mark.skipif(not COMPILERS, reason="no C compiler found")
@pytest.mark.parametrize("cc", COMPILERS)
@pytest.mark.parametrize("flags", [["-ffast-math"], ["-Ofast"], ["-O2", "-ffinite-math-only"]])
def test_fast_math_is_refused_with_the_reason(cc, flags, tmp_path):
    done = _compile(cc, flags, tmp_path)
    assert done.returncode != 0, f"{cc} {flags} compiled"
    assert "without -ffast-math" in done.stderr, done.stderr[-500:]


@pytest.mark.skipif(not COMPILERS, reason="no C compiler found")
@pytest.mark.parametrize("cc", COMPILERS)
def test_ieee_builds_compile(cc, tmp_path):
    for flags in (["-O2"], ["-Os", "-fno-fast-math"], ["-O3", "-DKG_USE_FLOAT"]):
        done = _compile(cc, flags, tmp_path)
        assert done.returncode == 0, (cc, flags, done.stderr[-500:])
