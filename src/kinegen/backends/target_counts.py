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
            "bottom_ik": (338, 428, 428),
            "bottom_fk_all": (7151, 12952, 12952),
            "bottom_fk": (7438, 13436, 13436),
            "bottom_fk_nearest": (3526, 15696, 15696),
            "top_ik": (1403, 1448, 1448),
            "top_ik_full": (1390, 1432, 1432),
            "top_fk_joints": (9815, 194408, 417248),
            "top_fk_all": (129614, 276572, 276572),
            "top_fk": (127578, 274824, 274824),
            "top_fk_nearest": (89764, 284748, 284748),
            "top_fk6": (89750, 284732, 284732),
            "parasitic": (301, 324, 4272),
            "ik": (1733, 1884, 1884),
            "fk": (130496, 282284, 282284),
            "fk_nearest": (91928, 290456, 290456),
            "transform": (570, 676, 4544),
            "needle_tip": (431, 536, 4404),
            "jacobian": (4594, 5040, 16520),
            "singularity": (1520, 1864, 9472),
        },
        "m7": {
            "bottom_ik": (366, 448, 448),
            "bottom_fk_all": (5491, 9812, 9812),
            "bottom_fk": (5802, 10328, 10328),
            "bottom_fk_nearest": (2531, 11484, 11484),
            "top_ik": (1536, 1576, 1576),
            "top_ik_full": (1516, 1556, 1556),
            "top_fk_joints": (10780, 134792, 464180),
            "top_fk_all": (222960, 477352, 477352),
            "top_fk": (220527, 475980, 475980),
            "top_fk_nearest": (108890, 482972, 482972),
            "top_fk6": (108872, 482952, 482952),
            "parasitic": (356, 380, 2044),
            "ik": (1931, 2048, 2048),
            "fk": (224780, 481432, 481432),
            "fk_nearest": (111279, 484724, 484724),
            "transform": (634, 732, 2336),
            "needle_tip": (467, 564, 2172),
            "jacobian": (4823, 5232, 9944),
            "singularity": (1609, 1928, 5028),
        },
    }
}
