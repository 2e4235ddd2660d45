"""The renderer: derivation Description -> files of every backend, with provenance.

Each template receives one context (the backend's data object) plus a ``header`` naming
the template, the geometry, its hash and the kinegen version. An inputs hash over the
geometry, the derivation's and kinegen's sources and the templates decides whether a
folder is stale.
"""

import hashlib
import json
import time
from pathlib import Path

import jinja2

from . import __version__, escape, paths
from .backends import BACKENDS

MANIFEST = "MANIFEST.json"


def inputs_hash(geometry):
    """sha256 over everything a generated folder depends on (not the rest of kinegen)."""
    h = hashlib.sha256(geometry.sha256.encode())
    h.update(__version__.encode())
    here = Path(__file__).parent
    sources = [paths.TEMPLATES, paths.DERIVATION, here / "backends"]
    sources += [here / f for f in ("render.py", "escape.py", "status.py", "geometry.py")]
    for root in sources:
        files = sorted(root.rglob("*")) if root.is_dir() else [root]
        for f in files:
            if f.is_file() and f.suffix in {".py", ".j2"} and "__pycache__" not in f.parts:
                h.update(str(f.relative_to(paths.REPO)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()


def environment(backend):
    paths.require_repo()
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(paths.TEMPLATES / backend),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters.update(escape.FILTERS)  # text from outside enters only through these
    return env


def render_backend(desc, backend, geometry_label):
    """{relative output path: text} of one backend."""
    module = BACKENDS[backend]
    ctx = module.context(desc)
    env = environment(backend)
    out = {}
    for template, pattern in module.TEMPLATES.items():
        header = {
            "template": f"templates/{backend}/{template}",
            "geometry": desc.name,
            "geometry_source": geometry_label,
            "geometry_sha256": desc.geometry_sha256,
            "version": __version__,
        }
        text = env.get_template(template).render(**ctx, header=header)
        out[f"{backend}/{pattern.format(name=desc.name)}"] = text
    return out


def generate(geometry, out_root=None, backends=None, force=False, describe=None):
    """Render every backend for ``geometry`` into ``out_root/<name>/``.

    Returns a report dict: files written, whether skipped as up to date, timings.
    """
    from kinegen.derivation.description import describe as _describe

    out_root = Path(out_root) if out_root else paths.GENERATED
    folder = out_root / geometry.name
    digest = inputs_hash(geometry)
    manifest = folder / MANIFEST
    backends = list(BACKENDS) if backends is None else backends
    if not force and manifest.is_file():
        old = json.loads(manifest.read_text())
        if old.get("inputs_sha256") == digest and old.get("backends") == backends:
            return {"folder": str(folder), "skipped": True, "files": old["files"]}
    t0 = time.perf_counter()
    desc = (describe or _describe)(geometry)
    t_derive = time.perf_counter() - t0
    label = Path(geometry.source).name if not geometry.source.startswith("<") else geometry.source
    files = {}
    for backend in backends:
        files.update(render_backend(desc, backend, label))
    for rel, text in files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    info = {
        "geometry": geometry.name,
        "geometry_sha256": geometry.sha256,
        "inputs_sha256": digest,
        "kinegen_version": __version__,
        "backends": backends,
        "files": sorted(files),
        "derivation": desc.info,
    }
    manifest.write_text(json.dumps(info, indent=2) + "\n")
    return {
        "folder": str(folder),
        "skipped": False,
        "files": sorted(files),
        "derive_seconds": t_derive,
        "total_seconds": time.perf_counter() - t0,
        "description": desc,
    }
