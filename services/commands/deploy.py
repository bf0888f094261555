"""``octofleet deploy credentials --robots N --out DIR``: the logins and access rules of the secure router
that ``docker-compose.yml`` runs (``deploy/zenoh-acl/zenohd-secure.json5``).

It writes four files into DIR, each readable by its owner only:

* ``zenoh-users.txt``: the router's users file (``user:password`` a line) for sim, server, evaluator,
  dashboard, monitor (may only listen) and the robots r1..rN;
* ``zenohd-secure.json5``: the router's config, zenohd-secure.json5 with one access rule per robot (rK may
  publish only under ``octofleet/*/robot/rK/**`` and its liveliness token) and a random router password;
* ``.env``: for ``docker-compose --env-file DIR/.env``: DIR and each service's password;
* ``robots.env``: the robots' passwords (``OCTOFLEET_ZENOH_PASSWORD_R1=...``), the robot containers'
  ``env_file``: a scaled robot is named after its replica number (``--name-from-replica``) and logs in
  with that name's password.

Passwords are ``secrets.token_urlsafe`` strings. Existing files are kept unless ``--force``."""

from __future__ import annotations

import argparse
import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

from services.errors import CliError
from services.process import password_variable

TEMPLATE = Path(__file__).resolve().parents[2] / "deploy" / "zenoh-acl" / "zenohd-secure.json5"
SERVICES = ("sim", "server", "evaluator", "dashboard", "monitor")
FILES = ("zenoh-users.txt", "zenohd-secure.json5", ".env", "robots.env")
MAX_ROBOTS = 99
PASSWORD_BYTES = 24
CREDENTIALS_HELP = """\
Write the logins and access rules of the secure Zenoh router that docker-compose.yml runs, with random
passwords, into --out DIR (each file readable by its owner only):

  zenoh-users.txt      the router's users: sim, server, evaluator, dashboard, monitor, r1..rN
  zenohd-secure.json5  the router's config; robot rK may publish only its own keys
  .env                 for docker-compose --env-file DIR/.env: DIR and the services' passwords
  robots.env           the robots' passwords (the robot containers' env_file)

Then: docker-compose --env-file DIR/.env up --build --scale robot=N (N at most --robots).
Scaled robots are named r1, r2, ... after their replica number. See docs/fleet.md."""
_ACL_ANCHOR = "\n  access_control: {"
_ROUTER_PASSWORD = 'password: "change-me"'


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``deploy`` command and its ``credentials`` subcommand."""
    p = sub.add_parser("deploy", help="deployment: credentials for the containers' secure router")
    dsub = p.add_subparsers(dest="deploy_command", required=True)
    c = dsub.add_parser("credentials", help="write the secure router's users, access rules and the .env",
                        description=CREDENTIALS_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("--robots", type=int, required=True,
                   help=f"number of robots, named r1..rN (1..{MAX_ROBOTS})")
    c.add_argument("--out", type=Path, required=True, help="folder to write into (made if missing)")
    c.add_argument("--force", action="store_true", help="overwrite existing files (new passwords)")
    c.add_argument("--template", type=Path, default=TEMPLATE, help="the router config to add the robots to "
                   "(default deploy/zenoh-acl/zenohd-secure.json5)")
    c.set_defaults(func=credentials_command)


@dataclass(frozen=True)
class Credentials:
    """Every user's password, the robots' names and the router's own password."""

    passwords: dict[str, str]
    robots: tuple[str, ...]
    router_password: str = field(default_factory=lambda: secrets.token_urlsafe(PASSWORD_BYTES))


def robot_names(n: int) -> tuple[str, ...]:
    """Return r1..rN (the names ``octofleet up`` and ``--name-from-replica`` give)."""
    return tuple(f"r{i}" for i in range(1, n + 1))


def make_credentials(robots: int) -> Credentials:
    """Return fresh random passwords for every service and the robots r1..r<robots>."""
    if not 1 <= robots <= MAX_ROBOTS:
        raise CliError(f"--robots must be in 1..{MAX_ROBOTS}, got {robots}")
    names = robot_names(robots)
    return Credentials({u: secrets.token_urlsafe(PASSWORD_BYTES) for u in (*SERVICES, *names)}, names)


def users_file(c: Credentials) -> str:
    """Return the router's users file (``dictionary_file``): one ``user:password`` a line."""
    return "".join(f"{user}:{password}\n" for user, password in c.passwords.items())


def robot_acl(template_acl: dict, robots: tuple[str, ...]) -> dict:
    """Return the template's access_control with its robot entries replaced by one per robot in ``robots``.

    The template's robots are the entries named like a robot (r1..r4); each new robot gets the same rule
    (put and liveliness under its own keys), subject and policy, and joins the ``fleet`` subject."""
    def is_robot(name: str) -> bool:
        return name[:1] == "r" and name[1:].isdigit()

    acl = json.loads(json.dumps(template_acl))
    template_rules = [r for r in acl["rules"] if is_robot(r["id"])]
    if not template_rules:
        raise CliError("the router template has no robot rule (an entry with id r1) to copy")
    model = template_rules[0]
    old = model["id"]
    acl["rules"] = [r for r in acl["rules"] if not is_robot(r["id"])] + [
        {**model, "id": name, "key_exprs": [k.replace(f"/{old}", f"/{name}") for k in model["key_exprs"]]}
        for name in robots
    ]
    for subject in acl["subjects"]:
        if subject["id"] == "fleet":  # the robots where the template's robots were
            names = subject["usernames"]
            at = next((i for i, u in enumerate(names) if is_robot(u)), len(names))
            rest = [u for u in names if not is_robot(u)]
            subject["usernames"] = rest[:at] + list(robots) + rest[at:]
    acl["subjects"] = [s for s in acl["subjects"] if not is_robot(s["id"])] + [
        {"id": name, "usernames": [name]} for name in robots
    ]
    acl["policies"] = [p for p in acl["policies"] if not any(is_robot(s) for s in p["subjects"])] + [
        {"rules": [name], "subjects": [name]} for name in robots
    ]
    for key in ("rules", "subjects", "policies"):  # zenoh's defaults (null) left out
        acl[key] = [{k: v for k, v in entry.items() if v is not None} for entry in acl[key]]
    return acl


def router_config(template: str, c: Credentials) -> str:
    """Return the router's config: ``template`` (zenohd-secure.json5) with the robots' access rules and the
    router's own password. The template's access_control section is its last entry; it is replaced whole."""
    import zenoh

    head, found, _ = template.partition(_ACL_ANCHOR)
    if not found or head.count(_ROUTER_PASSWORD) != 1:
        raise CliError("the router template must end with its access_control section and hold the "
                       f"router's {_ROUTER_PASSWORD}")
    try:
        template_acl = json.loads(zenoh.Config.from_json5(template).get_json("access_control"))
    except zenoh.ZError as exc:
        raise CliError(f"the router template is not a valid zenoh config: {exc}") from None
    acl = _json5_block(robot_acl(template_acl, c.robots))
    note = (f"// Written by `octofleet deploy credentials --robots {len(c.robots)}` from "
            "deploy/zenoh-acl/zenohd-secure.json5: robots " + ", ".join(c.robots) + ".\n"
            "// Do not edit: run the command again (with --force) for other robots or new passwords.\n")
    head = head.replace(_ROUTER_PASSWORD, f"password: {json.dumps(c.router_password)}")
    return f"{note}{head}\n  access_control: {acl},\n}}\n"


def _json5_block(obj: dict, indent: str = "  ") -> str:
    """Return ``obj`` as a JSON5 object at ``indent``: lists of entries one entry a line, trailing commas."""
    lines = ["{"]
    for key, value in obj.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            lines.append(f"{indent}  {key}: [")
            lines += [f"{indent}    {json.dumps(v)}," for v in value]
            lines.append(f"{indent}  ],")
        else:
            lines.append(f"{indent}  {key}: {json.dumps(value)},")
    return "\n".join([*lines, f"{indent}}}"])


def env_file(c: Credentials, out: Path) -> str:
    """Return the .env for docker-compose: the folder of these files and each service's password."""
    lines = [f"# Written by octofleet deploy credentials --robots {len(c.robots)}. Keep it secret.",
             "# docker-compose --env-file <this file> up --build --scale robot=N (N <= the robots below)",
             f"OCTOFLEET_SECRETS={out.resolve()}", f"OCTOFLEET_ROBOTS={len(c.robots)}"]
    lines += [f"OCTOFLEET_{user.upper()}_PASSWORD={c.passwords[user]}" for user in SERVICES]
    return "\n".join(lines) + "\n"


def robots_env_file(c: Credentials) -> str:
    """Return the robots' env_file: ``OCTOFLEET_ZENOH_PASSWORD_RK=<rK's password>`` for each robot."""
    lines = ["# The robots' passwords; a robot logs in as its name (--zenoh-user {name}). Keep it secret."]
    lines += [f"{password_variable(name)}={c.passwords[name]}" for name in c.robots]
    return "\n".join(lines) + "\n"


def write_credentials(out: Path, c: Credentials, template: str, force: bool = False) -> list[Path]:
    """Write the four files into ``out`` (mode 0600, the folder 0700 if made); return their paths."""
    texts = {"zenoh-users.txt": users_file(c), "zenohd-secure.json5": router_config(template, c),
             ".env": env_file(c, out), "robots.env": robots_env_file(c)}
    paths = [out / name for name in FILES]
    existing = [p for p in paths if p.exists()]
    if existing and not force:
        raise CliError(f"{', '.join(str(p) for p in existing)} already exist(s); --force makes new passwords "
                       "(restart the fleet after)")
    try:
        out.mkdir(mode=0o700, parents=True, exist_ok=True)
        for path in paths:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, "w") as fh:
                fh.write(texts[path.name])
            os.chmod(path, 0o600)
    except OSError as exc:
        raise CliError(f"cannot write the credentials into {out}: {exc.strerror or exc}") from None
    return paths


def credentials_command(args: argparse.Namespace) -> int:
    """Make and write the credentials; print what was written and how to start the fleet."""
    c = make_credentials(args.robots)
    try:
        template = args.template.read_text()
    except OSError as exc:
        raise CliError(f"cannot read the router template {args.template}: {exc.strerror or exc}") from None
    paths = write_credentials(args.out, c, template, args.force)
    for path in paths:
        print(f"wrote {path}")
    env = args.out / ".env"
    print(f"robots: {', '.join(c.robots)} (docker-compose names each scaled robot after its replica number)")
    print(f"start:  docker-compose --env-file {env} up --build --scale robot={len(c.robots)}")
    return 0
