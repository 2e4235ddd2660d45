"""The generated CasADi module of a geometry, imported for the planner.

Where the module is (the committed one when its inputs hash is current, else rendered
into the cache) is decided by ``kinegen.cache.module_path``, the one staleness rule
that Robot's NumPy module uses too.
"""

import importlib.util
from functools import lru_cache
from pathlib import Path

from .. import cache


def _import(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@lru_cache(maxsize=4)
def _load(path_text):
    module = _import(Path(path_text), Path(path_text).stem)
    return module, module.functions()


_PATHS = {}  # geometry file sha256 -> module path


def casadi_functions(geometry):
    """(module, {name: casadi.Function}) of ``geometry``; built once per process (its
    path too: finding it hashes the generator's sources, about 20 ms, which depend on
    the geometry only through its file's sha256)."""
    if geometry.sha256 not in _PATHS:
        _PATHS[geometry.sha256] = str(cache.module_path(geometry, "casadi"))
    return _load(_PATHS[geometry.sha256])
