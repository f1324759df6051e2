"""Timoshenko beam element with linear shape functions (paper eqs. 2.1, 2.2, 2.5, 5.1).

Each element of length ``h`` has two nodes with the nodal coordinates
``u_e = (w_a, psi_a, w_b, psi_b)``; inside it (eq. 5.1)

.. math:: w(x) = N_a w_a + N_b w_b, \\quad \\psi(x) = N_a \\psi_a + N_b \\psi_b,
          \\quad N_a = 1 - x/h, \\; N_b = x/h .

Strain energy per unit length, written in the three "strain inputs"
``(w_x, psi, psi_x)`` that are linear in ``u_e`` (``= B(x) u_e``):

small deformation (linear Timoshenko beam)
    ``1/2 EI psi_x^2 + 1/2 kGA c^2 (w_x - psi)^2``
large deformation (Green strains of eq. 2.2)
    ``1/2 EA E0^2 + 1/2 EI K_b^2 + 1/2 kGA c^2 (-sin psi + w_x cos psi)^2`` with
    ``E0 = w_x^2 / 2`` and ``K_b = -psi_x (cos psi + w_x sin psi)``.

``c = 1`` is the standard Timoshenko (engineering) shear strain gamma; the
paper's literal ``1/2 kGA Lambda^2`` with ``Lambda = E12 = gamma / 2`` is
``c = 1/2`` (ERRATA item 4). The factor ``c^2`` is folded into the ``kGA``
argument of the kernels (see :func:`shear_stiffness`).

Shear locking: the shear term is integrated with one Gauss point at the element
midpoint (selective reduced integration) and its stiffness carries MacNeal's
residual bending flexibility (:func:`shear_stiffness`); bending uses two Gauss
points (exact for the small model), the axial term one (it is constant in the
element).
``full_shear=True`` integrates the shear term with two points: that element
locks and is only there for the locking test.

Two implementations of the same element: :func:`element_forces_ws` evaluates the
densities generically (``f = sum w B^T g``, ``K = sum w B^T H B``, any shear rule)
and is the reference; :func:`element_forces_reduced` is the closed form of the
default rule (one-point shear), used by the time integrator, equal to it to
rounding (``tests/dynamics/test_fast_integrator.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "GAUSS2",
    "element_forces",
    "element_forces_reduced",
    "shear_stiffness",
]

#: Two-point Gauss rule on [0, 1]: (abscissae, weights).
GAUSS2 = (np.array([0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0)]), np.array([0.5, 0.5]))


def shear_stiffness(k: float, G: float, A: float, convention: str, EI: float = 0.0,
                    h: float = 0.0, residual_bending: bool = False) -> float:
    """Effective shear stiffness of the element, kGA c^2 (c = 1 standard, 1/2 paper).

    With ``residual_bending`` (the default of the models) MacNeal's residual
    bending flexibility is added, ``1/kGA* = 1/(kGA c^2) + h^2/(12 EI)``: the
    one-point-shear linear element then has the stiffness matrix of the exact
    Timoshenko beam element (nodally exact statics for end loads), which
    removes the O(h^2) over-stiffness of reduced integration for slender
    elements; for shear-dominated elements it changes nothing.
    """
    c = 1.0 if convention == "standard" else 0.5
    kga = k * G * A * c * c
    if residual_bending and EI > 0.0 and h > 0.0:
        kga = 1.0 / (1.0 / kga + h * h / (12.0 * EI))
    return kga


@njit(cache=True)
def _density(wx, psi, psx, EI, kGA, large, g, H, part):
    """Energy density of one part (0 axial, 1 bending, 2 shear) and its derivatives.

    g (3,) and H (3, 3) receive the gradient and Hessian with respect to
    (w_x, psi, psi_x); returns the energy per unit length.
    """
    for a in range(3):
        g[a] = 0.0
        for b in range(3):
            H[a, b] = 0.0
    if not large:
        if part == 1:
            g[2] = EI * psx
            H[2, 2] = EI
            return 0.5 * EI * psx * psx
        if part == 2:
            gam = wx - psi
            g[0] = kGA * gam
            g[1] = -kGA * gam
            H[0, 0] = kGA
            H[0, 1] = -kGA
            H[1, 0] = -kGA
            H[1, 1] = kGA
            return 0.5 * kGA * gam * gam
        return 0.0
    c = math.cos(psi)
    s = math.sin(psi)
    if part == 0:  # EI argument carries EA here
        EA = EI
        g[0] = 0.5 * EA * wx ** 3
        H[0, 0] = 1.5 * EA * wx * wx
        return 0.125 * EA * wx ** 4
    if part == 1:
        F = c + wx * s            # K_b = -psi_x F
        Gp = -s + wx * c          # dF/dpsi
        g[0] = EI * psx * psx * F * s
        g[1] = EI * psx * psx * F * Gp
        g[2] = EI * psx * F * F
        H[0, 0] = EI * psx * psx * s * s
        H[0, 1] = EI * psx * psx * (Gp * s + F * c)
        H[0, 2] = 2.0 * EI * psx * F * s
        H[1, 1] = EI * psx * psx * (Gp * Gp - F * F)
        H[1, 2] = 2.0 * EI * psx * F * Gp
        H[2, 2] = EI * F * F
        H[1, 0] = H[0, 1]
        H[2, 0] = H[0, 2]
        H[2, 1] = H[1, 2]
        return 0.5 * EI * psx * psx * F * F
    # shear: gamma = -sin psi + w_x cos psi
    gam = -s + wx * c
    d0 = c
    d1 = -c - wx * s
    g[0] = kGA * gam * d0
    g[1] = kGA * gam * d1
    H[0, 0] = kGA * d0 * d0
    H[0, 1] = kGA * (d0 * d1 - gam * s)
    H[1, 0] = H[0, 1]
    H[1, 1] = kGA * (d1 * d1 - gam * gam)
    return 0.5 * kGA * gam * gam


@njit(cache=True)
def element_forces(u, h, EA, EI, kGA, large, full_shear, f, K):
    """Internal forces and tangent stiffness of one element (see :func:`element_forces_ws`)."""
    return element_forces_ws(u, h, EA, EI, kGA, large, full_shear, f, K, np.empty(3),
                             np.empty((3, 3)), np.zeros((3, 4)), 1)


@njit(cache=True)
def element_forces_ws(u, h, EA, EI, kGA, large, full_shear, f, K, g, H, B, tangent):
    """Internal forces and tangent stiffness of one element.

    Parameters
    ----------
    u : array (4,)
        (w_a, psi_a, w_b, psi_b).
    h : float
        Element length.
    EA, EI, kGA : float
        Axial, bending and effective shear stiffness (kGA c^2).
    large : int
        1 for the Green-strain (large-deformation) energy, 0 for the linear beam.
    full_shear : int
        1 integrates shear with two Gauss points (locks; test only).
    f : array (4,), K : array (4, 4)
        Output: dU/du and d2U/du2 (overwritten).
    g (3,), H (3, 3), B (3, 4) : arrays
        Workspace (B zero on entry).
    tangent : int
        0 skips the tangent K (left untouched).

    Returns
    -------
    float
        Element strain energy U_e.
    """
    for a in range(4):
        f[a] = 0.0
        if tangent:
            for b in range(4):
                K[a, b] = 0.0
    wx = (u[2] - u[0]) / h
    psx = (u[3] - u[1]) / h
    r3 = 0.5 / math.sqrt(3.0)
    U = 0.0
    for part in range(3):
        if part == 0 and not large:
            continue
        if part == 2 and not full_shear:
            npt = 1
        elif part == 0:
            npt = 1
        else:
            npt = 2
        for ip in range(npt):
            if npt == 1:
                xi = 0.5
                wt = h
            else:
                xi = 0.5 - r3 if ip == 0 else 0.5 + r3
                wt = 0.5 * h
            Na = 1.0 - xi
            Nb = xi
            psi = Na * u[1] + Nb * u[3]
            stiff = EA if part == 0 else EI
            U += wt * _density(wx, psi, psx, stiff, kGA, large, g, H, part)
            B[0, 0] = -1.0 / h
            B[0, 2] = 1.0 / h
            B[1, 1] = Na
            B[1, 3] = Nb
            B[2, 1] = -1.0 / h
            B[2, 3] = 1.0 / h
            for a in range(4):
                acc = 0.0
                for r in range(3):
                    acc += B[r, a] * g[r]
                f[a] += wt * acc
            if not tangent:
                continue
            for a in range(4):
                ha0 = H[0, 0] * B[0, a] + H[0, 1] * B[1, a] + H[0, 2] * B[2, a]
                ha1 = H[1, 0] * B[0, a] + H[1, 1] * B[1, a] + H[1, 2] * B[2, a]
                ha2 = H[2, 0] * B[0, a] + H[2, 1] * B[1, a] + H[2, 2] * B[2, a]
                for b in range(4):
                    K[a, b] += wt * (B[0, b] * ha0 + B[1, b] * ha1 + B[2, b] * ha2)
    return U


_R3 = 0.5 / math.sqrt(3.0)


@njit(cache=True, inline="always")
def _add_btHb(Ke, wt, Na, Nb, ih, H00, H01, H02, H11, H12, H22):
    """Upper triangle of ``Ke += wt B^T H B`` for one quadrature point.

    B (3, 4) maps ``u_e`` to the strain inputs ``(w_x, psi, psi_x)``; its columns are
    ``(-1/h, 0, 0), (0, N_a, -1/h), (1/h, 0, 0), (0, N_b, 1/h)`` (``ih = 1/h``) and H
    is symmetric (its six distinct entries are passed).
    """
    p0 = -ih * H00                      # H b_0 (H b_2 = -H b_0)
    p1 = -ih * H01
    p2 = -ih * H02
    q0 = Na * H01 - ih * H02            # H b_1
    q1 = Na * H11 - ih * H12
    q2 = Na * H12 - ih * H22
    r0 = Nb * H01 + ih * H02            # H b_3
    r1 = Nb * H11 + ih * H12
    r2 = Nb * H12 + ih * H22
    k00 = -ih * p0
    Ke[0, 0] += wt * k00
    Ke[0, 1] += wt * (-ih * q0)
    Ke[0, 2] -= wt * k00
    Ke[0, 3] += wt * (-ih * r0)
    Ke[1, 1] += wt * (Na * q1 - ih * q2)
    Ke[1, 2] += wt * (-Na * p1 + ih * p2)
    Ke[1, 3] += wt * (Na * r1 - ih * r2)
    Ke[2, 2] += wt * k00
    Ke[2, 3] += wt * (ih * r0)
    Ke[3, 3] += wt * (Nb * r1 + ih * r2)


@njit(cache=True)
def element_forces_reduced(wa, pa, wb, pb, h, EA, EI, kGA, large, f, K, tangent):
    """Internal forces and tangent of one element, closed form of the default rule.

    The same energy as :func:`element_forces_ws` with ``full_shear = 0``: bending at
    the two Gauss points, axial and shear at the midpoint, written out for the
    two strain measures (no generic density/B-matrix loops, no work arrays). The
    bending points' ``cos, sin`` of ``psi = psi_m -/+ d`` come from those of the
    midpoint ``psi_m`` and of ``d = (psi_b - psi_a) / (2 sqrt 3)`` by the addition
    theorems, so one element takes two sine/cosine pairs instead of three.

    Parameters
    ----------
    wa, pa, wb, pb : float
        Nodal coordinates ``u_e = (w_a, psi_a, w_b, psi_b)``.
    h : float
        Element length.
    EA, EI, kGA : float
        Axial, bending and effective shear stiffness (kGA c^2).
    large : int
        1 for the Green-strain (large-deformation) energy, 0 for the linear beam.
    f : array (4,), K : array (4, 4)
        Output: dU/du and d2U/du2 (overwritten; K only if ``tangent``).
    tangent : int
        0 skips the tangent K (left untouched).

    Returns
    -------
    float
        Element strain energy U_e.
    """
    U, f[0], f[1], f[2], f[3] = element_terms_reduced(wa, pa, wb, pb, h, EA, EI, kGA, large, K,
                                                       tangent)
    return U


@njit(cache=True, inline="always")
def element_terms_reduced(wa, pa, wb, pb, h, EA, EI, kGA, large, K, tangent):
    """:func:`element_forces_reduced` returning ``(U, f_0, f_1, f_2, f_3)`` (inlined into
    the chain assembly: no array for the forces)."""
    ih = 1.0 / h
    wx = (wb - wa) * ih
    psx = (pb - pa) * ih
    pm = 0.5 * (pa + pb)
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    f3 = 0.0
    if tangent:
        for a in range(4):
            for b in range(4):
                K[a, b] = 0.0
    U = 0.0
    if large:
        cm = math.cos(pm)
        sm = math.sin(pm)
        if EA != 0.0:               # axial, one point: 1/8 EA w_x^4
            U += h * 0.125 * EA * wx ** 4
            g0 = 0.5 * EA * wx ** 3
            f0 -= g0
            f2 += g0
            if tangent:
                _add_btHb(K, h, 0.5, 0.5, ih, 1.5 * EA * wx * wx, 0.0, 0.0, 0.0, 0.0, 0.0)
        d = _R3 * (pb - pa)
        cd = math.cos(d)
        sd = math.sin(d)
        wt = 0.5 * h
        ps2 = psx * psx
        for ip in range(2):         # bending, two points: 1/2 EI psi_x^2 (cos psi + w_x sin psi)^2
            sg = -1.0 if ip == 0 else 1.0
            Na = 0.5 - sg * _R3
            Nb = 0.5 + sg * _R3
            c = cm * cd - sg * sm * sd
            s = sm * cd + sg * cm * sd
            F = c + wx * s
            Gp = -s + wx * c
            U += wt * 0.5 * EI * ps2 * F * F
            g0 = EI * ps2 * F * s
            g1 = EI * ps2 * F * Gp
            g2 = EI * psx * F * F
            f0 -= wt * ih * g0
            f1 += wt * (Na * g1 - ih * g2)
            f2 += wt * ih * g0
            f3 += wt * (Nb * g1 + ih * g2)
            if tangent:
                _add_btHb(K, wt, Na, Nb, ih, EI * ps2 * s * s, EI * ps2 * (Gp * s + F * c),
                          2.0 * EI * psx * F * s, EI * ps2 * (Gp * Gp - F * F),
                          2.0 * EI * psx * F * Gp, EI * F * F)
        gam = -sm + wx * cm         # shear, one point: 1/2 kGA (-sin psi + w_x cos psi)^2
        d1 = -cm - wx * sm
        U += h * 0.5 * kGA * gam * gam
        g0 = kGA * gam * cm
        g1 = kGA * gam * d1
        f0 -= g0
        f1 += 0.5 * h * g1
        f2 += g0
        f3 += 0.5 * h * g1
        if tangent:
            _add_btHb(K, h, 0.5, 0.5, ih, kGA * cm * cm, kGA * (cm * d1 - gam * sm), 0.0,
                      kGA * (d1 * d1 - gam * gam), 0.0, 0.0)
    else:
        U += h * 0.5 * EI * psx * psx   # bending (constant: both points alike)
        g2 = EI * psx
        f1 -= g2
        f3 += g2
        gam = wx - pm                   # shear at the midpoint
        U += h * 0.5 * kGA * gam * gam
        g0 = kGA * gam
        f0 -= g0
        f1 -= 0.5 * h * g0
        f2 += g0
        f3 -= 0.5 * h * g0
        if tangent:
            _add_btHb(K, h, 0.5, 0.5, ih, kGA, -kGA, 0.0, kGA, 0.0, EI)
    if tangent:
        for a in range(1, 4):
            for b in range(a):
                K[a, b] = K[b, a]
    return U, f0, f1, f2, f3
