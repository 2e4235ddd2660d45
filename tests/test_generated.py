"""generated/ is exactly what the pipeline renders: regenerate and compare byte for byte.

The bytes depend on SymPy (cse order, printers), CasADi (.casadi serialisation) and
Jinja2: MANIFEST.json records the versions that made the committed files, and a
failure names the one this environment differs in (constraints.txt pins them).
"""

import json
from pathlib import Path

import pytest

from kinegen import render
from kinegen.geometry import default_geometry

GENERATED = Path(__file__).resolve().parents[1] / "generated"


def _tree(root):
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _version_note(committed_manifest):
    """'' or which generator version differs from the one that made the committed files."""
    made = json.loads(committed_manifest).get("generator_versions", {})
    now = render.generator_versions()
    diffs = [
        f"{pkg} {made.get(pkg)} made the committed files, this environment has {ver}"
        for pkg, ver in now.items()
        if made.get(pkg) != ver
    ]
    if not diffs:
        return ""
    return (
        "; ".join(diffs) + ": install the pinned versions "
        "(`python3 -m pip install -c constraints.txt -e .[test]`) or, to move the pin, "
        "regenerate and update constraints.txt"
    )


@pytest.fixture(scope="module")
def rendered(tmp_path_factory, default_description):
    """Every backend of the default geometry rendered by the pipeline (derived this
    session): (geometry, output root, generate's report)."""
    g, out = default_geometry(), tmp_path_factory.mktemp("fresh")
    report = render.generate(g, out, force=True, describe=lambda _: default_description)
    return g, out, report


def test_committed_default_is_what_the_pipeline_renders(rendered):
    g, tmp_path, _ = rendered
    fresh, committed = _tree(tmp_path / g.name), _tree(GENERATED / g.name)
    note = _version_note(committed[render.MANIFEST])
    hint = note or "run `kinegen generate --force` from the repository's root"
    assert sorted(fresh) == sorted(committed), f"files differ: {hint}"
    for name, data in fresh.items():
        assert committed[name] == data, f"{name} differs: {hint}"


def test_a_version_difference_is_named():
    committed = (GENERATED / "paper_table1" / render.MANIFEST).read_bytes()
    assert _version_note(committed) == ""  # the pinned versions made the committed files
    manifest = json.loads(committed)
    manifest["generator_versions"]["sympy"] = "0.0.1"
    assert "sympy 0.0.1 made the committed files" in _version_note(json.dumps(manifest))


def test_every_generated_file_has_a_provenance_header(rendered):
    """Text files open with a banner; CasADi's serialized .casadi files cannot hold one,
    so MANIFEST.json (geometry hash, inputs hash, version) lists them instead."""
    g, tmp_path, report = rendered
    files = report["files"]
    manifest = json.loads((tmp_path / g.name / render.MANIFEST).read_text())
    assert manifest["geometry_sha256"] == g.sha256 and sorted(manifest["files"]) == files
    for rel in files:
        if rel.endswith(".casadi"):
            continue
        head = (tmp_path / g.name / rel).read_text()[:600]
        assert "kinegen" in head and g.sha256 in head and "templates/" in head, rel


def test_regeneration_is_skipped_when_inputs_are_unchanged(tmp_path, default_description):
    g = default_geometry()
    desc = default_description
    render.generate(g, tmp_path, backends=["python"], force=True, describe=lambda _: desc)
    again = render.generate(g, tmp_path, backends=["python"])
    assert again["skipped"]
