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
            "bottom_ik": (332, 424, 4364),
            "bottom_fk_all": (7151, 12952, 12952),
            "bottom_fk": (7438, 13436, 13436),
            "bottom_fk_nearest": (3526, 15696, 15696),
            "top_ik": (1399, 1444, 5452),
            "top_ik_full": (1386, 1428, 5436),
            "top_fk_joints": (9815, 194408, 417248),
            "top_fk_all": (205014, 410920, 410920),
            "top_fk": (202333, 409176, 409176),
            "top_fk_nearest": (163556, 419936, 419936),
            "top_fk6": (163542, 419920, 419920),
            "parasitic": (301, 324, 4272),
            "ik": (1724, 1876, 5740),
            "fk": (202247, 416340, 416340),
            "fk_nearest": (163213, 422336, 422336),
            "transform": (570, 676, 4544),
            "needle_tip": (431, 536, 4404),
            "jacobian": (5251, 5696, 17176),
            "singularity": (1520, 1864, 9472),
        },
        "m7": {
            "bottom_ik": (360, 444, 2048),
            "bottom_fk_all": (5491, 9812, 9812),
            "bottom_fk": (5802, 10328, 10328),
            "bottom_fk_nearest": (2531, 11484, 11484),
            "top_ik": (1524, 1564, 3228),
            "top_ik_full": (1507, 1544, 3208),
            "top_fk_joints": (10780, 134792, 464180),
            "top_fk_all": (222960, 477352, 477352),
            "top_fk": (219882, 475332, 475332),
            "top_fk_nearest": (144307, 482716, 482716),
            "top_fk6": (144288, 482700, 482700),
            "parasitic": (356, 380, 2044),
            "ik": (1915, 2032, 3568),
            "fk": (224122, 480764, 480764),
            "fk_nearest": (146445, 484472, 484472),
            "transform": (634, 732, 2336),
            "needle_tip": (467, 564, 2172),
            "jacobian": (5428, 5840, 10548),
            "singularity": (1609, 1928, 5028),
        },
    }
}
