"""``octofleet deploy credentials``: the users file, the .env, the robots' env file and the router config it
writes, in the formats deploy/zenoh-acl/zenohd-secure.json5 and docker-compose.yml expect; and (slow) a real
secure router started with them lets a robot log in and publish its own keys only."""

from __future__ import annotations

import json
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from services import cli
from services.commands.deploy import TEMPLATE, Credentials, robot_names, router_config
from shared.bus.keys import Keys

ROOT = Path(__file__).resolve().parents[3]
ROUTER = ROOT / "tests" / "faults" / "zenoh_router.py"
SERVICE_USERS = ("sim", "server", "evaluator", "dashboard", "monitor")
ROUTER_START_S = 30


def _credentials(out: Path, robots: int, *extra: str) -> int:
    return cli.main(["deploy", "credentials", "--robots", str(robots), "--out", str(out), *extra])


def _env(path: Path) -> dict[str, str]:
    lines = [ln for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]
    return dict(ln.split("=", 1) for ln in lines)


def _users(out: Path) -> dict[str, str]:
    return dict(ln.split(":", 1) for ln in (out / "zenoh-users.txt").read_text().splitlines())


def test_it_writes_the_users_the_env_and_the_robots_env(tmp_path: Path, capsys) -> None:
    out = tmp_path / "secrets"
    assert _credentials(out, 3) == 0
    printed = capsys.readouterr().out
    assert f"docker-compose --env-file {out / '.env'} up --build --scale robot=3" in printed
    assert stat.S_IMODE(out.stat().st_mode) == 0o700
    for name in ("zenoh-users.txt", "zenohd-secure.json5", ".env", "robots.env"):
        assert stat.S_IMODE((out / name).stat().st_mode) == 0o600, name
    users = _users(out)
    assert list(users) == [*SERVICE_USERS, "r1", "r2", "r3"]
    assert len(set(users.values())) == len(users)  # every password its own
    assert all(len(p) >= 32 and p.replace("-", "").replace("_", "").isalnum() for p in users.values())
    env = _env(out / ".env")
    assert env["OCTOFLEET_SECRETS"] == str(out.resolve()) and env["OCTOFLEET_ROBOTS"] == "3"
    assert {u: env[f"OCTOFLEET_{u.upper()}_PASSWORD"] for u in SERVICE_USERS} == {
        u: users[u] for u in SERVICE_USERS}
    assert not any(users[r] in (out / ".env").read_text() for r in ("r1", "r2", "r3"))
    assert _env(out / "robots.env") == {f"OCTOFLEET_ZENOH_PASSWORD_R{k}": users[f"r{k}"] for k in (1, 2, 3)}


def test_each_robot_may_publish_only_its_own_keys(tmp_path: Path) -> None:
    import zenoh

    out = tmp_path / "s"
    assert _credentials(out, 5) == 0
    conf = zenoh.Config.from_file(str(out / "zenohd-secure.json5"))
    acl = json.loads(conf.get_json("access_control"))
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    for name in robot_names(5):
        assert rules[name]["key_exprs"] == [f"octofleet/*/robot/{name}/**", f"octofleet/*/alive/robot/{name}"]
        assert rules[name]["messages"] == ["put", "liveliness_token"] and rules[name]["flows"] == ["ingress"]
        assert {"rules": [name], "subjects": [name]} in [
            {k: p[k] for k in ("rules", "subjects")} for p in acl["policies"]]
    subjects = {s["id"]: s["usernames"] for s in acl["subjects"]}
    assert subjects["fleet"] == [*SERVICE_USERS[:4], *robot_names(5), "monitor"]  # the template's order
    assert all(subjects[r] == [r] for r in robot_names(5))
    password = json.loads(conf.get_json("transport/auth/usrpwd/password"))
    assert password != "change-me" and len(password) >= 32
    dictionary = json.loads(conf.get_json("transport/auth/usrpwd/dictionary_file"))
    assert dictionary == "/etc/octofleet/zenoh-users.txt"


def test_four_robots_give_the_template_itself(tmp_path: Path) -> None:
    """With the template's own robots (r1..r4) the written config is the template (its password aside)."""
    import zenoh

    template = TEMPLATE.read_text()
    written = router_config(template, Credentials({}, robot_names(4), router_password="change-me"))
    assert str(zenoh.Config.from_json5(written)) == str(zenoh.Config.from_json5(template))
    fewer = router_config(template, Credentials({}, robot_names(2), router_password="change-me"))
    assert str(zenoh.Config.from_json5(fewer)) != str(zenoh.Config.from_json5(template))


def test_existing_files_are_kept_unless_forced(tmp_path: Path, capsys) -> None:
    out = tmp_path / "s"
    assert _credentials(out, 2) == 0
    before = _users(out)
    capsys.readouterr()
    assert _credentials(out, 2) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already exist" in err[0] and "--force" in err[0]
    assert _users(out) == before
    assert _credentials(out, 3, "--force") == 0
    after = _users(out)
    assert "r3" in after and after["sim"] != before["sim"]


@pytest.mark.parametrize("robots", [0, -1, 100])
def test_a_bad_robot_count_exits_2(tmp_path: Path, robots: int, capsys) -> None:
    assert _credentials(tmp_path / "s", robots) == 2
    assert "--robots must be in 1..99" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_a_missing_template_exits_2(tmp_path: Path, capsys) -> None:
    assert _credentials(tmp_path / "s", 1, "--template", str(tmp_path / "nope.json5")) == 2
    assert "nope.json5" in capsys.readouterr().err


@pytest.mark.slow
def test_a_secure_router_with_the_credentials_admits_a_robot_to_its_keys(tmp_path: Path, monkeypatch) -> None:
    """The router of eclipse-zenoh's Python package (tests/faults/zenoh_router.py) runs the written config
    and users file: r2 logs in and publishes its state, not r1's nor goals; a wrong password or a robot the
    credentials do not name cannot open a session; the robot command's own bus logs in from robots.env."""
    import zenoh

    from services.bus.zenoh_bus import ZenohBus, free_tcp_port
    from services.process import bus_settings

    from ...faults.test_access_control import GOALS, Monitor, _attempt, _config, _state
    from ..fleet_helpers import kill_group, wait_for

    out = tmp_path / "secrets"
    assert _credentials(out, 2) == 0
    users = _users(out)
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    log = tmp_path / "router.out"
    proc = subprocess.Popen(
        [sys.executable, str(ROUTER), "--config", str(out / "zenohd-secure.json5"), "--listen", endpoint,
         "--set", f"transport/auth/usrpwd/dictionary_file={json.dumps(str(out / 'zenoh-users.txt'))}"],
        stdout=log.open("w"), stderr=(tmp_path / "router.err").open("w"), start_new_session=True)
    try:
        wait_for("the router", lambda: "ready" in log.read_text() or proc.poll() is not None, ROUTER_START_S)
        assert proc.poll() is None, (tmp_path / "router.err").read_text()
        k = Keys("creds")
        with zenoh.open(_config(endpoint, "monitor", users["monitor"])) as session:
            monitor = Monitor(session)
            time.sleep(0.5)  # the subscription reaches the router
            own = (k.robot_state("r2"), _state("r2"))
            got = _attempt(endpoint, monitor, "r2", users["r2"],
                           [(k.robot_state("r1"), _state("r1")), (k.server_goals, GOALS)], own)
            assert got == {"open": True, k.robot_state("r1"): False, k.server_goals: False}
            assert _attempt(endpoint, monitor, "r2", users["r1"], [], None) == {"open": False}
            assert _attempt(endpoint, monitor, "r3", users["r2"], [], None) == {"open": False}
            for key, value in _env(out / "robots.env").items():
                monkeypatch.setenv(key, value)
            monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD", raising=False)
            flags = ["--zenoh-user", "{name}", "--mode", "client", "--connect", endpoint]
            args = cli.build_parser().parse_args(["robot", "--name", "r1", *flags])
            with ZenohBus(bus_settings(args, "r1")) as bus:
                payload = _state("r1")

                def seen() -> bool:
                    bus.put(k.robot_state("r1"), payload)
                    time.sleep(0.2)
                    return monitor.got(k.robot_state("r1"), payload)

                wait_for("r1's state through the secure router", seen, 20)
    finally:
        kill_group(proc)
