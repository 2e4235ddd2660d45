"""FATROP solvers saved to the kinegen cache folder, so their set-up is paid once.

CasADi's FATROP interface spends its set-up laying out the stage blocks of the
Jacobian and the Hessian (sparsity assignments whose cost grows with the square of the
knots: 0.3 s at 50 knots, 1.4 s at 100, 9-15 s at 200), and a serialized solver skips
that: ``casadi.Function.load`` reads the blocks back (0.4-1.5 s at 200 knots). The file is
named by the sha256 of everything the solver is made of: CasADi's version, the
compiled knot library (named by its own C source's digest, so by the geometry), this
package's planning sources (the stage rows and their order) and the problem's key
(knots, fixed durations, options). A file that does not load (truncated, written by
another CasADi, its knot library removed) is rebuilt, never trusted half-way.
"""

import hashlib
import os
import tempfile
from pathlib import Path

import casadi

SOURCES = ("ocp.py", "compiled.py", "limits.py", "saved.py")
# Saved solvers kept (the most recently used): 10-100 MB each, one per knot count,
# fixed or free durations and option set, and a new set whenever the sources change.
KEEP = 12


def _digest(parts):
    here = Path(__file__).parent
    text = [casadi.__version__, *(repr(p) for p in parts)]
    text += [(here / name).read_text(encoding="utf-8") for name in SOURCES]
    return hashlib.sha256("\0".join(text).encode()).hexdigest()[:24]


def solver(parts, build, folder=None):
    """The solver ``build()`` makes, loaded from ``folder`` (default: the kinegen cache's
    planning folder) when one of these ``parts`` (and sources, see the module docstring)
    was saved before; saved after building."""
    from ..cache import cache_root

    folder = Path(folder) if folder is not None else cache_root() / "planning"
    path = folder / f"fatrop-{_digest(parts)}.casadi"
    if path.is_file():
        try:
            loaded = casadi.Function.load(str(path))
            os.utime(path)  # recently used: kept by _prune
            return loaded
        except (RuntimeError, OSError):
            pass  # rebuilt and saved again below
    made = build()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # into a temporary file, then renamed: another process never loads half a file
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        os.close(fd)
        try:
            made.save(tmp)
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        _prune(folder)
    except (OSError, RuntimeError):
        pass  # an unwritable cache costs the set-up again next time, nothing else
    return made


def _prune(folder):
    """Remove all but the KEEP most recently used saved solvers."""
    files = sorted(folder.glob("fatrop-*.casadi"), key=lambda f: f.stat().st_mtime)
    for old in files[:-KEEP]:
        old.unlink(missing_ok=True)
