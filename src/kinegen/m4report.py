"""Cortex-M4F report of the generated C: code size and worst stack per function."""

import shutil
import subprocess
from pathlib import Path

from .ccompile import WARN, CompilerMissing, geometry_name

ARM_FLAGS = (
    "-mcpu=cortex-m4",
    "-mthumb",
    "-mfloat-abi=hard",
    "-mfpu=fpv4-sp-d16",
    "-Os",
    "-ffunction-sections",
    "-fstack-usage",
    "-fcallgraph-info=su",
    "-DKG_USE_FLOAT",
    "-Wdouble-promotion",
)


def cortex_m4_report(c_folder, out_dir, cc="arm-none-eabi-gcc"):
    """Cross-compile the generated C for Cortex-M4F (float) with the warning flags and
    report per function: .text bytes, its own stack frame, its worst stack (the
    deepest call chain through the call graph gcc writes with -fcallgraph-info; libm
    calls count 0) and the .text of everything it calls (libm not included).
    Returns {"functions": {name: (text, frame, worst, text_with_callees)}, "text_total",
    "undefined": symbols the object needs (a double-precision helper here would mean
    a silent promotion)}."""
    if shutil.which(cc) is None:
        raise CompilerMissing(f"{cc} not found")
    c_folder, out_dir = Path(c_folder).resolve(), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefix = geometry_name(c_folder)
    obj = out_dir / f"{prefix}_kinematics.o"
    cmd = [cc, *WARN, *ARM_FLAGS, "-c", str(c_folder / f"{prefix}_kinematics.c"), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=out_dir)
    if res.returncode != 0:
        raise RuntimeError(f"Cortex-M4 build failed:\n{' '.join(cmd)}\n{res.stderr}")
    nm = shutil.which(cc.replace("gcc", "nm")) or "nm"
    sizes = {}
    for line in subprocess.run(
        [nm, "-S", str(obj)], capture_output=True, text=True
    ).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "Tt":
            sizes[parts[3]] = int(parts[1], 16)
    undefined = subprocess.run([nm, "-u", str(obj)], capture_output=True, text=True).stdout.split()
    undefined = [u for u in undefined if u != "U"]
    frames, calls = _callgraph(obj.with_suffix(".ci"))
    worst = {}

    def depth(f, seen=()):
        if f in worst:
            return worst[f]
        if f in seen:  # recursion would make the stack unbounded: none is generated
            raise RuntimeError(f"recursion through {f}")
        w = frames.get(f, 0) + max((depth(g, seen + (f,)) for g in calls.get(f, ())), default=0)
        worst[f] = w
        return w

    def reachable(f):
        seen, todo = set(), [f]
        while todo:
            g = todo.pop()
            if g not in seen:
                seen.add(g)
                todo.extend(calls.get(g, ()))
        return seen

    functions = {}
    for f in sorted(set(sizes) | set(frames)):  # gcc clones appear as f.constprop.0
        code = sum(sizes.get(g, 0) for g in reachable(f))
        functions[f] = (sizes.get(f, 0), frames.get(f, 0), depth(f), code)
    return {"functions": functions, "text_total": sum(sizes.values()), "undefined": undefined}


def _callgraph(ci):
    """(frame bytes per function, callees per function) from gcc's .ci (VCG) file."""
    import re

    frames, calls = {}, {}
    node = re.compile(r'node: \{ title: "(?:[^"]*:)?([^":]+)" label: "[^"]*\\n(\d+) bytes')
    edge = re.compile(
        r'edge: \{ sourcename: "(?:[^"]*:)?([^":]+)" targetname: "(?:[^"]*:)?([^":]+)"'
    )
    for line in Path(ci).read_text().splitlines():
        m = node.match(line)
        if m:
            frames[m.group(1)] = int(m.group(2))
            continue
        m = edge.match(line)
        if m:
            calls.setdefault(m.group(1), set()).add(m.group(2))
    return frames, calls
