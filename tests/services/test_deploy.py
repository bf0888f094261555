"""deploy/ and the compose files: both are valid (Debian's docker-compose, no engine needed), every service's
command and health check is a real ``octofleet`` command line, docker-compose.yml runs the access-controlled
router with the credentials ``octofleet deploy credentials`` writes (and refuses to start without them), and
docker-compose.open.yml is the same fleet without logins."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from services import cli
from services.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
SERVICES = {"router", "sim", "server", "evaluator", "dashboard", "robot"}
LOGINS = ("sim", "server", "evaluator", "dashboard")  # the services that log in as themselves
ROBOTS = 3
FILES = {"secure": "docker-compose.yml", "open": "docker-compose.open.yml"}


def _compose_config(file: str, env_file: Path | None = None) -> subprocess.CompletedProcess:
    exe = shutil.which("docker-compose")
    if exe is None:
        pytest.skip("docker-compose is not installed (Debian package docker-compose)")
    extra = [] if env_file is None else ["--env-file", str(env_file)]
    return subprocess.run([exe, "-f", str(ROOT / file), *extra, "config"], capture_output=True, text=True,
                          timeout=60, cwd=ROOT, env={"PATH": "/usr/bin:/bin"})


@pytest.fixture(scope="module")
def secrets(tmp_path_factory) -> Path:
    """The folder ``octofleet deploy credentials --robots 3`` wrote."""
    out = tmp_path_factory.mktemp("deploy") / "secrets"
    assert cli.main(["deploy", "credentials", "--robots", str(ROBOTS), "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def users(secrets: Path) -> dict[str, str]:
    """The router's users file: user -> password."""
    return dict(line.split(":", 1) for line in (secrets / "zenoh-users.txt").read_text().splitlines())


@pytest.fixture(scope="module")
def configs(secrets: Path) -> dict[str, dict]:
    """The resolved compose configurations (``docker-compose config``), the secure one with the .env."""
    out = {}
    for kind, file in FILES.items():
        res = _compose_config(file, secrets / ".env" if kind == "secure" else None)
        assert res.returncode == 0, res.stderr
        out[kind] = yaml.safe_load(res.stdout)
    return out


def _parses(argv: list[str]) -> None:
    assert argv[0] == "octofleet", argv
    args = build_parser().parse_args(argv[1:])
    assert callable(args.func)


def _flag(argv: list[str], flag: str) -> str | None:
    return argv[argv.index(flag) + 1] if flag in argv else None


@pytest.mark.parametrize("kind", FILES)
def test_compose_has_every_service(configs: dict, kind: str) -> None:
    assert set(configs[kind]["services"]) == SERVICES


@pytest.mark.parametrize("kind", FILES)
@pytest.mark.parametrize("name", sorted(SERVICES - {"router"}))
def test_service_command_exists(configs: dict, kind: str, name: str) -> None:
    svc = configs[kind]["services"][name]
    _parses(svc["command"])
    test = svc["healthcheck"]["test"]
    assert test[0] == "CMD"
    _parses(test[1:])


def test_the_secure_file_does_not_start_without_credentials() -> None:
    res = _compose_config(FILES["secure"])
    assert res.returncode != 0
    assert "octofleet deploy credentials" in res.stderr


@pytest.mark.parametrize("name", LOGINS)
def test_every_service_logs_in_with_its_own_password(configs: dict, users: dict, name: str) -> None:
    svc = configs["secure"]["services"][name]
    assert _flag(svc["command"], "--zenoh-user") == name
    assert _flag(svc["healthcheck"]["test"], "--zenoh-user") == name
    assert svc["environment"]["OCTOFLEET_ZENOH_PASSWORD"] == users[name]
    assert svc["command"][svc["command"].index("--connect") + 1] == "tcp/router:7447"


def test_scaled_robots_are_named_after_their_replica_and_log_in_as_it(configs: dict, users: dict) -> None:
    robot = configs["secure"]["services"]["robot"]
    assert "container_name" not in robot and "ports" not in robot
    for argv in (robot["command"], robot["healthcheck"]["test"]):
        assert "--name-from-replica" in argv and _flag(argv, "--zenoh-user") == "{name}"
    # Each replica rK finds its password under its own name; no robot gets a service's password.
    own = {f"OCTOFLEET_ZENOH_PASSWORD_R{k}": users[f"r{k}"] for k in range(1, ROBOTS + 1)}
    assert robot["environment"] == own


def test_the_router_runs_the_written_config_and_users(configs: dict, secrets: Path) -> None:
    import zenoh

    router = configs["secure"]["services"]["router"]
    conf = zenoh.Config.from_file(str(secrets / "zenohd-secure.json5"))
    dictionary = conf.get_json("transport/auth/usrpwd/dictionary_file").strip('"')
    assert set(router["volumes"]) == {
        f"{secrets / 'zenohd-secure.json5'}:/etc/zenoh/zenohd.json5:ro",
        f"{secrets / 'zenoh-users.txt'}:{dictionary}:ro",
    }
    assert router["command"] == ["-c", "/etc/zenoh/zenohd.json5"]


def test_the_open_file_is_the_secure_fleet_without_logins(configs: dict) -> None:
    secure, open_ = configs["secure"]["services"], configs["open"]["services"]
    router = open_["router"]
    assert router["volumes"] == [f"{ROOT / 'deploy' / 'zenohd.json5'}:/etc/zenoh/zenohd.json5:ro"]
    text = (ROOT / "deploy" / "zenohd.json5").read_text()
    assert 'mode: "router"' in text and "7447" in text and "access_control" not in text
    for name in SERVICES - {"router"}:
        for path in (("command",), ("healthcheck", "test")):
            a, b = secure[name], open_[name]
            for key in path:
                a, b = a[key], b[key]
            login = a.index("--zenoh-user")
            without = a[:login] + a[login + 2 :]
            assert b == [("--name-from-hostname" if x == "--name-from-replica" else x) for x in without], name
        assert not any("PASSWORD" in k for k in open_[name].get("environment", {})), name
    assert "--name-from-hostname" in open_["robot"]["command"]


def test_dockerfile_installs_the_project() -> None:
    text = (ROOT / "deploy" / "Dockerfile").read_text()
    assert text.startswith("#") and "FROM python:3.11-slim" in text
    for pkg in ("libgl1", "libegl1", "libusb-1.0-0", "libgomp1"):
        assert pkg in text
    assert "pip install --no-cache-dir ." in text
