"""``kinegen generate``'s output folder (issue 9 item 6): where it writes, what it refuses
to replace, that it is never left partial, never written through a symlink, and that
the manifest's per-file sha256 (not its word) decides "up to date".

Each case compares the folder with an independent record of it (bytes read before the
call, a file planted outside), not with what generate reports about itself.
"""

import json
from pathlib import Path

import pytest

from kinegen import paths, render
from kinegen.geometry import _from_bytes, default_geometry, load_geometry

DEFAULT = default_geometry()


@pytest.fixture(scope="module")
def desc(default_description):
    return default_description  # derived once a session; the cases below only render


def _gen(desc, out, geometry=DEFAULT, **kw):
    kw.setdefault("backends", ["python"])
    return render.generate(geometry, out, describe=lambda g: desc, **kw)


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _twin(tmp_path, name="twin.toml"):
    """Another geometry file with the default's name (same content but a comment)."""
    path = tmp_path / name
    path.write_bytes(b"# another robot named paper_table1\n" + _default_bytes())
    return load_geometry(path)


def _default_bytes():
    from importlib import resources

    return resources.files("kinegen").joinpath("data/paper_table1.toml").read_bytes()


def test_default_output_is_the_working_directory(tmp_path, monkeypatch, desc):
    monkeypatch.chdir(tmp_path)
    report = _gen(desc, None)
    assert Path(report["folder"]) == tmp_path / "generated" / "paper_table1"
    assert (tmp_path / "generated/paper_table1/python/paper_table1_kinematics.py").is_file()


def test_refuses_another_geometrys_output_without_force(tmp_path, desc):
    _gen(desc, tmp_path)
    before = _tree(tmp_path / "paper_table1")
    twin = _twin(tmp_path)
    assert twin.name == DEFAULT.name and twin.sha256 != DEFAULT.sha256
    with pytest.raises(render.OutputError, match="another geometry named 'paper_table1'"):
        _gen(desc, tmp_path, twin)
    assert _tree(tmp_path / "paper_table1") == before
    _gen(desc, tmp_path, twin, force=True)
    manifest = json.loads((tmp_path / "paper_table1" / render.MANIFEST).read_text())
    assert manifest["geometry_sha256"] == twin.sha256


def test_the_same_file_edited_is_replaced_without_force(tmp_path, desc):
    path = tmp_path / "mine.toml"
    path.write_bytes(_default_bytes())
    _gen(desc, tmp_path / "out", load_geometry(path))
    path.write_bytes(b"# edited\n" + _default_bytes())
    edited = load_geometry(path)
    report = _gen(desc, tmp_path / "out", edited)
    assert not report["skipped"]
    manifest = json.loads((tmp_path / "out/paper_table1" / render.MANIFEST).read_text())
    assert manifest["geometry_sha256"] == edited.sha256


def test_a_folder_that_is_not_kinegens_is_refused(tmp_path, desc):
    (tmp_path / "paper_table1").mkdir()
    (tmp_path / "paper_table1" / "notes.txt").write_text("mine")
    with pytest.raises(render.OutputError, match="without MANIFEST.json"):
        _gen(desc, tmp_path)
    assert (tmp_path / "paper_table1" / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("where", ["derive", "render", "write"])
def test_a_crash_halfway_leaves_the_old_folder_whole(tmp_path, desc, monkeypatch, where):
    _gen(desc, tmp_path, backends=["python", "c"])
    before = _tree(tmp_path / "paper_table1")

    def boom(*a, **k):
        raise KeyboardInterrupt("crash")

    if where == "derive":
        kw = {"describe": boom}
    elif where == "render":
        real = render.render_backend
        monkeypatch.setattr(
            render,
            "render_backend",
            lambda d, b, *rest: boom() if b == "c" else real(d, b, *rest),
        )
        kw = {}
    else:  # die after writing some files
        real_write = render._write_tree

        def half(root, files):
            real_write(root, dict(list(files.items())[:2]))
            boom()

        monkeypatch.setattr(render, "_write_tree", half)
        kw = {}
    with pytest.raises(KeyboardInterrupt):
        if "describe" in kw:
            render.generate(DEFAULT, tmp_path, backends=["python", "c"], force=True, **kw)
        else:
            _gen(desc, tmp_path, backends=["python", "c"], force=True)
    assert _tree(tmp_path / "paper_table1") == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper_table1"]  # no temp left


def test_a_crash_on_first_generation_leaves_no_folder(tmp_path, desc, monkeypatch):
    monkeypatch.setattr(render, "_write_tree", lambda root, files: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        _gen(desc, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_never_writes_through_a_symlinked_folder(tmp_path, desc):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "paper_table1").symlink_to(elsewhere)
    with pytest.raises(render.OutputError, match="is a symlink"):
        _gen(desc, tmp_path / "out")
    assert list(elsewhere.iterdir()) == []


def test_never_writes_through_a_symlinked_file(tmp_path, desc):
    _gen(desc, tmp_path / "out")
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    target = tmp_path / "out/paper_table1/python/paper_table1_kinematics.py"
    target.unlink()
    target.symlink_to(victim)
    report = _gen(desc, tmp_path / "out")
    assert not report["skipped"] and "symlink" in report["reason"]
    assert victim.read_text() == "precious"
    assert not target.is_symlink() and target.read_text().startswith("#")


@pytest.mark.parametrize("damage", ["delete", "edit"])
def test_up_to_date_means_the_files_match_the_manifest(tmp_path, desc, damage):
    _gen(desc, tmp_path)
    before = _tree(tmp_path / "paper_table1")
    f = tmp_path / "paper_table1/python/paper_table1_kinematics.py"
    assert _gen(desc, tmp_path)["skipped"]
    f.unlink() if damage == "delete" else f.write_text(f.read_text() + "x = 1\n")
    report = _gen(desc, tmp_path)
    assert (
        not report["skipped"]
        and ("missing" if damage == "delete" else "edited") in (report["reason"])
    )
    assert _tree(tmp_path / "paper_table1") == before


def test_a_hostile_manifest_path_is_not_followed(tmp_path, desc):
    _gen(desc, tmp_path / "out", backends=["python", "c"])
    folder = tmp_path / "out/paper_table1"
    manifest = json.loads((folder / render.MANIFEST).read_text())
    evil = "c/../../../evil.txt"
    (tmp_path / "evil.txt").write_text("outside")
    manifest["files"].append(evil)
    manifest["sha256"][evil] = render._sha256(tmp_path / "evil.txt")
    (folder / render.MANIFEST).write_text(json.dumps(manifest))
    report = _gen(desc, tmp_path / "out", backends=["python"])
    assert not report["skipped"]
    assert evil not in report["files"]
    assert (tmp_path / "evil.txt").read_text() == "outside"


def test_only_the_asked_backend_is_rendered_and_the_others_are_kept(tmp_path, desc):
    _gen(desc, tmp_path, backends=["python", "c"])
    before = _tree(tmp_path / "paper_table1")
    (tmp_path / "paper_table1/c/paper_table1_kinematics.c").write_text("edited")
    report = _gen(desc, tmp_path, backends=["c"])
    assert not report["skipped"]
    assert _tree(tmp_path / "paper_table1") == before


def test_a_garbage_manifest_is_named(tmp_path, desc):
    (tmp_path / "paper_table1").mkdir()
    (tmp_path / "paper_table1" / render.MANIFEST).write_text("{not json")
    with pytest.raises(render.OutputError, match="MANIFEST.json: not a readable kinegen"):
        _gen(desc, tmp_path)


def test_twin_from_bytes_is_another_geometry():
    # the fixture above relies on a comment changing the hash and nothing else
    g = _from_bytes(b"# c\n" + _default_bytes(), "x.toml")
    assert g.name == DEFAULT.name and g.sha256 != DEFAULT.sha256


def test_python_banners_name_the_inputs_hash():
    """The NumPy and CasADi modules' banners carry the inputs hash their MANIFEST records
    (and that the sources give now: the committed output is current)."""
    folder = paths.GENERATED / "paper_table1"
    digest = json.loads((folder / render.MANIFEST).read_text())["inputs_sha256"]
    assert digest == render.inputs_hash(default_geometry())
    for rel in ("python/paper_table1_kinematics.py", "casadi/paper_table1_casadi.py"):
        banner = (folder / rel).read_text().splitlines()[:4]
        assert f"# Inputs: sha256 {digest} " in "\n".join(banner) + " ", rel


def test_c_banners_name_the_inputs_hash():
    """Every generated C file's banner (source, header, example, build files, target
    harness) carries the same inputs hash as its MANIFEST."""
    folder = paths.GENERATED / "paper_table1"
    manifest = json.loads((folder / render.MANIFEST).read_text())
    c_files = [rel for rel in manifest["files"] if rel.startswith("c/")]
    assert len(c_files) == 8
    for rel in c_files:
        banner = "\n".join((folder / rel).read_text().splitlines()[:6])
        assert f"Inputs: sha256 {manifest['inputs_sha256']} " in banner, rel
