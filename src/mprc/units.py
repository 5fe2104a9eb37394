"""Units the package takes or shows besides SI: each as its value in SI units."""

from __future__ import annotations

import math

__all__ = ["RPM"]

#: rad/s per rpm
RPM = 2.0 * math.pi / 60.0
