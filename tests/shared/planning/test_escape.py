"""The back-out escape: the nearest free cell to a blocked start, and the move that reaches it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Pose2D
from shared.planning.escape import back_out_move, escape_cell


def test_the_escape_cell_is_the_nearest_free_one_within_the_radius():
    blocked = np.ones((20, 20), dtype=bool)
    blocked[10, 14] = blocked[10, 3] = False
    assert escape_cell(blocked, (10, 10), 5) == (10, 14)
    assert escape_cell(blocked, (10, 10), 3) is None


def test_an_escape_ahead_is_driven_to_forwards():
    target, reverse = back_out_move(Pose2D(0.0, 0.0, 0.0), (0.5, 0.1), 0.15)
    assert target == (0.5, 0.1) and not reverse


def test_an_escape_behind_is_backed_into():
    target, reverse = back_out_move(Pose2D(1.0, 1.0, math.pi / 2), (1.0, 0.6), 0.15)
    assert target == (1.0, 0.6) and reverse


def test_a_near_escape_is_pushed_out_to_the_minimum_move():
    target, reverse = back_out_move(Pose2D(0.0, 0.0, 0.0), (-0.05, 0.0), 0.15)
    assert target == pytest.approx((-0.15, 0.0)) and reverse
