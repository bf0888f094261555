"""Typed service settings: one pydantic model per service, loaded from a file, the environment and flags
(later sources win), validated at startup. Field names carry their units (``max_speed_mps``, ``lease_s``)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

T = TypeVar("T", bound="ServiceSettings")


class SettingsError(ValueError):
    """Settings failed to load or validate; the message names the source and the field."""


class ServiceSettings(BaseModel):
    """Base of every service's settings: unknown fields and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    # Environment variables OCTOFLEET_<PREFIX>_<FIELD> override the file; subclasses set the prefix.
    env_prefix: str = ""

    @classmethod
    def load(
        cls: type[T], file: str | Path | None = None, env: dict[str, str] | None = None, **flags: Any
    ) -> T:
        """Return settings from ``file`` (YAML/JSON), then ``OCTOFLEET_<PREFIX>_*`` variables, then flags.

        Flags whose value is None are ignored, so argparse defaults of None leave the lower layers alone.
        Raises SettingsError naming the offending field."""
        data: dict[str, Any] = {}
        if file is not None:
            data.update(read_settings_file(Path(file)))
        data.update(_from_env(cls, os.environ if env is None else env))
        data.update({k: v for k, v in flags.items() if v is not None})
        try:
            return cls(**data)
        except ValidationError as exc:
            raise SettingsError(_describe(cls, exc)) from None


def read_settings_file(path: Path, what: str = "settings") -> dict[str, Any]:
    """Return a YAML or JSON file's mapping ({} when empty); raise SettingsError naming the file and ``what``
    it should hold."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise SettingsError(f"{path}: cannot read {what}: {exc.strerror}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (ValueError, yaml.YAMLError) as exc:
        raise SettingsError(
            f"{path}: not valid {'JSON' if path.suffix == '.json' else 'YAML'}: {exc}"
        ) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SettingsError(f"{path}: {what} must be a mapping of keys to values")
    return data


def _from_env(cls: type[ServiceSettings], env: dict[str, str]) -> dict[str, Any]:
    prefix = cls.model_fields["env_prefix"].default
    if not prefix:
        return {}
    out: dict[str, Any] = {}
    for name in cls.model_fields:
        key = f"OCTOFLEET_{prefix}_{name}".upper()
        if key in env:
            raw = env[key]
            try:
                out[name] = json.loads(raw)
            except ValueError:
                out[name] = raw
    return out


def _describe(cls: type[ServiceSettings], exc: ValidationError) -> str:
    parts = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "<settings>"
        parts.append(f"{loc}: {err['msg']}")
    return f"{cls.__name__}: " + "; ".join(parts)
