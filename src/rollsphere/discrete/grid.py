"""Uniform staggered (MAC) grid of a plane channel.

x (streamwise) and z (spanwise) are periodic, y is wall-normal with walls at y = 0 and y = ly.
Solver arrays are indexed [i, j, k]:

=====  =============  ==========================================
field  shape          position of entry [i, j, k]
=====  =============  ==========================================
p      (nx, ny, nz)   ((i+1/2) dx, (j+1/2) dy, (k+1/2) dz)
u      (nx, ny, nz)   (i dx,       (j+1/2) dy, (k+1/2) dz)
v      (nx, ny+1, nz) ((i+1/2) dx, j dy,       (k+1/2) dz)  rows 0, ny: walls
w      (nx, ny, nz)   ((i+1/2) dx, (j+1/2) dy, k dz)
=====  =============  ==========================================
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def wrap(a, length):
    """a mapped into [0, length) (a periodic coordinate); guards the rounding case in which
    a - floor(a/length) length comes out as length, or as -0 or a tiny negative."""
    b = a - math.floor(a / length) * length
    if b >= length:
        b -= length
    if b < 0.0:
        b = 0.0
    return b


@dataclass(frozen=True)
class Grid:
    nx: int
    ny: int
    nz: int
    lx: float
    ly: float
    lz: float
    x_centre: np.ndarray = field(init=False, repr=False, compare=False)
    y_centre: np.ndarray = field(init=False, repr=False, compare=False)
    z_centre: np.ndarray = field(init=False, repr=False, compare=False)
    x_face: np.ndarray = field(init=False, repr=False, compare=False)
    y_face: np.ndarray = field(init=False, repr=False, compare=False)
    z_face: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for n, name in ((self.nx, "nx"), (self.ny, "ny"), (self.nz, "nz")):
            if n < 2:
                raise ValueError(f"grid.{name} must be >= 2, got {n}")
        set_ = object.__setattr__
        set_(self, "x_face", np.arange(self.nx) * self.dx)
        set_(self, "y_face", np.arange(self.ny + 1) * self.dy)
        set_(self, "z_face", np.arange(self.nz) * self.dz)
        set_(self, "x_centre", (np.arange(self.nx) + 0.5) * self.dx)
        set_(self, "y_centre", (np.arange(self.ny) + 0.5) * self.dy)
        set_(self, "z_centre", (np.arange(self.nz) + 0.5) * self.dz)

    @property
    def dx(self) -> float:
        return self.lx / self.nx

    @property
    def dy(self) -> float:
        return self.ly / self.ny

    @property
    def dz(self) -> float:
        return self.lz / self.nz

    @property
    def shape(self) -> tuple[int, int, int]:
        return (self.nx, self.ny, self.nz)

    @property
    def shape_v(self) -> tuple[int, int, int]:
        return (self.nx, self.ny + 1, self.nz)

    @property
    def cells(self) -> int:
        return self.nx * self.ny * self.nz

    @property
    def cell_volume(self) -> float:
        return self.dx * self.dy * self.dz

    @property
    def is_cubic(self) -> bool:
        """Equal spacing in all three directions (required by the immersed boundary)."""
        h = self.dx
        return abs(self.dy - h) <= 1e-12 * h and abs(self.dz - h) <= 1e-12 * h

    def zeros(self) -> np.ndarray:
        return np.zeros(self.shape)

    def zeros_v(self) -> np.ndarray:
        return np.zeros(self.shape_v)
