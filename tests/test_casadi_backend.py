"""The CasADi backend against the NumPy module, the generated C and CasADi's own C.

Compared on >= 10,000 random poses around home (within 1e-11 relative); the .casadi
files are loaded in a separate interpreter that does not import kinegen.
"""

import importlib.util
import json
import subprocess
import sys

import casadi
import numpy as np
import pytest

from kinegen import paths

FOLDER = paths.GENERATED / "paper_table1" / "casadi"
N = 10_000
TOL = 1e-11
SPAN = np.array([80.0, 80.0, 0.4, 50.0, 0.35, 0.35])


@pytest.fixture(scope="module")
def cm():
    spec = importlib.util.spec_from_file_location("kg_casadi", FOLDER / "paper_table1_casadi.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def fns(cm):
    return cm.functions()


@pytest.fixture(scope="module")
def sample(robot):
    """Reachable poses, their actuators by NumPy IK, and seeds near each pose.

    The seed is the previous state of a controller or planner: within 0.5 mm and
    0.005 rad here. With seeds 2 mm / 0.02 rad off, 6 in 10,000 rows near a top type-II
    singularity converge to a neighbouring assembly mode (residual zero, another pose):
    Newton from a seed finds the solution nearest the seed, not the working mode."""
    rng = np.random.default_rng(4)
    pose = robot.home + rng.uniform(-1, 1, (2 * N, 6)) * SPAN
    r = robot.kin.ik(pose)
    ok = r.status == 0
    assert ok.sum() >= N
    pose, q = pose[ok][:N], r.value[ok][:N]
    seed = pose + rng.normal(0, 1, pose.shape) * np.array([0.5, 0.5, 0.005, 0.5, 0.005, 0.005])
    return pose, q, seed


def rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.fixture(scope="module")
def clib(tmp_path_factory):
    cbuild = pytest.importorskip(
        "kinegen.cbuild", reason="the C backend (kinegen.cbuild) is absent"
    )
    folder = paths.GENERATED / "paper_table1" / "c"
    if not folder.is_dir():
        pytest.skip("generated/paper_table1/c is absent")
    if cbuild.find_compiler() is None:
        pytest.skip("no C compiler")
    so = cbuild.compile_shared(folder, tmp_path_factory.mktemp("c"))
    return cbuild.load(so, "paper_table1")


def test_ik_matches_numpy_and_c(cm, fns, sample, clib):
    pose, q, _ = sample
    q_casadi = cm.batch(fns["ik"], pose)[0]
    assert rel(q_casadi, q) <= TOL
    c = clib.batch("ik", pose)
    assert np.all(c.status == 0)
    assert rel(q_casadi, c.values[0]) <= TOL


def test_fk_newton_from_seed_matches_numpy_and_c(cm, fns, robot, sample, clib):
    pose, q, seed = sample
    p_casadi, residual = cm.batch(fns["fk"], q, seed)
    r = robot.kin.fk(q, previous=seed)  # NumPy: every polynomial root, the nearest one
    ok = r.status == 0
    assert ok.mean() > 0.99
    assert rel(p_casadi[ok], r.value[ok]) <= TOL
    assert rel(p_casadi, pose) <= TOL  # and it is the pose the actuators came from
    c = clib.batch("fk_nearest", q, seed)
    okc = c.status == 0
    assert okc.mean() > 0.99
    assert rel(p_casadi[okc], c.values[0][okc]) <= TOL
    assert np.max(np.abs(residual)) < 1e-8  # mm^2


def test_tip_transform_parasitic_jacobian_match_numpy_and_c(cm, fns, robot, sample, clib):
    pose, q, _ = sample
    tip, axis = cm.batch(fns["needle_tip"], pose)
    T = robot.kin.transform(pose)
    assert rel(tip, robot.kin.needle_tip(pose)) <= TOL
    assert rel(axis, T[:, :3, 2]) <= TOL
    assert rel(cm.batch(fns["transform"], pose)[0], T) <= TOL
    assert rel(cm.batch(fns["parasitic"], pose)[0], robot.kin.parasitic(pose)) <= TOL
    assert rel(tip, clib.batch("needle_tip", pose).values[0]) <= TOL
    j_pose, j_twist, dets = cm.batch(fns["jacobian"], q, pose)
    JP, JT, D = robot.kin.jacobian(q, pose)
    scale = np.abs(JT).max()
    assert np.max(np.abs(j_twist - JT)) / scale <= TOL
    assert rel(j_pose, JP) <= TOL
    assert np.max(np.abs(dets - D) / np.abs(D)) <= TOL
    c = clib.batch("jacobian", q, pose)
    assert np.max(np.abs(j_twist.reshape(-1, 36) - c.values[1])) / scale <= TOL


def test_constraint_jacobians_by_casadi_ad_match_sympy(cm, fns, robot, sample):
    """CasADi's own derivatives of the residuals against SymPy's dF/dpose, dD/dtheta2."""
    pose, q, _ = sample
    pose, q = pose[:2000], q[:2000]
    theta2 = robot.kin.top_ik_full(pose[:, 3:]).value[:, 3:]
    x = np.hstack([pose[:, :3], theta2])
    res, res_x, res_q = cm.batch(fns["constraints"], q, x)
    assert np.max(np.abs(res)) < 1e-8  # closed loops at the IK solution (mm^2)
    _, F_pose = robot.kin.bottom_residual(q[:, :3], pose[:, :3])
    _, D_theta2, _ = robot.kin.top_constraints(q[:, 3:], theta2)
    assert rel(res_x[:, :3, :3], F_pose) <= TOL
    assert rel(res_x[:, 3:, 3:], D_theta2) <= TOL
    assert np.all(res_x[:, :3, 3:] == 0) and np.all(res_q[:, :3, 3:] == 0)


def test_saved_files_are_what_the_module_builds(fns, tmp_path):
    """Function.save is deterministic: saving again reproduces the committed bytes."""
    for path in sorted(FOLDER.glob("*.casadi")):
        name = path.stem.removeprefix("paper_table1_")
        out = tmp_path / path.name
        fns[name].save(str(out))
        assert out.read_bytes() == path.read_bytes(), name


def test_saved_files_load_with_plain_casadi(cm, fns, sample):
    """A fresh interpreter with only casadi evaluates the files; NumPy-free check."""
    pose, q, seed = sample
    script = f"""
import json, sys, casadi
folder = {str(FOLDER)!r}
ik = casadi.Function.load(folder + "/paper_table1_ik.casadi")
fk = casadi.Function.load(folder + "/paper_table1_fk.casadi")
tip = casadi.Function.load(folder + "/paper_table1_needle_tip.casadi")
pose, seed = json.loads(sys.stdin.read())
q = ik(pose)
out = {{"q": q.full().ravel().tolist(),
        "fk": fk(q, seed)[0].full().ravel().tolist(),
        "tip": tip(pose)[0].full().ravel().tolist(),
        "modules": sorted(m for m in sys.modules if m.startswith("kinegen"))}}
print(json.dumps(out))
"""
    data = json.dumps([pose[0].tolist(), seed[0].tolist()])
    run = subprocess.run(
        [sys.executable, "-c", script], input=data, capture_output=True, text=True, check=True
    )
    out = json.loads(run.stdout)
    assert out["modules"] == []
    assert rel(np.array(out["q"]), q[0]) <= TOL
    assert rel(np.array(out["fk"]), pose[0]) <= TOL
    assert rel(np.array(out["tip"]), np.asarray(fns["needle_tip"](pose[0])[0]).ravel()) <= TOL


def test_casadi_codegen_compiles_and_matches(cm, fns, sample, tmp_path):
    """CasADi's own C (Function.generate, gcc -O2 -shared) against the SX Functions."""
    import shutil

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    pose, q, seed = sample
    names = ["ik", "fk", "needle_tip", "jacobian"]
    gen = casadi.CodeGenerator("kg_casadi_gen.c")
    for name in names:
        gen.add(fns[name])
    gen.generate(str(tmp_path) + "/")
    so = tmp_path / "kg_casadi_gen.so"
    subprocess.run(
        [cc, "-O2", "-shared", "-fPIC", "-o", str(so), str(tmp_path / "kg_casadi_gen.c")],
        check=True,
    )
    args = {"ik": (pose,), "fk": (q, seed), "needle_tip": (pose,), "jacobian": (q, pose)}
    for name in names:
        ext = casadi.external(name, str(so))
        for a, b in zip(cm.batch(ext, *args[name]), cm.batch(fns[name], *args[name]), strict=True):
            assert rel(a, b) <= TOL, name
