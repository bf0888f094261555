"""The fleet's commands validate their flags before starting anything: bad input exits 2 with one clear
line; good input reaches the process's main(config) with typed settings."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

from services import cli
from services.commands.robot import hostname_robot_name

MAINS = ["services.sim.main", "services.robot.main", "services.server.main", "services.evaluator.main",
         "services.launcher.main"]
COMMANDS = [f"services.commands.{c}" for c in ("sim", "robot", "server", "evaluator", "up")]


@pytest.fixture
def started(monkeypatch: pytest.MonkeyPatch) -> list:
    """Replace every process main() by a recorder, so no test starts a real process."""
    calls: list = []
    for name in MAINS:
        module = importlib.import_module(name)
        monkeypatch.setattr(module, "main", lambda config, _calls=calls: _calls.append(config) or 0)
    for name in COMMANDS:
        monkeypatch.setattr(importlib.import_module(name), "setup_logging", lambda: None)
    return calls


def _exit_code(argv: list[str]) -> int:
    try:
        return cli.main(argv)
    except SystemExit as exc:  # argparse's own errors
        return int(exc.code)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["sim", "--rtf", "-1"], "rtf"),
        (["sim", "--world", "no-such-world"], "no-such-world"),
        (["sim", "--wait-robots", "-2"], "--wait-robots"),
        (["sim", "--config", "/no/such/file.yaml"], "file.yaml"),
        (["robot", "--name", "Bad!"], "name"),
        (["robot", "--strategy", "nope"], "nope"),
        (["robot", "--connect", "nonsense"], "endpoints"),
        (["server", "--fleet", "UPPER"], "fleet"),
        (["server", "--cycle-hz", "0"], "cycle_hz"),
        (["server", "--world", "no-such-world"], "no-such-world"),
        (["evaluator", "--lease-s", "0"], "lease_s"),
        (["up", "--world", "no-such-world"], "no-such-world"),
        (["up", "--world", "thesis-single", "--robots", "9"], "starts"),
        (["up", "--world", "thesis-single", "--rtf", "nan"], "--rtf"),
        (["up", "--world", "thesis-single", "--max-sim-s", "-5"], "--max-sim-s"),
        (["health", "--service", "sim", "--name", "r1"], "--name"),
    ],
)
def test_bad_flags_exit_2(argv: list[str], needle: str, started: list, capsys) -> None:
    assert _exit_code(argv) == 2
    assert needle in capsys.readouterr().err
    assert started == []


def test_argparse_errors_exit_2(started: list) -> None:
    assert _exit_code(["robot", "--control-hz", "fast"]) == 2
    assert _exit_code(["sim", "--wait-for", "nobody"]) == 2
    assert _exit_code(["health"]) == 2


def test_server_area_is_the_world_box_unless_given(started: list) -> None:
    assert cli.main(["server", "--world", "thesis-single", "--fleet", "f1"]) == 0
    s = started[-1].settings
    assert (s.fleet, s.area_min, s.area_max) == ("f1", (-2.5, -2.5, 0.0), (2.5, 2.5, 0.5))
    argv = ["server", "--world", "thesis-single", "--area-min", "0", "0", "0", "--area-max", "1", "1", "1"]
    assert cli.main(argv) == 0
    assert (started[-1].settings.area_min, started[-1].settings.area_max) == ((0, 0, 0), (1, 1, 1))


def test_settings_layers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, started: list) -> None:
    conf = tmp_path / "robot.yaml"
    conf.write_text("control_hz: 10\nstate_hz: 2\nname: from-file\n")
    monkeypatch.setenv("OCTOFLEET_ROBOT_STATE_HZ", "4")
    assert cli.main(["robot", "--config", str(conf), "--name", "r7", "--lease-s", "3"]) == 0
    cfg = started[-1]
    assert (cfg.settings.name, cfg.settings.control_hz, cfg.settings.state_hz) == ("r7", 10.0, 4.0)
    assert cfg.bus.lease_s == 3.0 and cfg.bus.listen == ("tcp/127.0.0.1:0",) and cfg.bus.mode == "peer"


def test_client_mode_listens_nowhere_by_default(started: list) -> None:
    assert cli.main(["evaluator", "--mode", "client", "--connect", "tcp/10.0.0.1:7447"]) == 0
    assert started[-1].bus.listen == () and started[-1].bus.connect == ("tcp/10.0.0.1:7447",)


def test_sim_waits_for_what_up_asks(started: list) -> None:
    argv = ["sim", "--wait-robots", "3", "--wait-for", "server", "--wait-for", "evaluator", "--rtf", "4"]
    assert cli.main(argv) == 0
    cfg = started[-1]
    assert (cfg.wait_robots, cfg.wait_services, cfg.settings.rtf) == (3, ("server", "evaluator"), 4.0)


def test_up_config(started: list) -> None:
    assert cli.main(["up", "--world", "thesis-multi", "--robots", "2", "--no-dashboard"]) == 0
    cfg = started[-1]
    assert (cfg.world_name, cfg.robots, cfg.dashboard, cfg.rtf, cfg.coordinator) == (
        "thesis-multi", 2, False, 4.0, "voronoi"
    )


@pytest.mark.parametrize(
    ("host", "name"), [("3f2a9c1b7d4e", "3f2a9c1b7d4e"), ("Robot_7.lan", "robot_7"), ("--", "robot")]
)
def test_hostname_robot_name(host: str, name: str) -> None:
    assert hostname_robot_name(host) == name


def test_a_replica_robot_is_named_after_its_number_and_logs_in_as_it(started: list, monkeypatch) -> None:
    import services.commands.robot as robot_command

    monkeypatch.setattr(robot_command, "replica_number", lambda: 3)
    monkeypatch.setenv("OCTOFLEET_ZENOH_PASSWORD_R3", "pw-r3")
    monkeypatch.setenv("OCTOFLEET_ZENOH_PASSWORD_R2", "pw-r2")
    monkeypatch.setenv("OCTOFLEET_ZENOH_PASSWORD", "pw-shared")
    argv = ["robot", "--name-from-replica", "--zenoh-user", "{name}", "--mode", "client", "--connect",
            "tcp/router:7447"]
    assert cli.main(argv) == 0
    cfg = started[-1]
    assert cfg.settings.name == "r3" and (cfg.bus.user, cfg.bus.password) == ("r3", "pw-r3")
    monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD_R3")
    assert cli.main(argv) == 0  # no password of its own: the shared variable
    assert (started[-1].bus.user, started[-1].bus.password) == ("r3", "pw-shared")


def test_replica_name_errors_exit_2(started: list, monkeypatch, capsys) -> None:
    import services.commands.robot as robot_command
    from services.replica import ReplicaError

    def no_compose() -> int:
        raise ReplicaError("10.0.0.5 resolves to no name")

    monkeypatch.setattr(robot_command, "replica_number", no_compose)
    assert _exit_code(["robot", "--name-from-replica"]) == 2
    assert "--name-from-replica: 10.0.0.5 resolves to no name" in capsys.readouterr().err
    monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD", raising=False)
    monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD_R1", raising=False)
    assert _exit_code(["robot", "--name", "r1", "--zenoh-user", "{name}"]) == 2
    assert "OCTOFLEET_ZENOH_PASSWORD_R1" in capsys.readouterr().err
    assert _exit_code(["robot", "--name-from-replica", "--name-from-hostname"]) == 2
    assert started == []


def test_health_of_a_replica_robot_looks_for_its_name(monkeypatch) -> None:
    import services.commands.robot as robot_command
    from services.commands.health import liveliness_key
    from shared.bus.keys import Keys

    monkeypatch.setattr(robot_command, "replica_number", lambda: 2)
    args = cli.build_parser().parse_args(["health", "--service", "robot", "--name-from-replica"])
    name = args.name or robot_command.derived_robot_name(args)
    assert name == "r2" and liveliness_key(Keys("demo"), "robot", name) == Keys("demo").alive_robot("r2")
