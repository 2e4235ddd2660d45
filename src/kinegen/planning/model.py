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


def casadi_functions(geometry):
    """(module, {name: casadi.Function}) of ``geometry``; built once per process."""
    return _load(str(cache.module_path(geometry, "casadi")))
