"""Service settings: file, then environment, then flags; unknown fields and NaN are errors."""

from __future__ import annotations

import json

import pytest

from services.robot.settings import RobotSettings
from shared.settings import SettingsError


def test_defaults_load_with_no_sources():
    s = RobotSettings.load(env={})
    assert s.name == "r1"
    assert s.control_hz == 20.0


def test_file_then_env_then_flags(tmp_path):
    f = tmp_path / "robot.yaml"
    f.write_text("name: from-file\nseed: 7\nmax_speed_mps: 0.3\ncontrol_hz: 10\n")
    env = {"OCTOFLEET_ROBOT_SEED": "8", "OCTOFLEET_ROBOT_MAX_SPEED_MPS": "0.35", "OCTOFLEET_OTHER_SEED": "99"}
    s = RobotSettings.load(f, env=env, max_speed_mps=0.25, name=None)
    assert s.name == "from-file"  # only in the file (the None flag is ignored)
    assert s.control_hz == 10.0  # only in the file
    assert s.seed == 8  # env beats file
    assert s.max_speed_mps == 0.25  # flag beats env


def test_json_file(tmp_path):
    f = tmp_path / "robot.json"
    f.write_text(json.dumps({"name": "j1", "state_hz": 2.5}))
    s = RobotSettings.load(f, env={})
    assert (s.name, s.state_hz) == ("j1", 2.5)


def test_env_values_that_are_not_json_stay_strings():
    s = RobotSettings.load(env={"OCTOFLEET_ROBOT_NAME": "r7", "OCTOFLEET_ROBOT_STRATEGY": "oens-independent"})
    assert s.name == "r7"
    assert s.strategy == "oens-independent"


def test_unknown_field_in_a_file_is_an_error(tmp_path):
    f = tmp_path / "robot.yaml"
    f.write_text("name: r1\nmax_sped_mps: 0.3\n")
    with pytest.raises(SettingsError, match="max_sped_mps"):
        RobotSettings.load(f, env={})


def test_unknown_flag_is_an_error():
    with pytest.raises(SettingsError, match="bogus"):
        RobotSettings.load(env={}, bogus=1)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_numbers_are_rejected(bad):
    with pytest.raises(SettingsError, match="max_speed_mps"):
        RobotSettings.load(env={}, max_speed_mps=bad)


def test_nan_from_the_environment_is_rejected():
    with pytest.raises(SettingsError, match="server_timeout_s"):
        RobotSettings.load(env={"OCTOFLEET_ROBOT_SERVER_TIMEOUT_S": "NaN"})


def test_range_violations_name_the_field():
    with pytest.raises(SettingsError, match="control_hz"):
        RobotSettings.load(env={}, control_hz=0)
    with pytest.raises(SettingsError, match="name"):
        RobotSettings.load(env={}, name="Bad Name")


def test_bad_files(tmp_path):
    with pytest.raises(SettingsError, match="cannot read"):
        RobotSettings.load(tmp_path / "missing.yaml", env={})
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(SettingsError, match="not valid YAML"):
        RobotSettings.load(bad, env={})
    listy = tmp_path / "list.yaml"
    listy.write_text("- a\n- b\n")
    with pytest.raises(SettingsError, match="mapping"):
        RobotSettings.load(listy, env={})
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert RobotSettings.load(empty, env={}).name == "r1"


def test_settings_are_frozen():
    s = RobotSettings.load(env={})
    with pytest.raises(Exception):  # noqa: B017 - pydantic raises its ValidationError
        s.seed = 3
