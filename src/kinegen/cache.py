"""Where a geometry's generated module is: the committed one when current, else the cache.

One staleness rule for every caller (Robot's NumPy module, the planner's CasADi module):
a folder is current when its MANIFEST.json, parsed as JSON, records the inputs hash the
sources give now and the module file exists. Anything else is rendered once into
``$KINEGEN_CACHE`` (default ~/.cache/kinegen), in a folder named after that hash.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from . import paths, render
from .geometry import Geometry

MODULES = {  # backend -> the module file in <folder>/<backend>/
    "python": "{name}_kinematics.py",
    "casadi": "{name}_casadi.py",
}


def cache_root() -> Path:
    """$KINEGEN_CACHE, or ~/.cache/kinegen."""
    return Path(os.environ.get("KINEGEN_CACHE", Path.home() / ".cache" / "kinegen"))


def manifest_digest(manifest: Path) -> str | None:
    """The inputs hash a MANIFEST.json records, or None when missing or unreadable (then
    the module is regenerated into the cache rather than trusted)."""
    try:
        digest = json.loads(manifest.read_text(encoding="utf-8")).get("inputs_sha256")
    except (OSError, ValueError, AttributeError):
        return None
    return digest if isinstance(digest, str) else None


def module_path(geometry: Geometry, backend: str, out_root: str | Path | None = None) -> Path:
    """The ``backend`` module of ``geometry``, rendered first where it is not current.

    out_root given: rendered there (if stale). Otherwise the committed module when its
    inputs hash is current, else the cache folder <hash[:16]> (NumPy) or
    <hash[:16]>-<backend> (one backend a folder: their manifests list their backends).
    """
    file = MODULES[backend].format(name=geometry.name)
    digest = render.inputs_hash(geometry)
    if out_root is None:
        committed = paths.GENERATED / geometry.name
        current = manifest_digest(committed / render.MANIFEST) == digest
        if current and (committed / backend / file).is_file():
            return committed / backend / file
        tag = digest[:16] if backend == "python" else f"{digest[:16]}-{backend}"
        out_root = cache_root() / tag
    render.generate(geometry, out_root, backends=[backend])
    return Path(out_root) / geometry.name / backend / file
