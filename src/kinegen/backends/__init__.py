"""Backends: each turns a derivation Description into the data one template folder reads.

A backend module provides ``NAME``, ``TEMPLATES`` (template file -> output file pattern)
and ``context(description) -> dict``.
"""

from . import python as python_backend

BACKENDS = {"python": python_backend}


def register(module):
    BACKENDS[module.NAME] = module
