"""Exact solutions and reference correlations used by the tests, the benchmarks and the scripts."""
from __future__ import annotations

import math

import numpy as np


def startup_poiseuille(y, t, ly, nu, f, terms=400):
    """Plane Poiseuille flow started from rest by the body force f (per unit mass), walls at 0 and
    ly: u = u_s - sum_{n odd} 4 f ly^2 / (nu n^3 pi^3) sin(n pi y / ly) exp(-n^2 pi^2 nu t / ly^2)
    (the Fourier series of the diffusion equation; e.g. Pozrikidis, Introduction to Theoretical and
    Computational Fluid Dynamics, 2nd ed., 2011, section 6.14)."""
    y = np.asarray(y, dtype=float)
    u = f / (2 * nu) * y * (ly - y)
    for n in range(1, 2 * terms, 2):
        u = u - 4 * f * ly ** 2 / (nu * n ** 3 * math.pi ** 3) * np.sin(n * math.pi * y / ly) \
            * math.exp(-n ** 2 * math.pi ** 2 * nu * t / ly ** 2)
    return u


def startup_wall_stress(t, ly, nu, f, terms=4000):
    """nu du/dy at y = 0 of ``startup_poiseuille`` (per unit density)."""
    s = f * ly / 2
    for n in range(1, 2 * terms, 2):
        s -= 4 * f * ly / (n ** 2 * math.pi ** 2) * math.exp(-n ** 2 * math.pi ** 2 * nu * t / ly ** 2)
    return s


def schiller_naumann_velocity(g, ratio, d, nu):
    """Terminal velocity of a sphere with C_D = 24/Re (1 + 0.15 Re^0.687) (Schiller & Naumann
    1933): (ratio - 1) g pi d^3/6 = C_D U^2/2 pi d^2/4 per unit fluid density, by bisection on U."""
    lo, hi = 1e-12, 1e3
    for _ in range(200):
        u = math.sqrt(lo * hi)
        re = u * d / nu
        cd = 24 / re * (1 + 0.15 * re ** 0.687)
        if 0.75 * cd * u * u / d > (ratio - 1) * g:
            hi = u
        else:
            lo = u
    return u


def laminar_profile(y, ly, mu, fx, wall_lo, wall_hi):
    """Steady plane Couette-Poiseuille flow u(y) = u_lo + (u_hi - u_lo) y/ly + fx/(2 mu) y (ly - y)."""
    return wall_lo + (wall_hi - wall_lo) * y / ly + fx / (2.0 * mu) * y * (ly - y)


# ----------------------------------------------------------------------------- sphere geometry
def sphere_slab_volume(y_lo, y_hi, y_p, radius):
    """int_{y_lo}^{y_hi} pi (R^2 - (y - y_p)^2)_+ dy: the volume of a sphere between two planes
    (vectorised over y_lo, y_hi). Divided by h it is the mean cross-section of a cell row."""
    def cap(y):
        s = np.clip(np.asarray(y, dtype=float) - y_p, -radius, radius)
        return math.pi * (radius * radius * s - s ** 3 / 3.0)
    return cap(y_hi) - cap(y_lo)


def sampled_edge_fraction(centre, radius, h, ny, samples=6):
    """The exact sphere indicator averaged over the dual cell of every x-y edge (i h, j h,
    (k + 1/2) h) of the box of ``geometry.edge_fraction`` by ``samples``^3 midpoint samples (on the
    wall rows j = 0, ny: over the dual face in the wall plane, ``samples``^2): a reference for
    the 8-corner phi of the budgets computed without the level set. Returns (box origin, phi)."""
    from ..discrete.geometry import EDGE_XY, particle_box

    centre = np.asarray(centre, dtype=float)
    i0, j0, k0, size = particle_box(centre, radius, h, EDGE_XY)
    s = (np.arange(samples) + 0.5) / samples - 0.5  # offsets within a cell, units of h
    idx = np.arange(size)

    def coords(first, offset, c):  # sample coordinates relative to the centre, (size, samples)
        return ((first + idx[:, None] + offset + s[None, :]) * h) - c

    x = coords(i0, EDGE_XY[0], centre[0])
    z = coords(k0, EDGE_XY[2], centre[2])
    xz = x[:, None, :, None] ** 2 + z[None, :, None, :] ** 2          # (a, c, sx, sz)
    phi = np.empty((size, size, size))
    for b in range(size):
        j = j0 + b
        if j == 0 or j == ny:
            y2 = np.array([(j * h - centre[1]) ** 2])
        else:
            y2 = ((j + EDGE_XY[1] + s) * h - centre[1]) ** 2
        inside = (xz[:, :, :, :, None] + y2[None, None, None, None, :]) < radius * radius
        phi[:, b, :] = inside.mean(axis=(2, 3, 4))
    return np.array([i0, j0, k0], dtype=np.int64), phi


# ----------------------------------------------------------------------------- sphere near a wall
# Creeping motion of a sphere (radius a, gap delta = l - a, eps = delta/a) parallel to a plane wall
# in fluid at rest, from Chaoui & Feuillebois (2003) [CF03], who solved the bispherical-coordinate
# problem of O'Neill (1964) and Dean & O'Neill (1963) to high accuracy and give (their section 5)
# small-gap expansions (Tables 11 and 13, eps <= 0.1) and Pade approximants in a/l (Tables 9, 10
# and 12, eps >= 0.01). The leading terms are those of Goldman, Cox & Brenner (1967) Part I.
_CF03_SMALL = {  # sum_k (phi_k eps^k ln eps + c_k eps^k), k = 0..5
    "f_t": ([-8 / 15, -64 / 375, 0.011595712294862, -0.002559314461340, 0.002165777707452,
             0.000351260314552],
            [0.954293724783876, 0.429450132564500, -0.001897844702304, 0.002058408405495,
             0.000096108639584, -0.001248147281379]),
    "c_t": ([-1 / 10, -43 / 250, -0.036913066460225, 0.001486892317125, 0.000012689734456,
             0.000103798994187],
            [-0.192952745666190, 0.100579155700110, 0.094493729126963, 0.003821112414990,
             -0.000819028830091, -0.000097511506358]),
    "c_r": ([-2 / 5, -0.528001276176667, -0.212879560114862, -0.035965644690736,
             -0.006385459746252, 0.000167620439255],
            [0.370892565890165, 0.340079923061464, 0.225531274283815, 0.097897336215370,
             0.005878696055717, 0.001503759398496]),
}
# Pade approximants sum_k p_k (a/l)^k / sum_k q_k (a/l)^k, k = 0..38 (Tables 9, 10; 12 to k = 37)
_CF03_PADE = {
    "f_t": ([1.0, 0.4908044826583015, -5.9089832134410898, -3.5131616290239789,
             15.8084387577986870, 11.3026454259591860, -25.4204600037753040, -22.1471886954821320,
             27.7560683302883220, 29.9526704556636040, -22.5314407803093640, -29.8531751466299120,
             15.1220023457727230, 22.7366718877015930, -9.3218018365645854, -13.5313752142074220,
             5.3051235132574242, 6.4704436057717105, -2.4665892743626681, -2.6437641575552702,
             0.7771314187961326, 1.0105989058549130, -0.0982971888072048, -0.3696484621597229,
             -0.0388403557770505, 0.1178052153278498, 0.0239731345108428, -0.0296092414452849,
             -0.0051932812835911, 0.0051959782885691, 0.0004467306955688, -0.0005090795488796,
             -0.0002283634635380, 0.0001112835192454, 0.0001947778117732, -0.0000777784823648,
             -0.0000608432770399, 0.0000204062418828, 0.0000083269893273],
            [1.0, -0.0716955173416986, -6.1850607349363846, -0.0643585714633657,
             17.6701614844569620, 1.5230014975500095, -31.0142617248087940, -4.9543202018606971,
             37.7762831912656620, 8.6523092950119675, -34.4875979228363790, -9.7299979046697445,
             25.1038379563044960, 7.4296786502390768, -15.2740433268190130, -3.8514631848696728,
             7.9065568461965441, 1.3310163345710742, -3.4254372671567435, -0.3653047198870711,
             1.2135904493519249, 0.1773693978765500, -0.3562252726334449, -0.1215738645617847,
             0.0924829508022898, 0.0570985338450345, -0.0223176692443156, -0.0163260360921365,
             0.0049336345493305, 0.0024740275532692, -0.0007151856250505, -0.0001540322172991,
             -0.0000432110135947, 0.0001218740679878, 0.0000315676817145, -0.0000901590239588,
             0.0000136958535388, 0.0000157506941068, -0.0000020983554747]),
    "c_t": ([0.0, 0.0, 0.0, 0.0, 0.0937500000000000, 0.0354462028356808, -0.5794683008061320,
             -0.1591806968088001, 1.6842716605855981, 0.2590332240370517, -3.0399314551829391,
             -0.0645486159987336, 3.7757798299644287, -0.4424917088086144, -3.3696060827666314,
             0.8677197790058497, 2.1860298844040456, -0.8761868169616034, -1.0192554133470433,
             0.5698017880599795, 0.3294504504024299, -0.2542214172218537, -0.0689937284425019,
             0.0806987107131334, 0.0097549766071051, -0.0201417209825254, -0.0030113344253303,
             0.0057346579076300, 0.0016237250709576, -0.0024134043883321, -0.0002857520641057,
             0.0009078237305454, -0.0001481233143099, -0.0002045995112581, 0.0001062038845836,
             0.0000104657146092, -0.0000268057642468, 0.0000075227992668, -0.0000007108447371],
            [1.0, 0.7530928302472617, -5.6876478972560180, -4.6001625314679311,
             14.7688208805162220, 12.9110364270167750, -23.2985876342930280, -22.2529692918405930,
             25.2949343649485390, 26.5642830424431010, -20.7275046216581170, -23.5088999441590650,
             14.1983612865681630, 16.1120087317810350, -8.9979341047037718, -8.7887426960210036,
             5.4292449518028008, 3.8751690379208039, -2.9222312270789970, -1.3986551339586100,
             1.2921105899769376, 0.4215695555772232, -0.4481976016305430, -0.1083283065391708,
             0.1241851919484450, 0.0237060050706818, -0.0323930735345231, -0.0041438522586214,
             0.0102787025544772, 0.0000794121908992, -0.0034959095257686, 0.0004233705581285,
             0.0009223046179774, -0.0002180191880766, -0.0001333546201417, 0.0000637844613933,
             -0.0000096296739955, -0.0000116959858281, -0.0000022007617119]),
    "c_r": ([1.0, -7.5838964357215906, -4.5207915154522071, 67.1126014324299830,
             36.4257465110401740, -227.5434101958574600, -148.8868387007147800,
             425.6988546482454000, 322.9424771530482900, -511.7610421660615400,
             -433.3830394473827700, 435.5861115275547500, 393.9363791481090400,
             -289.7726603465931700, -257.2538676239515800, 169.8215795297231200,
             127.1823575386862300, -94.8269310329440460, -50.9124722094202300, 48.3584924238158750,
             18.1172702688163230, -20.2524941264342860, -6.1301321875823511, 6.4841086908589745,
             1.8629524433630982, -1.6546410482740759, -0.4418054918716946, 0.4474639134552081,
             0.0855305535945268, -0.1492902692086656, -0.0198209692030472, 0.0387758704005577,
             -0.0004298844398339, -0.0066929563118655, 0.0026047337056495, 0.0008666597716715,
             -0.0005406029268510, -0.0000112860358089],
            [1.0, -7.5838964357215906, -4.5207915154522071, 66.8001014324299830,
             38.7957141472031710, -226.1306628472786400, -169.9181203983491500,
             414.7601777953258900, 394.3029642171122800, -469.1169610571635100,
             -568.1911141292858900, 347.3528087832515900, 559.5050863555197800,
             -177.4883257131791400, -401.8573592578553100, 74.3740852975847130,
             223.4938946349586800, -37.7348164935060740, -103.2373672310176600,
             22.7665029241817970, 42.6727488787292800, -10.3674675169848310, -16.2280741114435580,
             2.4385277545819979, 5.2925499604112982, 0.0727424296455357, -1.2955329800216224,
             -0.1458737659618503, 0.2286349421460986, -0.0234720672648906, -0.0497699599389199,
             0.0277057758052075, 0.0127677985914393, -0.0062955861393704, -0.0007922566399001,
             0.0007258586021021, 0.0000013255383408, 0.0000755918974562]),
}


def sphere_wall_resistance(eps: float) -> dict:
    """Creeping-flow resistance of a sphere near a plane wall at gap eps = delta/a [CF03]:

    translation at U parallel to the wall:  F = -6 pi mu a U f_t,   |T| = 8 pi mu a^2 U c_t
    rotation at Omega about an axis parallel to the wall:  |T| = 8 pi mu a^3 Omega c_r,
    |F| = 6 pi mu a^2 Omega f_r with f_r = (4/3) c_t (reciprocal theorem).

    The torque of a translating sphere turns it towards rolling; the force on a rotating one
    pushes it the way it would roll. eps <= 0.1 uses the small-gap expansion (5.4-5.6), larger
    gaps the Pade approximants (5.1); the two agree to 1e-5 between 0.05 and 0.2."""
    if not eps > 0:
        raise ValueError(f"eps = {eps!r} must be > 0")
    out = {}
    if eps <= 0.1:
        le = math.log(eps)
        for key, (phi, c) in _CF03_SMALL.items():
            out[key] = sum((p * le + q) * eps ** k for k, (p, q) in enumerate(zip(phi, c)))
    else:
        s = 1.0 / (1.0 + eps)
        for key, (num, den) in _CF03_PADE.items():
            out[key] = (sum(v * s ** k for k, v in enumerate(num))
                        / sum(v * s ** k for k, v in enumerate(den)))
    out["f_r"] = 4.0 / 3.0 * out["c_t"]
    return out
