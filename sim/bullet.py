"""pybullet, imported without its banner. Import it from here: ``from sim.bullet import p``.

pybullet's C extension writes "pybullet build time: <date>" to file descriptor 2 when it is imported, so
every command that imports the simulator would print it. ``quiet_import`` points descriptor 2 at a temporary
file while the module loads, puts the real one back, and writes whatever else was written meanwhile (a real
error or warning) to stderr: only the banner is dropped.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
from types import ModuleType

BANNER = b"pybullet build time"


def quiet_import(name: str, banner: bytes = BANNER) -> ModuleType:
    """Import ``name`` with descriptor 2 captured; drop the lines starting with ``banner``, keep the rest."""
    if name in sys.modules:
        return sys.modules[name]
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        return importlib.import_module(name)  # no usable descriptor 2: nothing to keep quiet
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            return importlib.import_module(name)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            captured.seek(0)
            kept = [line for line in captured.read().splitlines(keepends=True) if not line.startswith(banner)]
            if kept:
                os.write(2, b"".join(kept))


p = quiet_import("pybullet")
