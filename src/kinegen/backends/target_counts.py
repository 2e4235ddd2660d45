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
            "bottom_fk_all": (4860, 8516, 8516),
            "bottom_fk": (5199, 9120, 9120),
            "bottom_fk_nearest": (1885, 11076, 11076),
            "top_ik": (1457, 1500, 1500),
            "top_ik_full": (1443, 1488, 1488),
            "top_fk_joints": (9783, 190860, 416308),
            "top_fk_all": (129912, 276896, 276896),
            "top_fk": (127870, 275200, 275200),
            "top_fk_nearest": (30446, 323096, 323096),
            "top_fk6": (30433, 323088, 323088),
            "parasitic": (333, 356, 460),
            "ik": (1814, 1964, 1964),
            "fk": (128512, 280492, 280492),
            "fk_nearest": (31818, 324592, 324592),
            "transform": (610, 716, 820),
            "needle_tip": (471, 576, 680),
            "jacobian": (4564, 5008, 5104),
            "singularity": (1655, 2000, 2008),
        },
        "m7": {
            "bottom_ik": (384, 464, 464),
            "bottom_fk_all": (5478, 9788, 9788),
            "bottom_fk": (5827, 10396, 10396),
            "bottom_fk_nearest": (2244, 11468, 11468),
            "top_ik": (1594, 1632, 1632),
            "top_ik_full": (1576, 1616, 1616),
            "top_fk_joints": (10852, 137628, 464132),
            "top_fk_all": (222877, 460280, 460280),
            "top_fk": (220444, 458912, 458912),
            "top_fk_nearest": (108873, 466012, 466012),
            "top_fk6": (108855, 465992, 465992),
            "parasitic": (383, 408, 500),
            "ik": (2008, 2128, 2128),
            "fk": (224720, 464224, 464224),
            "fk_nearest": (110973, 472988, 472988),
            "transform": (671, 772, 864),
            "needle_tip": (505, 604, 700),
            "jacobian": (4764, 5176, 5260),
            "singularity": (1752, 2072, 2076),
        },
    }
}
