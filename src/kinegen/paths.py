"""Where the project's folders are: kinegen runs from its repository (editable install)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TEMPLATES = REPO / "templates"
GENERATED = REPO / "generated"
DERIVATION = REPO / "derivation"


def require_repo():
    if not TEMPLATES.is_dir():
        raise RuntimeError(
            f"kinegen's templates are not at {TEMPLATES}: install kinegen from its "
            "repository with `pip install -e .`"
        )
