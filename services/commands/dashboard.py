"""``octofleet dashboard``: the operator dashboard of a running fleet (web page, REST API, WebSocket)."""

from __future__ import annotations

import argparse

from services.errors import CliError
from shared.settings import SettingsError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``dashboard`` command."""
    p = sub.add_parser("dashboard", help="serve the operator dashboard for a running fleet")
    p.add_argument("--fleet", default=None, help="fleet name (default: settings, else 'default')")
    p.add_argument(
        "--connect",
        action="append",
        default=None,
        metavar="ENDPOINT",
        help="Zenoh endpoint of the fleet, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    p.add_argument("--dashboard-port", type=int, default=None, help="HTTP port (default 8000)")
    p.add_argument("--host", default=None, help="address to bind (default 127.0.0.1)")
    p.add_argument("--config", default=None, help="settings file (YAML or JSON)")
    p.add_argument("--zenoh-user", default=None,
                   help="user for a router with usrpwd authentication; the password is read from "
                   "OCTOFLEET_ZENOH_PASSWORD_<USER>, else OCTOFLEET_ZENOH_PASSWORD")
    p.set_defaults(func=dashboard_command)


def dashboard_command(args: argparse.Namespace) -> int:
    """Load the settings (writes need OCTOFLEET_TOKEN) and run the dashboard."""
    from services.dashboard.main import main
    from services.dashboard.settings import DashboardSettings
    from services.process import zenoh_login

    user, password = zenoh_login(args.zenoh_user)
    try:
        settings = DashboardSettings.load(
            args.config,
            fleet=args.fleet,
            connect=tuple(args.connect) if args.connect else None,
            port=args.dashboard_port,
            host=args.host,
            zenoh_user=user,
            zenoh_password=password,
        )
    except SettingsError as exc:
        raise CliError(str(exc)) from None
    return main(settings)
