"""The fleet key scheme."""

import pytest

from shared.bus.keyexpr import key_expr_matches, validate_key, validate_key_expr
from shared.bus.keys import Keys, is_valid_name, key_kind, robot_name_from_key


def test_keys_layout():
    k = Keys("f1")
    assert k.robot_state("r1") == "octofleet/f1/robot/r1/state"
    assert k.robot_cloud("r1") == "octofleet/f1/robot/r1/cloud"
    assert k.robot_unreachable("r1") == "octofleet/f1/robot/r1/unreachable"
    assert k.robot_cmd_vel("r1") == "octofleet/f1/robot/r1/cmd_vel"
    assert k.robot_join("r1") == "octofleet/f1/robot/r1/join"
    assert k.sim_depth("r1") == "octofleet/f1/sim/r1/depth"
    assert k.sim_odom("r1") == "octofleet/f1/sim/r1/odom"
    assert k.sim_slam("r1") == "octofleet/f1/sim/r1/slam"
    assert k.sim_clock == "octofleet/f1/sim/clock"
    assert k.sim_truth == "octofleet/f1/sim/truth"
    assert k.sim_join == "octofleet/f1/sim/join"
    assert k.sim_status == "octofleet/f1/sim/status"
    assert k.server_goals == "octofleet/f1/server/goals"
    assert k.server_status == "octofleet/f1/server/status"
    assert k.server_map_bt == "octofleet/f1/server/map.bt"
    assert k.server_map2d == "octofleet/f1/server/map2d"
    assert k.ops_boundary == "octofleet/f1/ops/boundary"
    assert k.ops_goal("r1") == "octofleet/f1/ops/goal/r1"
    assert k.evaluator_metrics == "octofleet/f1/evaluator/metrics"
    assert k.evaluator_status == "octofleet/f1/evaluator/status"
    assert k.alive_robot("r1") == "octofleet/f1/alive/robot/r1"
    assert k.alive_server == "octofleet/f1/alive/server"
    assert k.alive_sim == "octofleet/f1/alive/sim"
    assert k.alive_evaluator == "octofleet/f1/alive/evaluator"
    assert k.alive_dashboard == "octofleet/f1/alive/dashboard"


def test_every_key_is_valid_and_wildcards_match():
    k = Keys("f1")
    for name in dir(k):
        if name.startswith("_") or name in ("fleet", "prefix", "relative"):
            continue
        attr = getattr(k, name)
        validate_key_expr(attr("r1") if callable(attr) else attr)
    assert key_expr_matches(k.robot_state("*"), k.robot_state("r2"))
    assert not key_expr_matches(k.robot_state("*"), k.robot_cloud("r2"))
    assert key_expr_matches(k.alive_robot("*"), k.alive_robot("r2"))
    assert key_expr_matches(k.all, k.sim_clock)
    assert not key_expr_matches(Keys("f2").all, k.sim_clock)
    validate_key(k.server_map_bt)
    validate_key(k.server_map2d)


@pytest.mark.parametrize("bad", ["", "R1", "-r", "_r", "r 1", "r/1", "a" * 33, "r*", None, 5])
def test_bad_names_rejected(bad):
    assert not is_valid_name(bad)
    with pytest.raises(ValueError):
        Keys("f").robot_state(bad)
    with pytest.raises(ValueError):
        Keys(bad)


def test_good_names():
    for good in ["r1", "0", "a" * 32, "robot_1-b"]:
        assert Keys(good).robot_state(good)


def test_robot_name_from_key():
    k = Keys("f1")
    assert robot_name_from_key(k.robot_state("r1")) == "r1"
    assert robot_name_from_key(k.sim_depth("r7")) == "r7"
    assert robot_name_from_key(k.ops_goal("bob")) == "bob"
    assert robot_name_from_key(k.alive_robot("x_1")) == "x_1"
    assert robot_name_from_key(k.sim_clock) is None
    assert robot_name_from_key(k.server_goals) is None
    assert robot_name_from_key(k.alive_server) is None
    assert robot_name_from_key("other/f1/robot/r1/state") is None
    assert robot_name_from_key(k.robot_state("*")) is None


def test_key_kind_and_relative():
    k = Keys("f1")
    assert key_kind(k.robot_state("r1")) == "octofleet/*/robot/*/state"
    assert key_kind(k.ops_goal("r1")) == "octofleet/*/ops/goal/*"
    assert key_kind(k.server_goals) == "octofleet/*/server/goals"
    assert key_kind("x/y") == "x/y"
    assert k.relative(k.sim_clock) == "sim/clock"
    assert k.relative("octofleet/f2/sim/clock") is None
