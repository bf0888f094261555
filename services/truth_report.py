"""The ground truth's explorable-volume sweep, told on stderr (sim/truth.py computes it and prints nothing).

The first run on a world (or with other sensor or body settings) sweeps the sensor over the world once and
caches the result (``~/.cache/octofleet/truth``, or ``$OCTOFLEET_CACHE/truth``); later runs read it back.
``StderrTruthReport`` says which of the two happens, one line each, and shows a progress bar during the sweep
when stderr is a terminal."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TextIO

from tqdm import tqdm

from shared.evaluation import ExplorableVolume
from shared.world import World
from sim.truth import TruthReport


class StderrTruthReport(TruthReport):
    """Writes one line when the sweep starts, one when it ends or when the cache is used; a bar on a TTY."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream if stream is not None else sys.stderr
        self._bar: tqdm | None = None

    def _say(self, line: str) -> None:
        print(line, file=self._stream, flush=True)

    def cached(self, world: World, path: Path) -> None:
        """Say that the cached volume is used."""
        self._say(f"using the cached explorable volume of {world.name} ({path})")

    def started(self, world: World, poses: int) -> None:
        """Say what is being computed; open the bar on a terminal."""
        self._say(f"computing the explorable volume of {world.name} (cached for later runs)...")
        isatty = getattr(self._stream, "isatty", None)
        if callable(isatty) and isatty():
            self._bar = tqdm(total=poses, unit="pose", desc="sensor sweep", file=self._stream, leave=False,
                             dynamic_ncols=True)

    def advanced(self, poses: int) -> None:
        """Move the bar on."""
        if self._bar is not None:
            self._bar.update(poses)

    def finished(self, world: World, volume: ExplorableVolume, seconds: float) -> None:
        """Close the bar; say what came out and how long it took."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._say(f"explorable volume of {world.name}: {volume.volume_m3:.3f} m3 ({seconds:.1f} s)")
