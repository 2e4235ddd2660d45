"""Compile a geometry's generated C into a shared library with a batch shim.

``compile_shared`` adds a small batch shim (a C loop per public function, written
here, not part of the generated code) so that 10,000 rows cost one ctypes call
(kinegen.cwrap calls it). Without a C compiler ``find_compiler()`` is None and
``compile_shared`` raises ``CompilerMissing``.
"""

import os
import shutil
import subprocess
from pathlib import Path

from .cwrap import SPECS

WARN = (
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-Wshadow",
    "-Wconversion",
)


class CompilerMissing(RuntimeError):
    """No C compiler on this machine."""


def find_compiler(prefer=None):
    """$CC, then cc, gcc, clang: the first that exists, else None."""
    for name in [prefer, os.environ.get("CC"), "cc", "gcc", "clang"]:
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def geometry_name(c_folder):
    """The geometry a generated C folder belongs to (from its header's file name)."""
    headers = sorted(Path(c_folder).glob("*_kinematics.h"))
    if len(headers) != 1:
        raise FileNotFoundError(f"{c_folder}: expected one *_kinematics.h, found {len(headers)}")
    return headers[0].name[: -len("_kinematics.h")]


def shim_source(prefix):
    """C batch loops over every public function (one ctypes call for n rows)."""
    lines = [f'#include "{prefix}_kinematics.h"', f"#define M {prefix.upper()}_BOTTOM_MODES"]
    lines += [f"#define T {prefix.upper()}_TOP_MODES", ""]
    lines += ["int kgshim_modes(void);", "int kgshim_modes(void)", "{", "    return M;", "}", ""]
    lines += ["int kgshim_top_modes(void);", "int kgshim_top_modes(void)", "{", "    return T;"]
    lines += ["}", ""]
    for name, (inputs, outputs, has_fail) in SPECS.items():
        params = ["int n"]
        params += [f"const kg_real *in{k}" for k in range(len(inputs))]
        params += [
            f"{'kg_real' if kind == 'r' else 'int'} *out{k}" for k, (kind, _) in enumerate(outputs)
        ]
        params += ["int *status", "int *leg", "int *limit"]
        args = []
        for k, (size, nullable) in enumerate(inputs):
            row = f"in{k} + {size} * i"
            args.append(f"(in{k} != 0 ? {row} : 0)" if nullable else row)
        for k, (_, size) in enumerate(outputs):
            row = f"out{k} + ({size}) * i"
            modes3 = size.endswith("*3") and size[0] in "MT"  # kg_real poses[modes][3]
            args.append(f"(kg_real (*)[3])({row})" if modes3 else row)
        if has_fail:
            args.append("&f")
        lines += [
            f"int kgshim_{name}({', '.join(params)});",
            f"int kgshim_{name}({', '.join(params)})",
            "{",
            "    int i;",
            "    for (i = 0; i < n; ++i) {",
            f"        {prefix}_fail f = {{0, 0}};",
            f"        status[i] = {prefix}_{name}({', '.join(args)});",
            "        leg[i] = f.leg;",
            "        limit[i] = f.limit;",
            "    }",
            "    return 0;",
            "}",
            "",
        ]
    return "\n".join(lines)


def compile_shared(c_folder, out_dir, real="double", extra_flags=(), cc=None, opt="-O2"):
    """Build a shared library of the generated C in ``c_folder`` (plus the batch shim).

    real: "double" or "float" (-DKG_USE_FLOAT -Wdouble-promotion). Compiles with the
    project's warning flags and -Werror, so a warning fails the build. Returns the .so.
    """
    if real not in ("double", "float"):
        raise ValueError(f"real must be 'double' or 'float', not {real!r}")
    compiler = find_compiler(cc)
    if compiler is None:
        raise CompilerMissing("no C compiler found ($CC, cc, gcc, clang)")
    c_folder, out_dir = Path(c_folder).resolve(), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefix = geometry_name(c_folder)
    shim = out_dir / f"{prefix}_shim_{real}.c"
    shim.write_text(shim_source(prefix))
    lib = out_dir / f"lib{prefix}_{real}.so"
    flags = list(WARN) + ([opt] if opt else [])
    if real == "float":
        flags += ["-DKG_USE_FLOAT", "-Wdouble-promotion"]
    cmd = [compiler, *flags, *extra_flags, "-fPIC", "-shared", f"-I{c_folder}"]
    cmd += [str(c_folder / f"{prefix}_kinematics.c"), str(shim), "-o", str(lib), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"C build failed:\n{' '.join(cmd)}\n{res.stderr}")
    return lib
