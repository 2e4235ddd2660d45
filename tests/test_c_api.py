"""The C API table (kinegen.capi) against the places that must agree with it.

The header's prototypes are rendered from the table, the plain C definitions
(src/kinegen/plain/*.c, and the helpers in templates/c/kinematics.c.j2) are written by
hand, kinegen.cwrap's ctypes specs (the batch shim, the target harness) come from the
table, and docs/c_backend.md lists the API. Each is read here from the text itself: a
public function added, dropped, renamed or with a port reordered, renamed or resized in
one place and not the others fails.
"""

import re

from kinegen import capi, ccompile, cwrap, paths
from kinegen.plain import HERE

NAME = "paper_table1"
HEADER = paths.GENERATED / NAME / "c" / f"{NAME}_kinematics.h"
C_TEMPLATE = paths.TEMPLATES / "c" / "kinematics.c.j2"
DOCS = paths.REPO / "docs" / "c_backend.md"
TABLE = {f.name for f in capi.FUNCTIONS}
# A non-static definition at the start of a line: KG_P(name)(params) {   (the template's
# helpers spell the prefix {{ P }}_name).
PLAIN_DEFINITION = re.compile(r"^(?:const char \*|int )KG_P\((\w+)\)\(([^;{]*?)\)\s*\{", re.M)
TEMPLATE_DEFINITION = re.compile(
    r"^(?:const char \*|int )\{\{ P \}\}_(\w+)\(([^;{]*?)\)\s*\{", re.M
)
PROTOTYPE = re.compile(rf"^(?:const char \*|int ){NAME}_(\w+)\(([^;{{]*?)\);", re.M)


def _params(text):
    """The parameter list as one normalized string, the prefix macros spelled out."""
    text = re.sub(r"KG_P\((\w+)\)", rf"{NAME}_\1", text)
    text = re.sub(r"KG_U\((\w+)\)", rf"{NAME.upper()}_\1", text)
    return re.sub(r"\s+", " ", text).replace(" ,", ",").strip()


def _table():
    """{name: parameters} as the table says them."""
    out = {f.name: ", ".join(capi.parameters(f, NAME)) for f in capi.FUNCTIONS}
    return out | {name: params for name, (_, params) in capi.HELPERS.items()}


def header_prototypes(text):
    return {name: _params(p) for name, p in PROTOTYPE.findall(text)}


def c_definitions(plain_texts, template_text):
    """{name: parameters} of every public C definition (no name twice)."""
    found = [(n, p) for t in plain_texts for n, p in PLAIN_DEFINITION.findall(t)]
    found += TEMPLATE_DEFINITION.findall(template_text)
    names = [n for n, _ in found]
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)
    return {n: _params(p) for n, p in found}


def _plain_texts():
    return [p.read_text() for p in sorted(HERE.glob("*.c"))]


def test_header_declares_exactly_the_table():
    assert header_prototypes(HEADER.read_text()) == _table()


def test_plain_c_defines_exactly_the_table():
    assert c_definitions(_plain_texts(), C_TEMPLATE.read_text()) == _table()


def test_docs_listing_is_the_table():
    """docs/c_backend.md's API listing (its /* or NULL */ remarks aside)."""
    text = DOCS.read_text()
    block = text[text.index("## API (paper_table1)") :]
    block = block[block.index("```c") : block.index("```\n", block.index("```c") + 4)]
    assert header_prototypes(re.sub(r"/\*.*?\*/", "", block, flags=re.S)) == _table()


def test_cwrap_specs_are_the_table():
    assert list(cwrap.SPECS) == [f.name for f in capi.FUNCTIONS]
    for f in capi.FUNCTIONS:
        inputs, outputs, has_fail = cwrap.SPECS[f.name]
        assert [s for s, _ in inputs] == [int(p.size) for p in f.inputs], f.name
        assert [s for _, s in outputs] == [p.size for p in f.outputs], f.name
        assert has_fail == f.fail, f.name
    shim = ccompile.shim_source(NAME)
    assert set(re.findall(rf"= {NAME}_(\w+)\(", shim)) == TABLE


def test_the_check_fails_on_a_mismatch():
    """A function defined in plain C but not in the table, a port renamed, a port
    missing from the header: each shows up as a difference."""
    plain = _plain_texts()
    extra = "int KG_P(ik_twice)(const kg_real pose[6], kg_real q[6], KG_P(fail) *fail)\n{\n"
    assert c_definitions([*plain, extra], C_TEMPLATE.read_text()) != _table()
    renamed = [
        t.replace("int KG_P(fk)(const kg_real q[6]", "int KG_P(fk)(const kg_real a[6]")
        for t in plain
    ]
    assert c_definitions(renamed, C_TEMPLATE.read_text()) != _table()
    header = HEADER.read_text()
    cut = re.sub(rf"^int {NAME}_needle_tip\(.*?\);\n", "", header, flags=re.M)
    assert cut != header and header_prototypes(cut) != _table()


def test_costs_name_only_kernels_the_c_emits():
    """The header's operation counts name kernels the generated C defines."""
    text = (HEADER.parent / f"{NAME}_kinematics.c").read_text()
    for f in capi.FUNCTIONS:
        for kernel, _ in f.kernels or ():
            assert re.search(rf"\b{NAME}_k_{kernel}\(", text), (f.name, kernel)


def _reachable_kernels(texts):
    """{function: derived kernels it can reach} over the plain C call graph (every
    branch, both scalar types: a superset of what one call evaluates)."""
    body = re.compile(
        r"^(?:static )?(?:KG_NOINLINE )?(?:const )?\w+ \*?KG_(?:P|TG|RR)\((\w+)\)"
        r"\([^;{]*?\)\s*\{(.*?)^\}",
        re.M | re.S,
    )
    calls = {
        name: set(re.findall(r"KG_(?:P|TG|RR)\((\w+)\)\(", text))
        for t in texts
        for name, text in body.findall(t)
    }

    def reach(name, seen):
        for callee in calls.get(name, ()):
            if callee not in seen:
                seen.add(callee)
                reach(callee, seen)
        return seen

    return {name: {c[2:] for c in reach(name, set()) if c.startswith("k_")} for name in calls}


def test_costs_name_kernels_the_function_calls():
    """A kernel in a function's operation counts is one its C code can reach (the
    counts are of the path taken, so they may leave out a branch's kernels)."""
    reachable = _reachable_kernels(_plain_texts())
    for f in capi.FUNCTIONS:
        listed = {k for k, _ in f.kernels or ()}
        assert listed <= reachable[f.name], (f.name, listed - reachable[f.name])
    # and the check can fail: bottom_ik reaches no top kernel
    assert "top_ik_solution" not in reachable["bottom_ik"]
