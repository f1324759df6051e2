"""Timoshenko element and cantilever validation against closed-form references.

References (independent of the code under test):
* Euler-Bernoulli cantilever frequency equation, with a tip mass
  1 + cos(bL) cosh(bL) + mu bL (cos(bL) sinh(bL) - sin(bL) cosh(bL)) = 0;
* Timoshenko cantilever: the exact solution of the two field equations
  (matrix exponential of the 4x4 first-order system, clamped-free or tip-mass
  boundary conditions) and its characteristic determinant;
* static tip deflection PL^3/3EI + PL/kGA + qL^4/8EI + qL^2/2kGA;
* SymPy derivatives of the element energy densities.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from flexarm.arm import Arm, Limits, Link, ModelOptions, Payload
from flexarm.dynamics.beam import element_forces
from flexarm.dynamics.flexible import FlexibleModel, build_chain

# paper Table 3, link 2
L, A, RHO, I, E = 1.6, 2.5e-3, 3000.0, 5.2e-7, 3.0e10
K_SHEAR = 5.0 / 6.0


def one_link(G=1.6e10, tip=0.0, elements=4, gravity=0.0, density=RHO, length=L, I2=I):
    link = Link(length=length, area=A, density=density, second_moment=I2, youngs_modulus=E,
                shear_modulus=G, shear_factor=K_SHEAR, elements=elements)
    return Arm(links=(link,), limits=Limits((3.0,), (10.0,), (230.0,)),
               payload=Payload(mass=tip), gravity=gravity)


def fe_frequencies(arm, rotary, large=False, n=2):
    """Lowest n cantilever frequencies (rad/s) of the assembled chain at theta = 0."""
    opts = ModelOptions(kind="small", rotary_inertia=rotary)
    ch = build_chain(arm, opts, large)
    q = np.zeros(ch.n)
    M, _, _ = ch.inertia(q, q)
    _, K, _ = ch.elastic(q)
    M, K = M[1:, 1:], K[1:, 1:]
    if not rotary:  # psi carry no mass: condense them statically
        w, p = np.arange(0, ch.nf, 2), np.arange(1, ch.nf, 2)
        K = K[np.ix_(w, w)] - K[np.ix_(w, p)] @ np.linalg.solve(K[np.ix_(p, p)], K[np.ix_(p, w)])
        M = M[np.ix_(w, w)]
    lam = sla.eigh(K, M, eigvals_only=True)
    return np.sqrt(lam[:n])


def eb_frequencies(mu, n=2):
    """Euler-Bernoulli cantilever with tip mass ratio mu (rad/s)."""
    def f(b):
        c, s, ch, sh = np.cos(b), np.sin(b), np.cosh(b), np.sinh(b)
        return 1 + c * ch + mu * b * (c * sh - s * ch)
    grid = np.linspace(0.1, 12.0, 4000)
    vals = f(grid)
    roots = [brentq(f, grid[i], grid[i + 1]) for i in range(len(grid) - 1)
             if np.sign(vals[i]) != np.sign(vals[i + 1])][:n]
    return np.array(roots) ** 2 * np.sqrt(E * I / (RHO * A * L**4))


def timoshenko_frequencies(G, tip, rotary, n=2, wmax=2000.0):
    """Exact Timoshenko cantilever frequencies (rad/s) from the field equations."""
    kGA, EI, rA = K_SHEAR * G * A, E * I, RHO * A
    rI = RHO * I if rotary else 0.0

    def det(om):
        """The frequency determinant at the frequencies ``om`` (scalar or (k,))."""
        om = np.atleast_1d(np.asarray(om, float))
        Am = np.zeros((om.size, 4, 4))
        Am[:, 0, 2] = Am[:, 1, 3] = Am[:, 2, 3] = 1.0
        Am[:, 2, 0] = -rA * om**2 / kGA
        Am[:, 3, 1] = (kGA - rI * om**2) / EI
        Am[:, 3, 2] = -kGA / EI
        Y = sla.expm(Am * L)[:, :, 2:]          # w(0) = psi(0) = 0; expm of the stack
        bc = np.stack([Y[:, 3], kGA * (Y[:, 2] - Y[:, 1]) - (tip * om**2)[:, None] * Y[:, 0]],
                      axis=1)
        return np.linalg.det(bc)

    # scan a fixed grid for sign changes, in chunks, until the lowest n roots are found
    grid = np.linspace(1.0, wmax, 3000)
    roots: list[float] = []
    for lo in range(0, grid.size - 1, 150):
        g = grid[lo:lo + 151]
        vals = det(g)
        roots += [brentq(lambda o: det(o)[0], g[i], g[i + 1]) for i in range(g.size - 1)
                  if np.sign(vals[i]) != np.sign(vals[i + 1])]
        if len(roots) >= n:
            break
    return np.array(roots[:n])


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_frequencies_euler_bernoulli(mu):
    """Slender link (G = 1.6e10, shear negligible): EB frequencies, converging, <= 0.5 % at 16."""
    m_beam = RHO * A * L
    ref = eb_frequencies(mu)
    errs = []
    for ne in (4, 8, 16):
        fe = fe_frequencies(one_link(G=1.6e14, tip=mu * m_beam, elements=ne), rotary=False)
        errs.append(np.abs(fe / ref - 1))
    errs = np.array(errs)
    assert np.all(errs[1:] < errs[:-1])          # refinement converges (both modes)
    assert np.all(errs[-1] <= 5e-3)


@pytest.mark.parametrize("rotary", [False, True])
@pytest.mark.parametrize("mu", [0.0, 0.5])
@pytest.mark.parametrize("G", [1.6e6, 1.6e8, 1.6e10])
def test_frequencies_timoshenko(G, mu, rotary):
    """Shear-flexible link: exact Timoshenko frequencies, converging, <= 0.5 % at 16."""
    m_beam = RHO * A * L
    ref = timoshenko_frequencies(G, mu * m_beam, rotary)
    errs = []
    for ne in (4, 8, 16):
        fe = fe_frequencies(one_link(G=G, tip=mu * m_beam, elements=ne), rotary=rotary)
        errs.append(np.abs(fe / ref - 1))
    errs = np.array(errs)
    assert np.all(errs[1:] <= errs[:-1] + 1e-12)
    assert np.all(errs[-1] <= 5e-3)


@pytest.mark.parametrize(("kind", "G"), [("small", 1.6e10), ("small", 1.6e6), ("large", 1.6e10)])
def test_static_tip_deflection(kind, G):
    """Cantilever under its weight and a tip load vs the closed-form Timoshenko value.

    (The large model is compared at a small deflection only: its axial Green
    strain E0 = w_x^2/2 with no axial displacement stiffens it at large ones.)"""
    P_mass = 2.0
    arm = one_link(G=G, tip=P_mass, elements=16, gravity=9.81, density=30.0)
    model = FlexibleModel(options=ModelOptions(kind=kind), name=kind)
    qf, _ = model.static_state(arm, [0.0])
    q, P = 30.0 * A * 9.81, P_mass * 9.81
    EI, kGA = E * I, K_SHEAR * G * A
    ref = -(P * L**3 / (3 * EI) + P * L / kGA + q * L**4 / (8 * EI) + q * L**2 / (2 * kGA))
    assert qf[-2] == pytest.approx(ref, rel=1e-3 if kind == "small" else 1e-2)


def test_shear_locking_avoided():
    """A slender cantilever (L/h ~ 2000) converges to Euler-Bernoulli with reduced
    integration of the shear term; fully integrated linear elements lock."""
    I_s, G = 1e-12, 1.6e10                       # very slender section
    arm1 = lambda ne: one_link(G=G, tip=1.0, elements=ne, gravity=9.81, density=1e-3, I2=I_s)  # noqa: E731
    P = 9.81
    ref = -P * L**3 / (3 * E * I_s)
    ratios, locked = [], []
    for ne in (4, 8, 16):
        arm = arm1(ne)
        for integ, store in (("reduced", ratios), ("full", locked)):
            ch = build_chain(arm, ModelOptions(kind="small"), False, shear_integration=integ)
            q = np.zeros(ch.n)
            M, h, _ = ch.inertia(q, q)
            _, K, _ = ch.elastic(q)
            u = np.linalg.solve(K[1:, 1:], -h[1:])
            store.append(u[-2] / ref)
    ratios, locked = np.array(ratios), np.array(locked)
    assert np.all(np.abs(ratios - 1) < [0.02, 0.005, 0.002])
    assert np.all(np.diff(np.abs(ratios - 1)) < 0)
    assert np.all(locked < 1e-3)                 # the locked element is ~1000x too stiff


def _sympy_density():
    sp = pytest.importorskip("sympy")
    wx, psi, psx, EA, EI, kGA = sp.symbols("wx psi psx EA EI kGA")
    E0 = wx**2 / 2
    Kb = -psx * (sp.cos(psi) + wx * sp.sin(psi))
    gam = -sp.sin(psi) + wx * sp.cos(psi)
    parts = {"axial": EA * E0**2 / 2, "bending": EI * Kb**2 / 2, "shear": kGA * gam**2 / 2}
    return sp, (wx, psi, psx, EA, EI, kGA), parts


@pytest.mark.parametrize("large", [0, 1])
def test_element_forces_against_sympy(large, rng):
    """Element energy, forces and tangent vs SymPy differentiation of eq. (2.2)/(2.5)."""
    sp, (wx, psi, psx, EA_, EI_, kGA_), parts = _sympy_density()
    if not large:
        parts = {"bending": EI_ * psx**2 / 2, "shear": kGA_ * (wx - psi) ** 2 / 2}
    u = sp.symbols("wa pa wb pb")
    h = 0.3
    r3 = 1 / sp.sqrt(3)
    vals = {EA_: 7.5e7, EI_: 1.56e4, kGA_: 3.3e5}

    def at(xi):
        return {wx: (u[2] - u[0]) / h, psi: (1 - xi) * u[1] + xi * u[3],
                psx: (u[3] - u[1]) / h}

    U = 0
    for name, dens in parts.items():
        if name == "bending":
            U += sum(h / 2 * dens.subs(at(x)) for x in ((1 - r3) / 2, (1 + r3) / 2))
        else:
            U += h * dens.subs(at(sp.Rational(1, 2)))
    U = U.subs(vals)
    grad = [sp.diff(U, a) for a in u]
    hess = [[sp.diff(g, b) for b in u] for g in grad]
    fU = sp.lambdify(u, U)
    fg = sp.lambdify(u, grad)
    fh = sp.lambdify(u, hess)
    for _ in range(3):
        ue = rng.normal(scale=0.2, size=4)
        f, K = np.empty(4), np.empty((4, 4))
        Ue = element_forces(ue, h, vals[EA_], vals[EI_], vals[kGA_], large, 0, f, K)
        assert Ue == pytest.approx(float(fU(*ue)), rel=1e-12)
        np.testing.assert_allclose(f, np.array(fg(*ue), dtype=float), rtol=1e-10, atol=1e-6)
        np.testing.assert_allclose(K, np.array(fh(*ue), dtype=float), rtol=1e-10, atol=1e-4)


def test_small_and_large_strain_agree_at_small_amplitude(rng):
    """Green-strain energy -> linear Timoshenko energy as the amplitude -> 0."""
    f, K = np.empty(4), np.empty((4, 4))
    ue = rng.normal(size=4)
    for amp, tol in ((1e-4, 1e-3), (1e-2, 5e-2)):
        Us = element_forces(amp * ue, 0.2, 7.5e7, 1.56e4, 3.3e5, 0, 0, f, K)
        Ul = element_forces(amp * ue, 0.2, 7.5e7, 1.56e4, 3.3e5, 1, 0, f, K)
        assert abs(Ul / Us - 1) < tol
    Us = element_forces(0.3 * ue, 0.2, 7.5e7, 1.56e4, 3.3e5, 0, 0, f, K)
    Ul = element_forces(0.3 * ue, 0.2, 7.5e7, 1.56e4, 3.3e5, 1, 0, f, K)
    assert abs(Ul / Us - 1) > 0.05
