"""The plain C solver sources (src/kinegen/plain/*.c) and how the C backend inlines them.

The templates hold only what varies with the geometry; the solvers are plain C that the
renderer copies into the generated kinematics.c. Checked here: every plain C file is
inlined (none forgotten, none twice but roots.c, once per degree), verbatim; none holds
template syntax or a geometry's name; every function it defines is static unless the
generated header declares it (the public API), so the plain sources add no symbol a
firmware could collide with.
"""

import re

from kinegen import paths
from kinegen.backends import c as c_backend
from kinegen.plain import HERE, c_source

GENERATED_C = paths.GENERATED / "paper_table1" / "c"
PLAIN_C = sorted(p.stem for p in HERE.glob("*.c"))
# A function definition at the start of a line: its storage, its type, KG_P(name)(.
DEFINITION = re.compile(
    r"^(static )?(?:KG_NOINLINE )?(?:const )?\w+ \*?KG_(?:P|TG|RR)\((\w+)\)\(", re.M
)


def test_every_plain_c_file_is_inlined_in_order():
    assert sorted((*c_backend.PLAIN_ORDER, "roots")) == PLAIN_C
    text = (GENERATED_C / "paper_table1_kinematics.c").read_text()
    at = [text.index(c_source(name)) for name in c_backend.PLAIN_ORDER]
    assert at == sorted(at)  # each after the ones it uses
    assert text.count(c_source("roots")) == 2  # bottom and (double) top instance
    for name in c_backend.PLAIN_ORDER:
        assert text.count(c_source(name)) == 1, name


def test_plain_c_holds_no_template_syntax_and_no_geometry_name():
    for name in PLAIN_C:
        text = (HERE / f"{name}.c").read_text()
        assert not re.search(r"\{\{ |\{%|\{#", text), name  # (C's {{0}} may stand)
        assert "paper_table1" not in text.lower(), name
        assert text.startswith("/* "), f"{name}.c: a header comment naming what it needs"


def test_only_the_public_api_is_not_static():
    header = (GENERATED_C / "paper_table1_kinematics.h").read_text()
    public = set(re.findall(r"\bpaper_table1_(\w+)\(", header))
    found = 0
    for name in PLAIN_C:
        for static, fn in DEFINITION.findall((HERE / f"{name}.c").read_text()):
            found += 1
            if not static:
                assert fn in public, f"{name}.c: {fn} is neither static nor in the header"
    assert found > 60  # the pattern sees the definitions
