"""Angles in radians."""
from __future__ import annotations

import math

import numpy as np


def wrap(angle):
    """Angle(s) wrapped to [-pi, pi) (numpy arrays or scalars)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi
