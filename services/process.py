"""What every service process shares: bus and settings flags, clean stop on SIGTERM/SIGINT, logging, and
stepping a service on the sim clock."""

from __future__ import annotations

import argparse
import logging
import os
import re
import signal
import sys
import threading
import types
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Any

from services.bus.zenoh_bus import LOOPBACK_LISTEN, ZenohBusSettings
from services.errors import CliError
from services.worlds import load_world
from shared.bus.base import Bus, Sample
from shared.bus.keys import Keys, validate_name
from shared.messages import ClockMsg, MessageError
from shared.settings import ServiceSettings, SettingsError
from shared.world import World, WorldError, check_robot_count

log = logging.getLogger("octofleet")

LOG_FORMAT = "%(asctime)s %(levelname)s %(message)s"


def setup_logging(level: str = "INFO") -> None:
    """Send log lines to stderr (the launcher prefixes them with the service's name)."""
    logging.basicConfig(level=level.upper(), format=LOG_FORMAT, stream=sys.stderr, force=True)


def add_bus_flags(p: argparse.ArgumentParser) -> None:
    """Add the Zenoh session flags: --connect, --listen, --mode, --lease-s, --connect-timeout-s."""
    g = p.add_argument_group("zenoh")
    g.add_argument("--connect", action="append", default=None, metavar="ENDPOINT",
                   help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    g.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                   help=f"endpoint to listen on (repeatable; default {LOOPBACK_LISTEN}; 'none' for none)")
    g.add_argument("--mode", choices=("peer", "client"), default="peer", help="zenoh mode (default peer)")
    g.add_argument("--lease-s", type=float, default=10.0, help="zenoh link lease in seconds (default 10)")
    g.add_argument("--connect-timeout-s", type=float, default=60.0,
                   help="client mode: keep trying the router this long while opening (s, default 60)")
    g.add_argument("--zenoh-user", default=None,
                   help="user for a router with usrpwd authentication ({name}: the robot's name); the "
                   "password is read from OCTOFLEET_ZENOH_PASSWORD_<USER> (upper case, other characters "
                   "as _), else OCTOFLEET_ZENOH_PASSWORD")


def password_variable(user: str) -> str:
    """Return the environment variable that holds ``user``'s own password (OCTOFLEET_ZENOH_PASSWORD_R3)."""
    return "OCTOFLEET_ZENOH_PASSWORD_" + re.sub(r"[^A-Z0-9]", "_", user.upper())


def zenoh_login(user: str | None, name: str | None = None) -> tuple[str | None, str | None]:
    """Return (user, password) for ``--zenoh-user``: ``{name}`` becomes the robot's name, and the password
    comes from the user's own variable, else OCTOFLEET_ZENOH_PASSWORD. Raise CliError when one is missing."""
    if not user:
        return None, None
    if "{name}" in user:
        if name is None:
            raise CliError("--zenoh-user {name} needs the robot's name (--name or --name-from-replica)")
        user = user.replace("{name}", name)
    password = os.environ.get(password_variable(user)) or os.environ.get("OCTOFLEET_ZENOH_PASSWORD")
    if not password:
        raise CliError(f"--zenoh-user {user} needs the password in {password_variable(user)} or "
                       "OCTOFLEET_ZENOH_PASSWORD")
    return user, password


def bus_settings(args: argparse.Namespace, name: str | None = None) -> ZenohBusSettings:
    """Return the ZenohBusSettings the flags ask for (``name``: the robot's, for ``--zenoh-user {name}``);
    raise CliError when they are invalid."""
    listen = args.listen or ([] if args.mode == "client" else [LOOPBACK_LISTEN])
    listen = [e for e in listen if e != "none"]
    try:
        user, password = zenoh_login(getattr(args, "zenoh_user", None), name)
        return ZenohBusSettings(
            mode=args.mode, listen=tuple(listen), connect=tuple(args.connect or ()), lease_s=args.lease_s,
            connect_timeout_s=args.connect_timeout_s, user=user, password=password,
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None


def add_settings_flags(
    p: argparse.ArgumentParser, cls: type[ServiceSettings], skip: tuple[str, ...] = ()
) -> None:
    """Add ``--config FILE`` and one ``--field-name`` flag per settings field (default: leave it alone)."""
    prefix = cls.model_fields["env_prefix"].default
    g = p.add_argument_group(f"settings ({cls.__name__}: --config file < OCTOFLEET_{prefix}_* < flags)")
    g.add_argument("--config", type=Path, default=None, metavar="FILE", help="settings file (YAML or JSON)")
    for name, field in cls.model_fields.items():
        if name == "env_prefix" or name in skip:
            continue
        flag = "--" + name.replace("_", "-")
        kind, nargs = _flag_type(field.annotation)
        help_text = (field.description or name.replace("_", " ")) + f" (default {field.default})"
        g.add_argument(flag, dest=name, type=kind, nargs=nargs, default=None, help=help_text)


def _flag_type(annotation: Any) -> tuple[Callable[[str], Any], int | None]:
    """Return (argparse type, nargs) for a settings field's annotation."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _flag_type(args[0])
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return args[0], "+"  # type: ignore[return-value]
        return args[0], len(args)
    if annotation is bool:
        return _bool, None
    return (annotation if annotation in (int, float) else str), None


def _bool(text: str) -> bool:
    """Parse a boolean flag value."""
    low = text.lower()
    if low in ("1", "true", "yes", "on"):
        return True
    if low in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"not a boolean: {text!r}")


def load_settings(cls: type[ServiceSettings], args: argparse.Namespace, **extra: Any) -> Any:
    """Return ``cls`` loaded from --config, the environment and the flags; raise CliError when invalid."""
    flags = {n: getattr(args, n, None) for n in cls.model_fields if n != "env_prefix"}
    flags = {n: tuple(v) if isinstance(v, list) else v for n, v in flags.items()}
    flags.update({k: v for k, v in extra.items() if v is not None})
    try:
        return cls.load(args.config, **flags)
    except SettingsError as exc:
        raise CliError(str(exc)) from None


class StopFlag:
    """Set by SIGTERM or SIGINT, so the main loop leaves cleanly and closes its session."""

    def __init__(self) -> None:
        self.event = threading.Event()

    def install(self) -> StopFlag:
        """Handle SIGTERM and SIGINT in this (main) thread; return self."""
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum: int, frame: object) -> None:
        log.info("signal %s: stopping", signal.Signals(signum).name)
        self.event.set()

    @property
    def stopped(self) -> bool:
        """Return True once a stop was asked for."""
        return self.event.is_set()

    def wait(self, timeout_s: float) -> bool:
        """Sleep up to ``timeout_s`` or until stopped; return True when stopped."""
        return self.event.wait(timeout_s)


class SimClock:
    """The latest sim time seen on ``sim/clock``; ``wait_newer`` blocks until it moves on."""

    def __init__(self, bus: Bus, fleet: str) -> None:
        self._cond = threading.Condition()
        self.now_s: float | None = None
        self.rejected = 0
        self._handle = bus.subscribe(Keys(fleet).sim_clock, self._on_sample)

    def _on_sample(self, sample: Sample) -> None:
        try:
            msg = ClockMsg.decode(sample.payload)
        except MessageError:
            self.rejected += 1
            return
        with self._cond:
            if self.now_s is None or msg.sim_s > self.now_s:
                self.now_s = msg.sim_s
                self._cond.notify_all()

    def wait_newer(self, than_s: float | None, timeout_s: float) -> float | None:
        """Return a sim time newer than ``than_s``, or None after ``timeout_s`` without one."""
        with self._cond:
            self._cond.wait_for(lambda: self.now_s is not None and (than_s is None or self.now_s > than_s),
                                timeout_s)
            now = self.now_s
        return now if now is not None and (than_s is None or now > than_s) else None

    def close(self) -> None:
        """Stop listening."""
        self._handle.undeclare()


def run_on_clock(clock: SimClock, stop: StopFlag, step: Callable[[float], None], poll_s: float = 0.2) -> None:
    """Call ``step(now)`` once for each newer sim time (skipping to the latest) until stopped."""
    last: float | None = None
    while not stop.stopped:
        now = clock.wait_newer(last, poll_s)
        if now is None:
            continue
        step(now)
        last = now


def check_fleet(name: str) -> str:
    """Return a valid fleet name; raise CliError otherwise."""
    try:
        return validate_name(name, "fleet")
    except ValueError as exc:
        raise CliError(str(exc)) from None


def check_world(name: str, robots: int | None = None) -> World:
    """Return the loaded world (a shipped name or a path); raise CliError when it is invalid."""
    try:
        world = load_world(name)
        if robots is not None:
            check_robot_count(world, robots)
    except (WorldError, ValueError) as exc:
        raise CliError(str(exc)) from None
    return world


def step_locked(cls: type, *readers: str) -> type:
    """Return a subclass of service ``cls`` whose ``step`` and the named reader methods (which queryables
    call from Zenoh threads) never overlap, under one re-entrant lock ``self.lock``."""

    def init(self, *args: Any, **kwargs: Any) -> None:
        self.lock = threading.RLock()
        cls.__init__(self, *args, **kwargs)

    def under_lock(name: str) -> Callable:
        base = getattr(cls, name)

        def locked(self, *args: Any, **kwargs: Any) -> Any:
            with self.lock:
                return base(self, *args, **kwargs)

        locked.__name__, locked.__doc__ = name, f"{base.__doc__} (Under the service lock.)"
        return locked

    methods = {"__init__": init, **{n: under_lock(n) for n in ("step", *readers)}}
    return type(f"Locked{cls.__name__}", (cls,), methods)

