"""Tests for src/kinegen/plain/roots.c: the derivative-cascade real-root finder in C
(KG_RR(real_roots_cascade), what the bottom FK uses).

The source is instantiated for degrees 1..8 (one prefix per degree, all in one
translation unit, as the C backend inlines it), compiled as a shared library with
strict warnings (double and float builds) and driven through ctypes.  Random polynomials are built
from known real roots and complex-conjugate pairs, so the true roots are known
independently of both the C solver and numpy.roots (also compared).
"""

from __future__ import annotations

import ctypes
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

PLAIN_ROOTS = Path(__file__).resolve().parents[1] / "src" / "kinegen" / "plain" / "roots.c"
DEGREES = list(range(1, 9))
RANDOM_DEGREES = list(range(2, 9))
N_RANDOM = 2000

KG_OK = 0
KG_ERR_BAD_INPUT = 1
KG_ERR_NO_CONVERGENCE = 2

WARN = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-Wshadow",
    "-Wconversion",
]

PRELUDE = """\
#include <math.h>
#ifdef KG_USE_FLOAT
typedef float kg_real;
#define KG_FABS fabsf
#define KG_SQRT sqrtf
#define KG_C(x) x##f
#else
typedef double kg_real;
#define KG_FABS fabs
#define KG_SQRT sqrt
#define KG_C(x) x
#endif
#define KG_REAL_DEFINED
#define KG_OK 0
#define KG_ERR_BAD_INPUT 1
#define KG_ERR_NO_CONVERGENCE 2
"""

# Batch wrapper: count polynomials of degree deg, each stored as 9 coefficients
# (highest power first, only the first deg+1 used); 8 root slots each.
WRAPPER = """\
int kg_rr_batch(int deg, int count, const kg_real *c, kg_real *r, int *n, int *st);
int kg_rr_batch(int deg, int count, const kg_real *c, kg_real *r, int *n, int *st)
{
    int k;
    for (k = 0; k < count; ++k) {
        const kg_real *ck = c + 9 * k;
        kg_real *rk = r + 8 * k;
        switch (deg) {
%s
        default: return -1;
        }
    }
    return 0;
}
"""

DRIVER_MAIN = """\
#include <stdio.h>
int main(void)
{
    int deg;
    while (scanf("%d", &deg) == 1) {
        double c[9], r[8];
        int i, n = -1, st;
        for (i = 0; i <= deg; ++i) {
            if (scanf("%lf", &c[i]) != 1) return 3;
        }
        st = kg_rr_batch(deg, 1, c, r, &n, &st) == 0 ? st : -1;
        printf("%d %d", st, n);
        for (i = 0; i < n; ++i) printf(" %.17g", r[i]);
        printf("\\n");
    }
    return 0;
}
"""


def _find_cc() -> str | None:
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return path
    return None


CC = _find_cc()
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc/gcc/clang) on PATH")


def render(prefix: str, degree: int) -> str:
    """One instance of plain/roots.c: its prefix and degree macros, then the source."""
    head = f"#define KG_RR(name) {prefix}_##name\n#define KG_RR_DEGREE {degree}\n"
    return head + PLAIN_ROOTS.read_text()


def write_sources(tmp: Path, main: bool = False) -> Path:
    for deg in DEGREES:
        (tmp / f"rr{deg}.h").write_text(render(f"kgt_deg{deg}", deg))
    includes = "".join(f'#include "rr{deg}.h"\n' for deg in DEGREES)
    cases = "\n".join(
        f"        case {deg}: st[k] = kgt_deg{deg}_real_roots_cascade(ck, rk, n + k); break;"
        for deg in DEGREES
    )
    src = tmp / ("driver.c" if main else "wrapper.c")
    src.write_text(PRELUDE + includes + WRAPPER % cases + (DRIVER_MAIN if main else ""))
    return src


def compile_lib(tmp: Path, use_float: bool, cc: str | None = None) -> ctypes.CDLL:
    src = write_sources(tmp)
    out = tmp / ("librr_f.so" if use_float else "librr_d.so")
    cmd = [cc or CC, *WARN, "-shared", "-fPIC", str(src), "-o", str(out), "-lm"]
    if use_float:
        cmd[1:1] = ["-DKG_USE_FLOAT", "-Wdouble-promotion"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, f"{' '.join(cmd)}\n{res.stderr}"
    return ctypes.CDLL(str(out))


class Solver:
    def __init__(self, lib: ctypes.CDLL, dtype, entry: str = "kg_rr_batch") -> None:
        self.fn = getattr(lib, entry)
        self.dtype = dtype
        ptr = np.ctypeslib.ndpointer
        self.fn.argtypes = [
            ctypes.c_int,
            ctypes.c_int,
            ptr(dtype, flags="C"),
            ptr(dtype, flags="C"),
            ptr(np.intc, flags="C"),
            ptr(np.intc, flags="C"),
        ]
        self.fn.restype = ctypes.c_int

    def __call__(self, deg: int, coeffs: np.ndarray):
        """coeffs: (count, deg+1), highest power first."""
        coeffs = np.atleast_2d(np.asarray(coeffs, dtype=np.float64))
        count = coeffs.shape[0]
        c = np.zeros((count, 9), dtype=self.dtype)
        c[:, : deg + 1] = coeffs
        r = np.full((count, 8), np.nan, dtype=self.dtype)
        n = np.full(count, -1, dtype=np.intc)
        st = np.full(count, -1, dtype=np.intc)
        assert self.fn(deg, count, c, r, n, st) == 0
        return st, n, r.astype(np.float64)


@pytest.fixture(scope="module")
def solver_d(tmp_path_factory) -> Solver:
    return Solver(compile_lib(tmp_path_factory.mktemp("rr_double"), False), np.float64)


@pytest.fixture(scope="module")
def solver_f(tmp_path_factory) -> Solver:
    return Solver(compile_lib(tmp_path_factory.mktemp("rr_float"), True), np.float32)


def random_case(rng: np.random.Generator, deg: int, eps: float, cond_max: float):
    """Random polynomial with known roots; resampled until all real roots are
    well conditioned (first-order error bound eps*sum|a_i||x|^i/|p'(x)| relative
    to max(1,|x|) below cond_max), so the accuracy claim is fair."""
    while True:
        n_pairs = int(rng.integers(0, deg // 2 + 1))
        n_real = deg - 2 * n_pairs
        real = np.sort(rng.uniform(-3.0, 3.0, n_real))
        if n_real > 1 and np.min(np.diff(real)) < 0.02:
            continue
        re = rng.uniform(-3.0, 3.0, n_pairs)
        im = rng.uniform(0.05, 2.0, n_pairs)
        allroots = np.concatenate([real, re + 1j * im, re - 1j * im])
        coeffs = np.real(np.poly(allroots)) * rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-3, 3)
        if real.size:
            dcoef = np.polyder(coeffs)
            absval = np.polyval(np.abs(coeffs), np.abs(real))
            cond = eps * absval / np.abs(np.polyval(dcoef, real)) / np.maximum(1.0, np.abs(real))
            if np.max(cond) > cond_max:
                continue
        return coeffs, real


def match_error(found: np.ndarray, true: np.ndarray) -> float:
    """Max over true roots of |found - true| / max(1, |true|) (same count assumed)."""
    if true.size == 0:
        return 0.0
    return float(np.max(np.abs(np.sort(found) - np.sort(true)) / np.maximum(1.0, np.abs(true))))


def numpy_real_roots(coeffs: np.ndarray) -> np.ndarray:
    z = np.roots(coeffs)
    scale = np.maximum(1.0, np.abs(z))
    return np.sort(np.real(z[np.abs(np.imag(z)) <= 1e-9 * scale]))


MAX_ERR: dict[tuple[str, int], tuple[float, float]] = {}


@pytest.mark.parametrize("deg", RANDOM_DEGREES)
def test_random_double(solver_d: Solver, deg: int) -> None:
    rng = np.random.default_rng(1000 + deg)
    cases = [random_case(rng, deg, 2.2e-16, 1e-11) for _ in range(N_RANDOM)]
    st, n, r = solver_d(deg, np.array([c for c, _ in cases]))
    assert np.all(st == KG_OK)
    worst_true = worst_np = 0.0
    for k, (coeffs, true) in enumerate(cases):
        found = r[k, : n[k]]
        assert n[k] == true.size, (coeffs.tolist(), found, true)
        assert np.all(np.diff(found) > 0), found
        err = match_error(found, true)
        assert err <= 1e-9, (coeffs.tolist(), found, true)
        worst_true = max(worst_true, err)
        ref = numpy_real_roots(coeffs)
        if ref.size == found.size:
            worst_np = max(worst_np, match_error(found, ref))
    # numpy.roots (LAPACK eigenvalues) agrees wherever it finds the same real roots.
    assert worst_np <= 1e-8, worst_np
    MAX_ERR["double", deg] = (worst_true, worst_np)
    print(f"double deg {deg}: max err vs true {worst_true:.3e}, vs numpy.roots {worst_np:.3e}")


def test_degree_one(solver_d: Solver) -> None:
    st, n, r = solver_d(1, np.array([[2.0, -3.0], [0.0, 5.0], [-4.0, 0.0]]))
    assert st.tolist() == [KG_OK, KG_ERR_BAD_INPUT, KG_OK]
    assert n.tolist() == [1, 0, 1]
    assert r[0, 0] == 1.5 and r[2, 0] == 0.0


def test_leading_zeros(solver_d: Solver) -> None:
    rng = np.random.default_rng(7)
    for k in range(1, 7):  # degree-8 slot holding a degree-(8-k) polynomial
        true = np.sort(rng.uniform(-2.0, 2.0, 8 - k)) + np.arange(8 - k) * 0.1
        coeffs = np.concatenate([np.zeros(k), np.poly(true)])
        st, n, r = solver_d(8, coeffs)
        assert st[0] == KG_OK and n[0] == true.size
        assert match_error(r[0, : n[0]], true) <= 1e-10
        # numerically-zero leading coefficient (below the 1e-12 relative tolerance)
        coeffs[k - 1] = 1e-14 * np.max(np.abs(coeffs))
        st, n, r = solver_d(8, coeffs)
        assert st[0] == KG_OK and n[0] == true.size
        assert match_error(r[0, : n[0]], true) <= 1e-10


def test_small_but_significant_leading(solver_d: Solver) -> None:
    # leading 1e-8 relative (above tolerance): the far root near -1e8 is kept.
    coeffs = np.poly([1.0, 2.0, -1e8]) / 1e8  # 1e-8 t^3 + ...
    st, n, r = solver_d(3, coeffs)
    assert st[0] == KG_OK and n[0] == 3
    assert abs(r[0, 0] + 1e8) <= 1e-9 * 1e8
    assert match_error(r[0, 1:3], np.array([1.0, 2.0])) <= 1e-12


def test_double_and_near_double_roots(solver_d: Solver) -> None:
    rng = np.random.default_rng(11)
    worst_double = worst_near = 0.0
    split = total = 0
    for _ in range(300):
        deg = int(rng.integers(3, 9))
        x0 = rng.uniform(-2.0, 2.0)
        others = rng.uniform(-3.0, 3.0, deg - 2)
        others = others[np.abs(others - x0) > 0.2]
        rest = np.poly(np.concatenate([[0.4 + 1j], [0.4 - 1j]])) if others.size < deg - 3 else [1]
        base = np.polymul(np.poly(others), rest)[: deg - 1]
        pad = deg - 2 - (len(base) - 1)
        # exact (tangent) double root: reported once, accurately
        coeffs = np.concatenate([np.zeros(pad), np.polymul(np.poly([x0, x0]), base)])
        true = np.sort(np.concatenate([[x0], others]))
        if true.size > 1 and np.min(np.diff(true)) < 0.05:
            continue
        st, n, r = solver_d(deg, coeffs)
        assert st[0] == KG_OK
        total += 1
        # Rounding the coefficients may split the double root into two real roots
        # ~sqrt(eps) apart (or a complex pair that close, a touch point): either way every
        # true root is found to its conditioning, sqrt(eps) for the double one, and
        # nothing else is reported.
        found = r[0, : n[0]]
        assert true.size <= n[0] <= true.size + 1, (coeffs.tolist(), found, true)
        to_true = np.abs(found[:, None] - true[None, :]) / np.maximum(1.0, np.abs(true))
        # a double root moves by ~sqrt(eps sum|a_i||x|^i / |p''(x) / 2|) under rounding
        p2 = abs(np.polyval(np.polyder(coeffs, 2), x0)) / 2
        tol = 10 * math.sqrt(2.2e-16 * np.polyval(np.abs(coeffs), abs(x0)) / p2)
        tols = np.where(np.abs(true - x0) < 1e-12, tol, 1e-9 * np.maximum(1.0, np.abs(true)))
        err = np.abs(found[:, None] - true[None, :])
        assert (err.min(0) <= tols).all(), (coeffs.tolist(), found, true, tol)
        assert (err.min(1) <= tols[err.argmin(1)]).all(), (coeffs.tolist(), found, true, tol)
        split += n[0] > true.size
        simple = np.abs(true - x0) > 1e-3
        worst_double = max(worst_double, to_true.min(0)[simple].max(initial=0.0))
        # near-double root (separation 1e-5): both roots reported
        sep = 1e-5
        coeffs = np.concatenate([np.zeros(pad), np.polymul(np.poly([x0, x0 + sep]), base)])
        true2 = np.sort(np.concatenate([[x0, x0 + sep], others]))
        st, n, r = solver_d(deg, coeffs)
        assert st[0] == KG_OK
        assert n[0] == true2.size, (coeffs.tolist(), r[0, : n[0]], true2)
        worst_near = max(worst_near, match_error(r[0, : n[0]], true2))
    print(
        f"double roots: simple roots' max err {worst_double:.3e}, split {split}/{total}; "
        f"near-double (1e-5): {worst_near:.3e}"
    )
    assert worst_double <= 1e-9  # the simple roots beside a double one stay accurate
    # a pair 1e-5 apart is ill conditioned (error ~ eps * sum|a_i||x|^i / |p'(x)|,
    # p' ~ 1e-5): the achievable accuracy is ~1e-7, not 1e-9.
    assert worst_near <= 1e-6


def test_triple_root_and_zero_root(solver_d: Solver) -> None:
    st, n, r = solver_d(6, np.poly([0.5, 0.5, 0.5, -1.0, 0.0, 2.0]))
    assert st[0] == KG_OK and n[0] == 4
    assert match_error(r[0, :4], np.array([-1.0, 0.0, 0.5, 2.0])) <= 1e-4
    assert abs(r[0, 1]) <= 1e-12


def test_degenerate_and_bad_input(solver_d: Solver, solver_f: Solver) -> None:
    for solver in (solver_d, solver_f):
        cases = np.array(
            [
                [0.0] * 7,
                [0.0] * 6 + [3.0],
                [0.0, 0.0, 1e-20, 0.0, 0.0, 0.0, 1.0],  # constant after trimming
                [1.0, np.nan, 0.0, 0.0, 0.0, 0.0, 1.0],
                [np.inf, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, -np.inf],
            ]
        )
        st, n, _ = solver(6, cases)
        assert np.all(st == KG_ERR_BAD_INPUT), st
        assert np.all(n == 0)
    # no real roots at all
    st, n, _ = solver_d(4, np.poly([1 + 1j, 1 - 1j, -2 + 0.5j, -2 - 0.5j]).real)
    assert st[0] == KG_OK and n[0] == 0


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1e-30, 1e30, 1e150, 1e300])
def test_coefficient_scaling(solver_d: Solver, scale: float) -> None:
    rng = np.random.default_rng(int(abs(math.log10(scale))))
    cases = [random_case(rng, 6, 2.2e-16, 1e-11) for _ in range(200)]
    st, n, r = solver_d(6, np.array([c / np.max(np.abs(c)) * scale for c, _ in cases]))
    assert np.all(st == KG_OK)
    for k, (_, true) in enumerate(cases):
        assert n[k] == true.size
        assert match_error(r[k, : n[k]], true) <= 1e-9


@pytest.mark.parametrize("rscale", [1e-3, 1e-1, 10.0, 30.0])
def test_root_scaling(solver_d: Solver, rscale: float) -> None:
    rng = np.random.default_rng(int(rscale * 1000))
    for _ in range(200):
        _, true = random_case(rng, 6, 2.2e-16, 1e-11)
        true = true * rscale
        pairs = rscale * (rng.uniform(-1, 1) + 1j * rng.uniform(0.3, 1.0, (6 - true.size) // 2))
        coeffs = np.real(np.poly(np.concatenate([true, pairs, pairs.conj()])))
        st, n, r = solver_d(6, coeffs)
        assert st[0] == KG_OK and n[0] == true.size
        rel = np.abs(np.sort(r[0, : n[0]]) - true) / np.maximum(rscale, np.abs(true))
        assert true.size == 0 or np.max(rel) <= 1e-9, (coeffs.tolist(), r[0, : n[0]], true)


def test_sanitizers(tmp_path: Path) -> None:
    clang = shutil.which("clang")
    if clang is None:
        pytest.skip("clang not found: ASan/UBSan build skipped")
    src = write_sources(tmp_path, main=True)
    exe = tmp_path / "rr_san"
    cmd = [
        clang,
        *WARN,
        "-g",
        "-fsanitize=address,undefined",
        "-fno-sanitize-recover=all",
        str(src),
        "-o",
        str(exe),
        "-lm",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 and "cannot find" in res.stderr:
        pytest.skip(f"sanitizer runtime missing: {res.stderr.strip()}")
    assert res.returncode == 0, res.stderr
    rng = np.random.default_rng(3)
    lines, expected = [], []
    for deg in RANDOM_DEGREES:
        for _ in range(40):
            coeffs, true = random_case(rng, deg, 2.2e-16, 1e-11)
            lines.append(f"{deg} " + " ".join(repr(float(c)) for c in coeffs))
            expected.append(true)
    extra = [
        "8 0 0 0 0 0 0 0 0 0",
        "8 0 0 0 0 0 0 0 0 1",
        "8 nan 1 0 0 0 0 0 0 1",
        "8 1 inf 0 0 0 0 0 0 1",
        "4 1 -4 6 -4 1",
        "6 1e-300 0 0 0 0 -1e-300 0",
        "6 1e300 0 0 0 0 -1e300 0",
    ]
    res = subprocess.run(
        [str(exe)], input="\n".join(lines + extra) + "\n", capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    out = res.stdout.splitlines()
    assert len(out) == len(lines) + len(extra)
    for line, true in zip(out, expected, strict=False):
        fields = line.split()
        assert int(fields[0]) == KG_OK and int(fields[1]) == true.size
        assert match_error(np.array([float(v) for v in fields[2:]]), true) <= 1e-9
    tail = [line.split() for line in out[len(lines) :]]
    assert [int(f[0]) for f in tail[:4]] == [KG_ERR_BAD_INPUT] * 4
    # (t-1)^4: one root, to eps^(1/4) ~ 1e-4 (a quadruple root's conditioning)
    assert tail[4][:2] == ["0", "1"] and abs(float(tail[4][2]) - 1.0) <= 1e-3
    assert [int(f[1]) for f in tail[5:]] == [2, 2]  # t(t^5 - 1) scaled: 0, 1


@pytest.mark.parametrize("deg", RANDOM_DEGREES)
def test_random_float(solver_f: Solver, deg: int) -> None:
    """Float: every well-conditioned real root found, to 2e-3 (touch points may add one)."""
    rng = np.random.default_rng(2000 + deg)
    cases = []
    while len(cases) < N_RANDOM:
        coeffs, true = random_case(rng, deg, 6e-8, 1e-4)
        cases.append((coeffs.astype(np.float32).astype(np.float64), true))
    st, n, r = solver_f(deg, np.array([c for c, _ in cases]))
    assert np.all(st == KG_OK)
    missed = worst = 0
    for k, (_, true) in enumerate(cases):
        found = r[k, : n[k]]
        # every true root has a found root next to it (touch points may add one)
        for x in true:
            near = np.abs(found - x) / max(1.0, abs(x)) if found.size else np.array([np.inf])
            missed += near.min() > 2e-3
            worst = max(worst, near.min())
    assert missed == 0, missed
    print(f"cascade float deg {deg}: max err vs true {worst:.3e}")


def test_bad_input_and_touch(solver_d: Solver) -> None:
    cases = np.array([[0.0] * 7, [1.0, np.nan, 0, 0, 0, 0, 1.0], [0.0] * 6 + [3.0]])
    st, n, _ = solver_d(6, cases)
    assert np.all(st == KG_ERR_BAD_INPUT) and np.all(n == 0)
    # (t - 1)^2 (t + 2): the double root at 1 is reported once (a touch point), -2 too.
    st, n, r = solver_d(3, np.poly([1.0, 1.0, -2.0]))
    assert st[0] == KG_OK and n[0] == 2
    assert match_error(r[0, :2], np.array([-2.0, 1.0])) <= 1e-7
    # (t - 1)^2 + 1e-14: a complex pair 1e-7 off the axis is kept as a near-double root;
    # (t - 1)^2 + 1e-2 is not.
    st, n, r = solver_d(2, np.array([[1.0, -2.0, 1.0 + 1e-14], [1.0, -2.0, 1.01]]))
    assert n.tolist() == [1, 0] and abs(r[0, 0] - 1.0) <= 1e-12


WIDTHS_DRIVER = """\
int kg_rr_widths(const double *c, double *r, double *w, int *n);
int kg_rr_widths(const double *c, double *r, double *w, int *n)
{
    return kgt_w_real_roots_cascade(c, r, n, w);
}
"""


def test_touch_widths(tmp_path: Path) -> None:
    """KG_RR_WIDTHS (the top resultant's instance: degree 16, roots in [-1, 1], touch
    tolerance 1e-2): a touch point reports its quadratic model's half-width where p(c)
    is at rounding level (there the pair may be two real roots rounding turned complex,
    so the caller starts on both sides), 0 for a bracketed root and for a pair clearly
    complex. Against the known pair c +- i b of ((t - c)^2 + b^2) (t^2 + 4)."""
    head = (
        "#define KG_RR(name) kgt_w_##name\n#define KG_RR_DEGREE 4\n#define KG_RR_UNIT 1\n"
        "#define KG_RR_TOUCH_TOL 1e-2\n#define KG_RR_WIDTHS 1\n"
    )
    src = tmp_path / "widths.c"
    src.write_text(PRELUDE + head + PLAIN_ROOTS.read_text() + WIDTHS_DRIVER)
    out = tmp_path / "libw.so"
    cmd = [CC, *WARN, "-shared", "-fPIC", str(src), "-o", str(out), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, f"{' '.join(cmd)}\n{res.stderr}"
    fn = ctypes.CDLL(str(out)).kg_rr_widths
    ptr = np.ctypeslib.ndpointer
    fn.argtypes = [ptr(np.float64, flags="C")] * 3 + [ptr(np.intc, flags="C")]

    def solve(coeffs):
        r, w, n = np.zeros(4), np.full(4, -1.0), np.zeros(1, dtype=np.intc)
        assert fn(np.ascontiguousarray(coeffs, dtype=np.float64), r, w, n) == KG_OK
        return r[: n[0]], w[: n[0]]

    c = 0.3
    for b, width in ((3e-8, 3e-8), (1e-3, 0.0)):  # p(c) ~ 4 b^2: at rounding level, not
        p = np.polymul(np.poly1d([1.0, -2 * c, c * c + b * b]), np.poly1d([1.0, 0.0, 4.0]))
        r, w = solve(p.coeffs)
        # the critical point to the cascade's split tolerance (1e-8 relative), off by d:
        # the model's pair lies at hypot(b, d) from it
        assert r.size == 1 and abs(r[0] - c) <= 1e-7, r
        d = abs(r[0] - c)
        if width:
            assert 0.95 * b <= w[0] <= 1.05 * math.hypot(b, d), (b, w)
        else:
            assert w[0] == 0.0, (b, w)
    r, w = solve(np.poly([0.5, -0.25, 3.0, 4.0]))  # simple roots: bracketed, width 0
    assert np.allclose(r, [-0.25, 0.5]) and (w == 0).all()
