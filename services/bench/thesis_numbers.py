"""The thesis's own Tables 5.1-5.3 (mean, SD), to print beside ours. Keys: (strategy, robots)."""

from __future__ import annotations

TABLE_5_1 = {
    ("explore-lite", 1): {
        "explored_percent": (94.28, 1.82),
        "time_to_explore_s": (1377.39, 414.60),
        "path_length_total_m": (10.27, 2.44),
        "lateral_stress_total": (2.54, 0.51),
        "tangential_stress_total": (394.51, 153.27),
    },
    ("oens", 1): {
        "explored_percent": (94.49, 0.94),
        "time_to_explore_s": (855.02, 51.03),
        "path_length_total_m": (6.45, 0.43),
        "lateral_stress_total": (0.06, 0.01),
        "tangential_stress_total": (96.04, 6.69),
    },
}
TABLE_5_2 = {
    ("oens", 1): {
        "explored_percent": (98.21, 1.70),
        "time_to_explore_s": (1294.84, 169.46),
        "path_length_total_m": (40.29, 4.80),
        "lateral_stress_total": (0.29, 0.03),
        "tangential_stress_total": (250.39, 81.21),
    },
    ("oens", 2): {
        "explored_percent": (96.92, 2.71),
        "time_to_explore_s": (672.62, 72.49),
        "path_length_total_m": (29.97, 3.72),
        "lateral_stress_total": (0.44, 0.19),
        "tangential_stress_total": (209.91, 65.30),
    },
    ("oens", 3): {
        "explored_percent": (99.17, 0.24),
        "time_to_explore_s": (807.66, 91.26),
        "path_length_total_m": (36.60, 4.49),
        "lateral_stress_total": (0.82, 0.63),
        "tangential_stress_total": (326.63, 70.89),
    },
}
TABLE_5_3 = {
    ("oens", 1): {
        "path_length_per_robot_m": (40.29, 4.80),
        "lateral_stress_per_robot": (0.29, 0.03),
        "tangential_stress_per_robot": (250.39, 81.20),
    },
    ("oens", 2): {
        "path_length_per_robot_m": (14.98, 1.86),
        "lateral_stress_per_robot": (0.22, 0.09),
        "tangential_stress_per_robot": (104.95, 32.65),
    },
    ("oens", 3): {
        "path_length_per_robot_m": (12.20, 1.50),
        "lateral_stress_per_robot": (0.27, 0.21),
        "tangential_stress_per_robot": (108.88, 23.63),
    },
}
