"""Shared by the fault tests: ``figures`` records what a test measured (time to recover, explored % lost,
messages rejected). Each figure is printed and, when OCTOFLEET_FAULT_FIGURES names a file, appended to it
as one JSON line (docs/reliability.md quotes them)."""

from __future__ import annotations

import json
import os
from collections.abc import Callable

import pytest


@pytest.fixture
def figures(request) -> Callable[..., None]:
    def record(**values) -> None:
        line = json.dumps({"test": request.node.name, **values}, sort_keys=True)
        print(f"FIGURES {line}")
        path = os.environ.get("OCTOFLEET_FAULT_FIGURES")
        if path:
            with open(path, "a") as fh:
                fh.write(line + "\n")

    return record
