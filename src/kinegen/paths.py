"""Where kinegen's folders are, installed or in a checkout.

A wheel (``pip install .``) ships the top-level ``templates/``, ``derivation/`` and the
committed default output ``generated/`` inside the package (pyproject.toml maps them
to ``kinegen/templates``, ``kinegen/derivation`` and ``kinegen/generated``); an editable
install (``pip install -e .``) finds them in the repository beside ``src/``. Each name
below is the folder that exists, the installed one first.
"""

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
REPO = PACKAGE.parents[1]  # the checkout, in an editable install (not used installed)


def _find(name: str) -> Path:
    shipped = PACKAGE / name
    return shipped if shipped.is_dir() else REPO / name


TEMPLATES = _find("templates")
DERIVATION = _find("derivation")
# The committed output (read only when installed): Robot.default() imports the NumPy
# module from here when its inputs hash is current.
GENERATED = _find("generated")


def default_out_root() -> Path:
    """Where ``kinegen generate`` writes without ``--out``: ./generated of the working
    directory (in the repository's root that is the committed generated/)."""
    return Path.cwd() / "generated"


def require_repo() -> None:
    if not TEMPLATES.is_dir():
        raise RuntimeError(
            f"kinegen's templates are not at {TEMPLATES}: reinstall kinegen "
            "(`pip install .` or `pip install -e .` from its repository)"
        )
