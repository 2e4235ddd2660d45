"""One set of solver settings (kinegen.plain.settings) in every backend.

The NumPy and CasADi modules are rendered from SolverSettings, and so are the C file's
double build macros, its float build's (SolverSettings.for_float(): float_overrides
applied) and the shared ones:
here they are read from the generated C and compared with SolverSettings, and the C
templates must spell them through ``settings`` (no second copy of a number).
"""

import re

import pytest

from kinegen import paths
from kinegen.plain.settings import SETTINGS

C_FILE = paths.GENERATED / "paper_table1" / "c" / "paper_table1_kinematics"
C_DOUBLE = {  # C macro of the double build -> SolverSettings field
    "KG_NEWTON_STEP_TOL": "newton_step_tol",
    "KG_NEWTON_NEAR": "newton_near",
    "KG_RESIDUAL_TOL": "residual_tol",
    "KG_DEDUPE_TOL": "dedupe_tol",
    "KG_SINGULAR_TOL": "singular_tol",
    "KG_POLISH_STEPS": "polish_steps",
    "KG_TRACK_STEPS": "track_steps",
    "KG_BOTTOM_TRACK_STEPS": "bottom_track_steps",
    "KG_TRACK_TOL": "track_tol",
    "KG_TOP_PAIR_TOL": "top_pair_tol",
    "KG_TOP_RESIDUAL_TOL": "top_residual_tol",
    "KG_TOP_ACCURACY_TOL": "top_accuracy_tol",
    "KG_TOP_DEDUPE_TOL": "top_dedupe_tol",
    "KG_TOP_TOUCH_TOL": "top_root_imag_tol",
    "KG_DET_REUSE_TOL": "c_det_reuse_tol",
    "KG_SMALL_STEP": "c_small_step",
    "KG_LEAD_TOL": "c_lead_tol",
    "KG_TOP_ISOLATION": "c_top_isolation",
}
C_FLOAT = {  # float block: the same macros, and the float polish cap
    **C_DOUBLE,
    "KG_TOP_POLISH_FLOAT_ITER": "top_polish_max_iter",
    "KG_BOTTOM_STEP_DONE": "bottom_step_done",  # float only (0 in double: off)
}
C_BOTH = {  # macros outside the precision branches
    "PREVIOUS_LENGTH_MAX": "previous_length_max",
    "PREVIOUS_ANGLE_MAX": "previous_angle_max",
    "SEED_ANGLE_MAX": "seed_angle_max",
    "POSE_ANGLE_MAX": "pose_angle_max",
    "CONTINUATION_STEPS": "continuation_steps",
    "KG_TOP_POLISH_MAX_ITER": "top_polish_max_iter",
    "NEWTON_MAX_ITER": "newton_max_iter",
    "NEWTON_SEEDED_MAX_ITER": "newton_seeded_max_iter",
}


def _macros(text):
    found = {}
    for name, value in re.findall(
        r"^#define\s+(?:PAPER_TABLE1_)?(\w+)\s+(.+?)\s*(?:/\*.*)?$", text, re.M
    ):
        number = re.search(r"[-+]?\d[\d.]*(?:e[-+]?\d+)?", value)
        if number:
            found.setdefault(name, float(number.group()))
    return found


def test_c_double_build_uses_the_solver_settings():
    text = C_FILE.with_suffix(".c").read_text()
    double = text[text.index("#else", text.index("#define KG_NEWTON_STEP_TOL")) :]
    got = _macros(double)
    for macro, field in C_DOUBLE.items():
        assert got[macro] == getattr(SETTINGS, field), macro


def _float_block(text):
    start = text.rindex("#ifdef KG_USE_FLOAT", 0, text.index("#define KG_NEWTON_STEP_TOL"))
    block = text[start : text.index("#else", start)]
    polish = text.index("#define KG_TOP_POLISH_FLOAT_ITER")
    return block + text[polish : text.index("\n", polish)]


def test_c_float_build_uses_the_float_settings():
    got = _macros(_float_block(C_FILE.with_suffix(".c").read_text()))
    floats = SETTINGS.for_float()
    for macro, field in C_FLOAT.items():
        assert got[macro] == getattr(floats, field), macro
    # the overrides are what makes the float block differ, and they do
    assert got["KG_NEWTON_STEP_TOL"] != SETTINGS.newton_step_tol
    assert got["KG_TOP_POLISH_FLOAT_ITER"] == SETTINGS.float_overrides["top_polish_max_iter"]


def test_float_overrides_name_fields_of_the_right_type():
    from dataclasses import replace

    with pytest.raises(ValueError, match="newton_step_tolerance"):
        replace(SETTINGS, float_overrides={"newton_step_tolerance": 1e-5})
    with pytest.raises(TypeError, match="polish_steps"):
        replace(SETTINGS, float_overrides={"polish_steps": 6.0})
    assert replace(SETTINGS, float_overrides={}).rendered().get("float") is None


def test_c_shared_macros_use_the_solver_settings():
    text = C_FILE.with_suffix(".c").read_text() + C_FILE.with_suffix(".h").read_text()
    got = _macros(text)
    for macro, field in C_BOTH.items():
        assert got[macro] == getattr(SETTINGS, field), macro


def test_c_templates_render_the_settings():
    """Each such macro is rendered from its field (the double block's, for C_DOUBLE)."""
    text = "".join(
        (paths.TEMPLATES / "c" / f).read_text() for f in ("kinematics.c.j2", "kinematics.h.j2")
    )
    double = text[text.index("#else", text.index("#define KG_NEWTON_STEP_TOL")) :]
    for macros, where in ((C_DOUBLE, double), (C_BOTH, text)):
        for macro, field in macros.items():
            line = re.search(rf"^#define (?:\{{\{{ U \}}\}}_)?{macro} (.*)$", where, re.M)
            assert line and f"{{{{ settings.{field} }}}}" in line.group(1), macro
    floats = _float_block(text)
    for macro, field in C_FLOAT.items():  # {% set f = settings.float %} in the block
        line = re.search(rf"^#define {macro} (.*)$", floats, re.M)
        spelled = (f"{{{{ f.{field} }}}}", f"{{{{ settings.float.{field} }}}}")
        assert line and any(s in line.group(1) for s in spelled), macro


@pytest.mark.parametrize(
    "constant, value",
    [
        ("NEWTON_MAX_ITER", SETTINGS.newton_max_iter),
        ("TOP_POLISH_MAX_ITER", SETTINGS.top_polish_max_iter),
        ("TOP_TRACK_TOL", SETTINGS.track_tol),
        ("POSE_ANGLE_MAX", SETTINGS.pose_angle_max),
        ("RESIDUAL_TOL", None),
    ],
)
def test_numpy_module_renders_the_settings(robot, constant, value):
    kin = robot.kin
    if value is None:  # a length tolerance: scaled by the geometry's unit
        value = SETTINGS.residual_tol * kin.LENGTH_UNIT**2
    assert getattr(kin, constant) == value
