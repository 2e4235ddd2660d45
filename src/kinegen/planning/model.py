"""The generated CasADi module of a geometry, imported for the planner.

The committed module under generated/<name>/casadi/ is used when its inputs hash is
current; any other geometry is rendered (CasADi backend only) into the cache, beside
but not inside the NumPy module's cache folder (their manifests list other backends).
"""

import importlib.util
import os
from functools import lru_cache
from pathlib import Path

from .. import paths, render


def _cache_root():
    return Path(os.environ.get("KINEGEN_CACHE", Path.home() / ".cache" / "kinegen"))


def _import(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def casadi_module_path(geometry):
    """Path of the CasADi module of ``geometry``, rendering it if needed."""
    digest = render.inputs_hash(geometry)
    committed = paths.GENERATED / geometry.name
    manifest = committed / render.MANIFEST
    path = committed / "casadi" / f"{geometry.name}_casadi.py"
    if manifest.is_file() and digest in manifest.read_text() and path.is_file():
        return path
    out_root = _cache_root() / f"{digest[:16]}-casadi"
    render.generate(geometry, out_root, backends=["casadi"])
    return out_root / geometry.name / "casadi" / f"{geometry.name}_casadi.py"


@lru_cache(maxsize=4)
def _load(path_text):
    module = _import(Path(path_text), Path(path_text).stem)
    return module, module.functions()


def casadi_functions(geometry):
    """(module, {name: casadi.Function}) of ``geometry``; built once per process."""
    return _load(str(casadi_module_path(geometry)))
