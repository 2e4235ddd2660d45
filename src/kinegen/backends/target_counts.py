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
            "bottom_fk_all": (7151, 12952, 12952),
            "bottom_fk": (7489, 13556, 13556),
            "bottom_fk_nearest": (3526, 15692, 15692),
            "top_ik": (1457, 1500, 1500),
            "top_ik_full": (1443, 1488, 1488),
            "top_fk_joints": (9783, 190860, 416308),
            "top_fk_all": (129912, 276896, 276896),
            "top_fk": (127870, 275200, 275200),
            "top_fk_nearest": (30446, 323096, 323096),
            "top_fk6": (30433, 323088, 323088),
            "parasitic": (327, 348, 4296),
            "ik": (1814, 1964, 1964),
            "fk": (130827, 282712, 282712),
            "fk_nearest": (33461, 325604, 325604),
            "transform": (594, 700, 4568),
            "needle_tip": (455, 560, 4428),
            "jacobian": (4537, 4984, 16464),
            "singularity": (1624, 1968, 9576),
        },
        "m7": {
            "bottom_ik": (384, 464, 464),
            "bottom_fk_all": (5491, 9812, 9812),
            "bottom_fk": (5836, 10412, 10412),
            "bottom_fk_nearest": (2531, 11484, 11484),
            "top_ik": (1594, 1632, 1632),
            "top_ik_full": (1576, 1616, 1616),
            "top_fk_joints": (10852, 137628, 464132),
            "top_fk_all": (222877, 460280, 460280),
            "top_fk": (220444, 458912, 458912),
            "top_fk_nearest": (108873, 466012, 466012),
            "top_fk6": (108855, 465992, 465992),
            "parasitic": (372, 396, 2060),
            "ik": (2008, 2128, 2128),
            "fk": (224729, 464232, 464232),
            "fk_nearest": (111261, 472976, 472976),
            "transform": (655, 756, 2360),
            "needle_tip": (489, 588, 2192),
            "jacobian": (4733, 5144, 9852),
            "singularity": (1721, 2040, 5140),
        },
    }
}
