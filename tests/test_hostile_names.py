"""A geometry file's name cannot inject code into any generated file (issue: code
execution from a file name).

Compared against: the same geometry rendered from a benign file name (the two trees
may differ only in the banner lines, where the name appears escaped), and the
generated files themselves run (Python imported, CasADi module executed, C compiled,
the Makefile run) with a marker file that any injected statement would create.
"""

import importlib.util
import shutil
import subprocess
from urllib.parse import unquote

import pytest

from kinegen import escape, render
from kinegen.geometry import load_geometry
from kinegen.robot import Robot

MARK = "PWNED"
# Line breaks for Python, make and C; a C comment terminator; make's continuation;
# shell substitutions; a trigraph; quotes. A file name cannot hold '/', so "*/" is
# tested on the filters directly below.
HOSTILE_FILE = (
    f'robot\nimport os; os.system("touch {MARK}_py")\n#\r\\\n'
    f"$(shell touch {MARK}_make) `touch {MARK}_sh` ??= '\"*\u2028x\f.toml"
)
HOSTILE_TEXTS = [
    HOSTILE_FILE,
    "a */ int pwned = 1; /* b",
    "line\\\ncontinued",
    "x\u2028y\u2029z\x85w\x0bv\x1cu",
    "??/\nnext",
    "$(MAKE) $$ ${X}",
]


@pytest.mark.parametrize("text", HOSTILE_TEXTS)
@pytest.mark.parametrize("language", ["c", "python", "make"])
def test_escaped_comment_text_is_one_inert_line_and_reversible(text, language):
    out = escape.comment_text(text, language, max_length=10_000)
    assert out.isprintable() and out.isascii()
    for bad in ("\n", "\r", "*/", "/*", "\\", "??", "$", "#", "`", '"', "'"):
        assert bad not in out, (language, bad, out)
    assert unquote(out) == text  # percent-encoding loses nothing


def _default_text(tmp_path, name):
    from importlib import resources

    from kinegen.geometry import _DEFAULT_RESOURCE  # the packaged default geometry

    text = resources.files("kinegen").joinpath(_DEFAULT_RESOURCE).read_text()
    return text.replace('name = "paper_table1"', f'name = "{name}"', 1)


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_text() for p in root.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def two_renders(tmp_path_factory, default_description):
    """The same geometry from a hostile and from a benign file name, one derivation."""
    tmp = tmp_path_factory.mktemp("hostile")
    text = _default_text(tmp, "paper_table1")
    hostile, benign = tmp / HOSTILE_FILE, tmp / "benign.toml"
    hostile.write_text(text)
    benign.write_text(text)
    desc = default_description
    render.generate(load_geometry(benign), tmp / "benign_out", force=True, describe=lambda g: desc)
    out = tmp / "hostile_out"
    render.generate(load_geometry(hostile), out, force=True, describe=lambda g: desc)
    return tmp, tmp / "benign_out" / "paper_table1", tmp / "hostile_out" / "paper_table1"


def test_only_banner_lines_differ_and_they_hold_the_escaped_name(two_renders):
    _, benign, hostile = two_renders
    a, b = _tree(benign), _tree(hostile)
    assert sorted(a) == sorted(b)
    label = escape.comment_text(HOSTILE_FILE, "c")
    for rel in a:
        la, lb = a[rel].splitlines(), b[rel].splitlines()
        assert len(la) == len(lb), f"{rel}: the name added or removed lines"
        diff = [(x, y) for x, y in zip(la, lb, strict=True) if x != y]
        if rel.endswith(".casadi") or rel.endswith("MANIFEST.json"):
            continue
        assert len(diff) == 1, (rel, diff)
        assert "benign.toml" in diff[0][0] and label in diff[0][1], (rel, diff)


def test_generated_files_run_without_executing_the_name(two_renders, tmp_path, monkeypatch):
    tmp, _, hostile = two_renders
    monkeypatch.chdir(tmp_path)
    for rel in ("python/paper_table1_kinematics.py", "casadi/paper_table1_casadi.py"):
        spec = importlib.util.spec_from_file_location("mod_" + rel.split("/")[0], hostile / rel)
        spec.loader.exec_module(importlib.util.module_from_spec(spec))
    if shutil.which("make") and shutil.which("cc"):
        c_dir = hostile / "c"
        done = subprocess.run(["make", "-C", str(c_dir), "lib"], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    marks = [p for root in (tmp, tmp_path) for p in root.rglob(f"{MARK}*")]
    assert not marks, marks


def test_robot_from_a_hostile_file_name_renders_and_imports_safely(tmp_path, monkeypatch):
    """The runtime path (Robot.from_file renders the NumPy module into the cache)."""
    monkeypatch.setenv("KINEGEN_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    path = tmp_path / HOSTILE_FILE
    path.write_text(_default_text(tmp_path, "hostile_robot"))
    robot = Robot.from_file(path)
    home = Robot.default().home
    assert abs(robot.fk(robot.ik(home)) - home).max() < 1e-9
    assert not list(tmp_path.rglob(f"{MARK}*"))
