"""The thesis's measures on hand-made samples: path length, lateral and tangential stress, EP."""

from __future__ import annotations

import math

import pytest

from shared.measures import RobotMeasures, explored_percent, fleet_fields, mean_sd

DT = 0.05


def test_path_length_sums_the_steps():
    m = RobotMeasures("r1")
    pts = [(0.0, 0.0), (3.0, 4.0), (3.0, 4.0), (6.0, 0.0)]
    for k, (x, y) in enumerate(pts):
        m.add_sample(k * DT, x, y, 0.0, 0.0, 0)
    assert m.path_length_m == pytest.approx(10.0)


def test_lateral_stress_integrates_abs_v_times_w():
    m = RobotMeasures("r1")
    samples = [(0.2, 1.0), (0.4, -0.5), (-0.3, 0.5), (0.0, 2.0)]  # (v, w); the first has no interval
    for k, (v, w) in enumerate(samples):
        m.add_sample(k * DT, 0.0, 0.0, v, w, 0)
    expected = sum(abs(v * w) * DT for v, w in samples[1:])
    assert m.lateral_stress == pytest.approx(expected)
    assert m.lateral_stress == pytest.approx((0.2 + 0.15 + 0.0) * DT)


def test_lateral_stress_follows_the_sample_interval():
    fine, coarse = RobotMeasures("a"), RobotMeasures("b")
    for k in range(21):  # 1 s at 20 Hz
        fine.add_sample(k * 0.05, 0.0, 0.0, 0.3, 1.0, 0)
    for k in range(11):  # 1 s at 10 Hz
        coarse.add_sample(k * 0.1, 0.0, 0.0, 0.3, 1.0, 0)
    assert fine.lateral_stress == pytest.approx(0.3)
    assert coarse.lateral_stress == pytest.approx(0.3)


def test_tangential_stress_sums_abs_speed_changes():
    m = RobotMeasures("r1")
    for k, v in enumerate([0.0, 0.1, 0.3, 0.3, 0.1, -0.2]):
        m.add_sample(k * DT, 0.0, 0.0, v, 0.0, 0)
    assert m.tangential_stress == pytest.approx(0.1 + 0.2 + 0.0 + 0.2 + 0.3)


def test_a_repeated_timestamp_adds_nothing():
    m = RobotMeasures("r1")
    m.add_sample(0.0, 0.0, 0.0, 0.0, 0.0, 0)
    m.add_sample(0.0, 1.0, 0.0, 0.5, 1.0, 0)
    assert (m.path_length_m, m.lateral_stress, m.tangential_stress) == (0.0, 0.0, 0.0)


def test_collisions_are_the_latest_count():
    m = RobotMeasures("r1")
    for k, c in enumerate([0, 1, 1, 3]):
        m.add_sample(k * DT, 0.0, 0.0, 0.0, 0.0, c)
    assert m.collisions == 3


def test_mean_sd_is_population_sd():
    assert mean_sd([]) == (0.0, 0.0)
    m, sd = mean_sd([2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0])
    assert (m, sd) == pytest.approx((5.0, 2.0))


def test_explored_percent():
    assert explored_percent(25, 200) == pytest.approx(12.5)
    assert explored_percent(5, 0) == 0.0


def test_fleet_fields_total_mean_sd_and_per_robot():
    robots = []
    for name, length in (("r1", 3.0), ("r2", 5.0)):
        m = RobotMeasures(name)
        m.add_sample(0.0, 0.0, 0.0, 0.0, 0.0, 0)
        m.add_sample(1.0, length, 0.0, 0.5, 0.2, 1)
        robots.append(m)
    f = fleet_fields(robots)
    assert f["path_length_total_m"] == pytest.approx(8.0)
    assert f["path_length_mean_m"] == pytest.approx(4.0)
    assert f["path_length_sd_m"] == pytest.approx(1.0)
    assert f["lateral_stress_total"] == pytest.approx(2 * 0.1)
    assert f["tangential_stress_total"] == pytest.approx(1.0)
    assert f["collisions_total"] == 2
    assert [r["name"] for r in f["per_robot"]] == ["r1", "r2"]
    keys = {"name", "path_length_m", "lateral_stress", "tangential_stress", "collisions", "collisions_robot",
            "collisions_world"}
    assert set(f["per_robot"][0]) == keys
    assert math.isclose(f["per_robot"][1]["path_length_m"], 5.0)
