"""generated/ is exactly what the pipeline renders: regenerate and compare byte for byte."""

from pathlib import Path

from kinegen import render
from kinegen.geometry import default_geometry

GENERATED = Path(__file__).resolve().parents[1] / "generated"


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def test_committed_default_is_what_the_pipeline_renders(tmp_path):
    g = default_geometry()
    render.generate(g, tmp_path, force=True)
    fresh, committed = _tree(tmp_path / g.name), _tree(GENERATED / g.name)
    assert sorted(fresh) == sorted(committed), "files differ: run `kinegen generate --force`"
    for name, data in fresh.items():
        assert committed[name] == data, f"{name} differs: run `kinegen generate --force`"


def test_every_generated_file_has_a_provenance_header(tmp_path):
    """Text files open with a banner; CasADi's serialized .casadi files cannot hold one,
    so MANIFEST.json (geometry hash, inputs hash, version) lists them instead."""
    import json

    g = default_geometry()
    files = render.generate(g, tmp_path, force=True)["files"]
    manifest = json.loads((tmp_path / g.name / render.MANIFEST).read_text())
    assert manifest["geometry_sha256"] == g.sha256 and sorted(manifest["files"]) == files
    for rel in files:
        if rel.endswith(".casadi"):
            continue
        head = (tmp_path / g.name / rel).read_text()[:600]
        assert "kinegen" in head and g.sha256 in head and "templates/" in head, rel


def test_regeneration_is_skipped_when_inputs_are_unchanged(tmp_path):
    g = default_geometry()
    render.generate(g, tmp_path, backends=["python"], force=True)
    again = render.generate(g, tmp_path, backends=["python"])
    assert again["skipped"]
