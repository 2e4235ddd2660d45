"""Plain, geometry-independent solver source that the renderer inlines into generated code.

Each file here is importable and tested on its own; the generated module carries a copy
of it (so it stays a self-contained drop-in). Python files may import only math and numpy.
"""

from pathlib import Path

HERE = Path(__file__).parent


def python_source(name):
    """The text of plain/<name>.py without its import lines (the template imports those)."""
    lines = (HERE / f"{name}.py").read_text().splitlines()
    keep = [ln for ln in lines if not ln.startswith(("import ", "from "))]
    return "\n".join(keep).strip() + "\n"


def c_source(name):
    """The text of plain/<name>.c, for the C templates to inline verbatim."""
    return (HERE / f"{name}.c").read_text().strip() + "\n"
