"""deploy/ and docker-compose.yml: the compose file is valid (Debian's docker-compose, no engine needed)
and every service's command and health check is a real ``octofleet`` command line."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from services.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
SERVICES = {"router", "sim", "server", "evaluator", "dashboard", "robot"}


@pytest.fixture(scope="module")
def compose() -> dict:
    """The resolved compose configuration (``docker-compose config``)."""
    exe = shutil.which("docker-compose")
    if exe is None:
        pytest.skip("docker-compose is not installed (Debian package docker-compose)")
    out = subprocess.run([exe, "-f", str(ROOT / "docker-compose.yml"), "config"], capture_output=True,
                         text=True, timeout=60, cwd=ROOT, env={"PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    return yaml.safe_load(out.stdout)


def _parses(argv: list[str]) -> None:
    assert argv[0] == "octofleet", argv
    args = build_parser().parse_args(argv[1:])
    assert callable(args.func)


def test_compose_has_every_service(compose: dict) -> None:
    assert set(compose["services"]) == SERVICES


@pytest.mark.parametrize("name", sorted(SERVICES - {"router"}))
def test_service_command_exists(compose: dict, name: str) -> None:
    svc = compose["services"][name]
    _parses(svc["command"])
    test = svc["healthcheck"]["test"]
    assert test[0] == "CMD"
    _parses(test[1:])


def test_robot_scales(compose: dict) -> None:
    robot = compose["services"]["robot"]
    assert "container_name" not in robot and "ports" not in robot
    assert "--name-from-hostname" in robot["command"]


def test_router_config_is_mounted(compose: dict) -> None:
    router = compose["services"]["router"]
    assert any("zenohd.json5" in str(v) for v in router["volumes"])
    text = (ROOT / "deploy" / "zenohd.json5").read_text()
    assert 'mode: "router"' in text and "7447" in text


def test_dockerfile_installs_the_project() -> None:
    text = (ROOT / "deploy" / "Dockerfile").read_text()
    assert text.startswith("#") and "FROM python:3.11-slim" in text
    for pkg in ("libgl1", "libegl1", "libusb-1.0-0", "libgomp1"):
        assert pkg in text
    assert "pip install --no-cache-dir ." in text
