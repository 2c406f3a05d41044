"""Direct solvers for the pressure Poisson and the Crank-Nicolson Helmholtz equations.

Real FFT in the periodic x and z directions turns the 3-D operator into one tridiagonal system in y
per wavenumber pair (kx, kz), solved by the Thomas algorithm. The eigenvalues of the discrete
second difference, lambda = -(4/dx^2) sin^2(pi i/nx), make the solve exact for the discrete
operators of ``operators.py`` (round-off only).

The transforms are behind one class: pyFFTW plans (FFTW_ESTIMATE, so that the plan, and hence every
bit of the result, is the same in every process) when pyFFTW is installed, scipy.fft otherwise.
"""
from __future__ import annotations

import numpy as np
from numba import prange

from .threads import threaded

try:  # pragma: no cover - depends on the installation
    import pyfftw

    HAVE_PYFFTW = True
except ImportError:  # pragma: no cover
    HAVE_PYFFTW = False


class PlaneTransform:
    """Real FFT over axes 0 and 2 of arrays shaped (nx, n, nz), with its own aligned buffers.

    ``real`` is the physical-space buffer, ``spec`` the half spectrum (nx, n, nz//2 + 1);
    ``forward()`` maps real -> spec, ``backward()`` spec -> real (normalised, destroys spec).
    """

    def __init__(self, nx: int, n: int, nz: int, threads: int = 1, backend: str = "auto"):
        if backend == "auto":
            backend = "pyfftw" if HAVE_PYFFTW else "scipy"
        self.backend = backend
        self.threads = threads
        shape, shape_c = (nx, n, nz), (nx, n, nz // 2 + 1)
        self.nz = nz
        if backend == "pyfftw":
            self.real = pyfftw.empty_aligned(shape, dtype="float64")
            self.spec = pyfftw.empty_aligned(shape_c, dtype="complex128")
            self.real[...] = 0.0
            self.spec[...] = 0.0
            flags = ("FFTW_ESTIMATE",)
            self._fw = pyfftw.FFTW(self.real, self.spec, axes=(0, 2), flags=flags, threads=threads)
            self._bw = pyfftw.FFTW(self.spec, self.real, axes=(0, 2), direction="FFTW_BACKWARD",
                                   flags=flags + ("FFTW_DESTROY_INPUT",), threads=threads)
        elif backend == "scipy":
            self.real = np.zeros(shape)
            self.spec = np.zeros(shape_c, dtype=complex)
        else:
            raise ValueError(f"fft backend must be auto, pyfftw or scipy, got {backend!r}")
        # float view of the spectrum: [..., 2m] real part, [..., 2m+1] imaginary part
        self.spec_f = self.spec.view(np.float64)

    def forward(self):
        if self.backend == "pyfftw":
            self._fw()
        else:
            import scipy.fft as sfft

            self.spec[...] = sfft.rfftn(self.real, axes=(0, 2), workers=self.threads)

    def backward(self):
        if self.backend == "pyfftw":
            self._bw()
        else:
            import scipy.fft as sfft

            self.real[...] = sfft.irfftn(self.spec, s=(self.real.shape[0], self.nz), axes=(0, 2),
                                         workers=self.threads)


def eigenvalues_xz(nx: int, nz: int, dx: float, dz: float) -> np.ndarray:
    """lambda_x(i) + lambda_z(m) of the periodic second differences, laid out like the float view
    of the half spectrum: shape (nx, 2 (nz//2 + 1)), each value twice (real, imaginary part)."""
    lx = -4.0 / dx ** 2 * np.sin(np.pi * np.arange(nx) / nx) ** 2
    lz = -4.0 / dz ** 2 * np.sin(np.pi * np.arange(nz // 2 + 1) / nz) ** 2
    lam = lx[:, None] + lz[None, :]
    return np.ascontiguousarray(np.repeat(lam, 2, axis=1))


@threaded()
def thomas_y(r, lam, diag, off, shift, j0, j1, pin_mean, work):
    """Solve, for every (i, m) line of the float spectrum r[i, :, m], the tridiagonal system

        off r_{j-1} + (diag_j + shift lam[i, m]) r_j + off r_{j+1} = rhs_j,  j = j0..j1-1,

    in place (rows outside [j0, j1) untouched). ``pin_mean``: the (0, 0) mode of a pure-Neumann
    problem is singular; its first row is replaced by r_j0 = 0 (fixes the free constant).
    """
    nx, _, m2 = r.shape
    for i in prange(nx):
        cp = work[i]
        for m in range(m2):
            beta = diag[j0] + shift * lam[i, m]
            if pin_mean and i == 0 and m < 2:
                cp[j0, m] = 0.0
                r[i, j0, m] = 0.0
            else:
                cp[j0, m] = off / beta
                r[i, j0, m] = r[i, j0, m] / beta
        for j in range(j0 + 1, j1):
            dj = diag[j]
            for m in range(m2):
                beta = dj + shift * lam[i, m] - off * cp[j - 1, m]
                cp[j, m] = off / beta
                r[i, j, m] = (r[i, j, m] - off * r[i, j - 1, m]) / beta
        for j in range(j1 - 2, j0 - 1, -1):
            for m in range(m2):
                r[i, j, m] -= cp[j, m] * r[i, j + 1, m]


class ChannelSolvers:
    """The four solves of one RK3 sub-step on a channel grid: Helmholtz for u, v, w and Poisson for phi.

    The Helmholtz operator is (1 - c L0) with L0 the Laplacian with homogeneous Dirichlet walls
    (ghost -a_first for the y-cell-centred u, w; v = 0 at the wall faces); Poisson is L with Neumann
    walls for the cell-centred phi.
    """

    def __init__(self, grid, threads: int = 1, backend: str = "auto"):
        nx, ny, nz = grid.shape
        self.grid = grid
        self.tc = PlaneTransform(nx, ny, nz, threads, backend)       # u, w, phi
        self.tv = PlaneTransform(nx, ny + 1, nz, threads, backend)   # v
        self.backend = self.tc.backend
        self.lam = eigenvalues_xz(nx, nz, grid.dx, grid.dz)
        m2 = self.lam.shape[1]
        self._work_c = np.zeros((nx, ny, m2))
        self._work_v = np.zeros((nx, ny + 1, m2))
        idy2 = 1.0 / grid.dy ** 2
        # y-parts of the diagonals (times idy2): Dirichlet ghost at walls (-3 at the ends),
        # v interior (-2), Neumann (-1 at the ends)
        self._d_dir = np.full(ny, -2.0 * idy2)
        self._d_dir[[0, -1]] = -3.0 * idy2
        self._d_v = np.full(ny + 1, -2.0 * idy2)
        self._d_neu = np.full(ny, -2.0 * idy2)
        self._d_neu[[0, -1]] = -1.0 * idy2
        self._idy2 = idy2

    def helmholtz(self, t: PlaneTransform, c: float):
        """In place on t.real: solve (1 - c L0) x = t.real."""
        ny = self.grid.ny
        if t is self.tv:
            d, j0, j1, work = self._d_v, 1, ny, self._work_v
        else:
            d, j0, j1, work = self._d_dir, 0, ny, self._work_c
        t.forward()
        thomas_y(t.spec_f, self.lam, 1.0 - c * d, -c * self._idy2, -c, j0, j1, False, work)
        t.backward()

    def poisson(self):
        """In place on tc.real: solve L phi = tc.real with Neumann walls, mean of phi's first row
        fixed to zero."""
        t = self.tc
        t.forward()
        thomas_y(t.spec_f, self.lam, self._d_neu, self._idy2, 1.0, 0, self.grid.ny, True,
                 self._work_c)
        t.backward()
