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
            "bottom_fk_all": (6950, 12732, 12732),
            "bottom_fk": (7238, 13216, 13216),
            "bottom_fk_nearest": (3514, 15492, 15492),
            "top_ik": (1399, 1444, 5452),
            "top_ik_full": (1386, 1428, 5436),
            "top_fk_joints": (9807, 194404, 417252),
            "top_fk": (10007, 195180, 417260),
            "top_fk_nearest": (4910, 16420, 16788),
            "top_fk6": (4897, 16412, 16780),
            "parasitic": (301, 324, 4268),
            "ik": (1724, 1876, 5740),
            "fk": (17084, 202368, 414576),
            "fk_nearest": (8250, 24168, 27540),
            "transform": (570, 676, 4544),
            "needle_tip": (431, 536, 4404),
            "jacobian": (5217, 5660, 17144),
            "singularity": (1488, 1832, 9440),
        },
        "m7": {
            "bottom_ik": (362, 444, 2052),
            "bottom_fk_all": (5143, 9328, 9328),
            "bottom_fk": (5453, 9840, 9840),
            "bottom_fk_nearest": (2484, 11020, 45084),
            "top_ik": (1527, 1564, 3228),
            "top_ik_full": (1508, 1548, 3212),
            "top_fk_joints": (10811, 150060, 464204),
            "top_fk": (11007, 150724, 464212),
            "top_fk_nearest": (5469, 15584, 17860),
            "top_fk6": (5450, 15572, 17848),
            "parasitic": (356, 380, 2044),
            "ik": (1917, 2036, 3568),
            "fk": (16452, 156896, 411872),
            "fk_nearest": (7932, 20292, 48908),
            "transform": (634, 732, 2336),
            "needle_tip": (466, 564, 2172),
            "jacobian": (5396, 5808, 10516),
            "singularity": (1577, 1896, 4992),
        },
    }
}
