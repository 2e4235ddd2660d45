"""Instructions per call of the generated C on its targets, per geometry sha256.

Written by ``python benchmarks/bench_target.py --write`` (do not edit by hand); the C
header states them, and tests/test_c_target.py checks its own measurement against them.
Values: {function: (mean, worst, worst with the adversarial rows)} for "m4" (Cortex-M4F,
float) and "m7" (Cortex-M7, double), over the sample named in "sample".
"""

COUNTS = {
    "8b60eb92c188a8ea9de27a425c1ced4de162372bbddb9aec7c8b4f1ece4f7222": {
        "sample": "8749 workspace rows (mean, worst) and 1186 adversarial ones (all)",
        "m4": {
            "bottom_ik": (364, 456, 456),
            "bottom_fk_all": (4736, 8316, 8316),
            "bottom_fk": (5075, 8920, 8920),
            "bottom_fk_nearest": (1874, 10876, 10876),
            "top_ik": (1457, 1500, 1500),
            "top_ik_full": (1443, 1488, 1488),
            "top_fk_joints": (9783, 190860, 416308),
            "top_fk_all": (113132, 245844, 250988),
            "top_fk": (111094, 244756, 245776),
            "top_fk_nearest": (29680, 316532, 316532),
            "top_fk6": (29666, 316528, 316528),
            "parasitic": (333, 356, 460),
            "ik": (1814, 1964, 1964),
            "fk": (112285, 249676, 249676),
            "fk_nearest": (31051, 318032, 318032),
            "transform": (610, 716, 820),
            "needle_tip": (471, 576, 680),
            "jacobian": (4564, 5008, 5104),
            "singularity": (1655, 2000, 2008),
        },
        "m7": {
            "bottom_ik": (384, 464, 464),
            "bottom_fk_all": (5391, 9636, 9636),
            "bottom_fk": (5740, 10244, 10244),
            "bottom_fk_nearest": (2234, 11316, 11316),
            "top_ik": (1594, 1632, 1632),
            "top_ik_full": (1576, 1616, 1616),
            "top_fk_joints": (10852, 137628, 464132),
            "top_fk_all": (178924, 579700, 579700),
            "top_fk": (176491, 578328, 578328),
            "top_fk_nearest": (96852, 585852, 585852),
            "top_fk6": (96833, 585832, 585832),
            "parasitic": (383, 408, 500),
            "ik": (2008, 2128, 2128),
            "fk": (181112, 584088, 584088),
            "fk_nearest": (98978, 587528, 587528),
            "transform": (671, 772, 864),
            "needle_tip": (505, 604, 700),
            "jacobian": (4764, 5176, 5260),
            "singularity": (1752, 2072, 2076),
        },
    }
}
