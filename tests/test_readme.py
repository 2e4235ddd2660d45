"""The README's Python example runs as written (its own asserts check IK -> FK)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_readme_has_a_python_example():
    assert _blocks(), "README.md lost its ```python block"


@pytest.mark.parametrize("i", range(len(_blocks())))
def test_readme_python_block_runs(i, monkeypatch, tmp_path, capsys):
    monkeypatch.chdir(ROOT)  # it names examples/asymmetric.toml relative to the root
    monkeypatch.setenv("KINEGEN_CACHE", str(tmp_path))
    exec(compile(_blocks()[i], f"README.md block {i + 1}", "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out
    assert "JOINT_LIMIT: platform tilt" in out and "(5, 6)" in out
