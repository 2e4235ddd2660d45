"""Backends: each turns a derivation Description into the data one template folder reads.

A backend is a module here that defines ``NAME``, ``TEMPLATES`` (template file ->
output file pattern, ``{name}`` the geometry) and ``context(description) -> dict``;
optionally ``check(folder, kin, rng) -> dict`` that ``kinegen build`` runs to compare
the backend with the NumPy one. Every such module is found here by name.
"""

import importlib
import pkgutil

ORDER = ["python", "c", "casadi"]


def _discover():
    found = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "NAME") and hasattr(module, "TEMPLATES"):
            found[module.NAME] = module
    rank = {n: i for i, n in enumerate(ORDER)}
    return dict(sorted(found.items(), key=lambda kv: (rank.get(kv[0], 99), kv[0])))


BACKENDS = _discover()
