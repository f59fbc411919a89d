"""Terrains: the one distance function the NLP sees (Eqs. 16-17).

A terrain gives, for a contact point at world (p_x, p_z):

* ``distance(px, pz)`` -> ``Phi`` (Eq. 16: the height of the point above the
  surface, measured vertically), vectorised over arrays;
* ``distance_grad(px, pz)`` -> ``(dPhi/dpx, dPhi/dpz)``;
* ``angle``: the surface inclination (rad) that sets the contact frame
  (tangent ``t = (cos a, sin a)``, normal ``n = (-sin a, cos a)``), in which
  the friction cone and the force split of Eq. 13 are written;
* the periodic offset of one step: the base rises by
  ``step_slope * dx + step_height`` over a step of length ``dx``, and, if
  ``step_run`` is not None, the step length must equal it.

Terrain objects are immutable, picklable, compare by value and have a
``repr`` that recreates them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class Terrain:
    angle: float = 0.0
    step_slope: float = 0.0
    step_height: float = 0.0
    step_run: float | None = None

    def distance(self, px, pz):
        raise NotImplementedError

    def distance_grad(self, px, pz):
        raise NotImplementedError

    def height(self, px):
        """Surface height at px (for plots and verification)."""
        return -self.distance(np.asarray(px, float), np.zeros_like(np.asarray(px, float)))

    def frame(self):
        """(t, n): the contact frame's tangent and normal, world (x, z)."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return np.array([c, s]), np.array([-s, c])


@dataclass(frozen=True)
class Flat(Terrain):
    """Level ground at z = 0."""

    def distance(self, px, pz):
        return np.asarray(pz, float) * 1.0

    def distance_grad(self, px, pz):
        px = np.asarray(px, float)
        return np.zeros_like(px), np.ones_like(px)

    def __repr__(self):
        return "Flat()"


@dataclass(frozen=True)
class Ramp(Terrain):
    """A plane through the origin inclined by ``alpha`` (rad, > 0 uphill).

    ``Phi = p_z - p_x tan(alpha)`` (Eq. 16 with h = 0).
    """

    alpha: float = 0.0

    def __post_init__(self):
        if not isinstance(self.alpha, (int, float)) or not math.isfinite(self.alpha) or abs(self.alpha) >= 0.6:
            raise ValueError(f"alpha: expected a slope in (-0.6, 0.6) rad, got {self.alpha!r}")

    @property
    def angle(self):
        return float(self.alpha)

    @property
    def step_slope(self):
        return math.tan(self.alpha)

    def distance(self, px, pz):
        return np.asarray(pz, float) - np.asarray(px, float) * math.tan(self.alpha)

    def distance_grad(self, px, pz):
        px = np.asarray(px, float)
        return np.full_like(px, -math.tan(self.alpha)), np.ones_like(px)

    def __repr__(self):
        return f"Ramp({self.alpha!r})"


def as_terrain(t) -> Terrain:
    if isinstance(t, Terrain):
        return t
    raise TypeError(f"terrain: expected a Terrain (Flat(), Ramp(alpha), ...), got {t!r}")
