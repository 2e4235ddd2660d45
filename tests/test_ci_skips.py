"""With CI=true a skipped test fails (tests/conftest.py): CI installs every toolchain."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

SKIPPING = """
import pytest

def test_runtime_skip():
    pytest.skip("no C compiler found")

@pytest.mark.skipif(True, reason="no make")
def test_marked_skip():
    pass
"""


def _run(tmp_path, ci):
    shutil.copy(Path(__file__).with_name("conftest.py"), tmp_path / "conftest.py")
    (tmp_path / "test_skipping.py").write_text(SKIPPING)
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = "true"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )


def test_skips_fail_under_ci(tmp_path):
    res = _run(tmp_path, ci=True)
    assert res.returncode == 1, res.stdout
    assert res.stdout.count("CI=true: a skipped test fails here") >= 2, res.stdout


def test_skips_stay_skips_elsewhere(tmp_path):
    res = _run(tmp_path, ci=False)
    assert res.returncode == 0 and "2 skipped" in res.stdout, res.stdout
