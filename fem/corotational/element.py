"""The planar corotational Euler-Bernoulli beam element (Crisfield 1991, ch. 7; Battini 2002, ch. 2).

Each element has two nodes with global displacements and rotations p = (u1, w1, theta1, u2, w2,
theta2); theta is the change of the node's rotation from the reference state, so beams meeting
at any angle share a node and its rotation (a rigid junction without a constraint). The
element's rigid motion is split off by the corotated frame through the current chord:

    l = |x2 - x1|,  (c, s) = (x2 - x1) / l,  alpha = beta - beta0   (rigid rotation of the chord)

and the local (deformational) coordinates are the stretch and the two end rotations relative to
the chord,

    u_l = l - l0,  theta_1l = theta1 - alpha,  theta_2l = theta2 - alpha

(wrapped to (-pi, pi]: the local rotations are small, the rigid ones may turn several times).
In the corotated frame the element is a shallow arch (Battini 2002, ch. 2; Crisfield 1991,
ch. 7): linear axial and cubic Hermite transverse fields with the axial strain
eps = u_l / l0 + (2 th1l^2 - th1l th2l + 2 th2l^2) / 30 (the mean of u' + 1/2 w'^2), local
energy U = 1/2 EA l0 eps^2 + EI / l0 (2 th1l^2 + 2 th1l th2l + 2 th2l^2), local forces
N = EA eps, M1 = EI/l0 (4 th1l + 2 th2l) + N l0 d eps / d th1l, M2 likewise. (``arch = 0``
gives the linear local strain eps = u_l / l0: 2nd instead of 4th order in the static
benchmarks, tests/test_corotational.py.) The global internal force and its consistent tangent
are (Battini 2002, ch. 2)

    f = B^T f_l,   K = B^T K_l B + z z^T N / l + (r z^T + z r^T)(M1 + M2) / l^2

with f_l = (N, M1, M2), K_l the Hessian of U, r = (-c, -s, 0, c, s, 0), z = (s, -c, 0, -s, c, 0)
and B the rows r, e3 - z/l, e6 - z/l. The element is exact for rigid motions of any size and
converges to the geometrically exact Euler-Bernoulli beam under refinement.

Inertia (the dynamic formulation). The kinetic energy is taken as T = 1/2 p_dot^T M p_dot with
the constant consistent mass matrix of the element in its reference orientation (linear axial,
cubic Hermite transverse interpolation of the *global* velocities, theta_dot as the slope rate).
Le, Battini & Hjiaj (2011) derive the full inertia of the corotational cubic field; this model
keeps its rotation-independent part only. It is exact for translations and for the linear
(small-rotation) dynamics -- the modal analysis is the standard consistent one -- and gives the
inertia force M p_ddot with the exact tangent M: no centrifugal or Coriolis vectors. What it
neglects is the dependence of the interpolated velocity field on the element's rigid rotation
alpha: the velocity of the local cubic deflection w_l(x) e2(alpha) as e2 turns, and the
difference theta_dot - alpha_dot cos(alpha) in the Hermite bubbles. Both are of the order of the
element's local deflection (O(h^2) of the curvature) times its rotation, so they vanish under
refinement. Measured bounds (tests/test_corotational.py): the kinetic energy of the full
corotational field differs from 1/2 p_dot^T M p_dot by 1.4e-5 (8 elements per 0.3 m) and
3.4e-6 (16) on the T-beam's orbit at Omega = 32.34 rad/s, w0 = 0.0008 m
(:func:`fem.corotational.fields.kinetic_energy_gap`), and at large rotation (junction turning
by ~0.35 rad) the histories follow exudyn's ANCF model, whose inertia is exact for its
interpolation, to the meshes' accuracy.

Damping (13) acts on the transverse velocity of each beam relative to the base, v_dot =
n . (d_dot - d_base_dot) along the beam's normal, discretized with the same Hermite
interpolation (c int N^T N dx on (v1, theta1, v2, theta2)): a constant matrix, exactly the ANCF
model's consistent damping in :mod:`fem.build`.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _wrap(a):
    """a shifted by a multiple of 2 pi into [-pi, pi] (no trigonometric calls in the hot loop)."""
    return a - _TWO_PI * math.floor(a / _TWO_PI + 0.5)


@njit(cache=True)
def local_state(ref, p):
    """Chord and local coordinates of one element.

    Parameters
    ----------
    ref : ndarray (3,)
        l0, cos(beta0), sin(beta0): reference length and direction of the chord.
    p : ndarray (6,)
        Element displacements (u1, w1, theta1, u2, w2, theta2).

    Returns
    -------
    l, c, s, u_l, th1, th2 : float
    """
    l0, c0, s0 = ref[0], ref[1], ref[2]
    du, dw = p[3] - p[0], p[4] - p[1]
    dx, dz = l0 * c0 + du, l0 * s0 + dw
    l = math.sqrt(dx * dx + dz * dz)
    # l - l0 without cancellation: (l^2 - l0^2) / (l + l0)
    u_l = (2.0 * l0 * (c0 * du + s0 * dw) + du * du + dw * dw) / (l + l0)
    c, s = dx / l, dz / l
    alpha = math.atan2(c0 * s - s0 * c, c0 * c + s0 * s)
    return l, c, s, u_l, _wrap(p[2] - alpha), _wrap(p[5] - alpha)


@njit(cache=True)
def _strain(l0, u_l, t1, t2, arch):
    """Axial strain of the element: u_l / l0, plus with ``arch`` = 1 the shallow-arch term
    1/l0 int 1/2 w_l'^2 dx = (2 th1^2 - th1 th2 + 2 th2^2) / 30 of the cubic local deflection."""
    return u_l / l0 + arch * (2.0 * t1 * t1 - t1 * t2 + 2.0 * t2 * t2) / 30.0


@njit(cache=True)
def element_energy(ref, prop, p):
    """Strain energy 1/2 EA l0 eps^2 + EI / l0 (2 th1^2 + 2 th1 th2 + 2 th2^2); prop = (EA, EI,
    arch)."""
    l0, EA, EI, arch = ref[0], prop[0], prop[1], prop[2]
    l, c, s, u_l, t1, t2 = local_state(ref, p)
    eps = _strain(l0, u_l, t1, t2, arch)
    return 0.5 * EA * l0 * eps * eps + EI / l0 * (2.0 * t1 * t1 + 2.0 * t1 * t2 + 2.0 * t2 * t2)


@njit(cache=True)
def element_force_tangent(ref, prop, p, f, K, tangent):
    """Internal force f (6,) and, if ``tangent``, the consistent tangent K (6, 6) (overwritten);
    prop = (EA, EI, arch).

    Local forces (the gradient of the local energy): N = EA eps, M1 = EI/l0 (4 th1 + 2 th2) +
    N l0 d eps/d th1, M2 likewise; K_l its Hessian (Battini 2002, ch. 2, shallow arch). With the
    rows r, b1 = e3 - z/l, b2 = e6 - z/l of B and (A, P, Q)_j = K_l (r_j, b1_j, b2_j), the
    tangent of the module docstring is K_ij = r_i (A_j + g z_j) + z_i (N/l z_j + g r_j) +
    b1_i P_j + b2_i Q_j, g = (M1 + M2) / l^2: 4 products per entry.
    """
    l0, EA, EI, arch = ref[0], prop[0], prop[1], prop[2]
    l, c, s, u_l, t1, t2 = local_state(ref, p)
    eps = _strain(l0, u_l, t1, t2, arch)
    N = EA * eps
    k = EI / l0
    e1 = arch * (4.0 * t1 - t2) / 30.0           # d eps / d th1
    e2 = arch * (4.0 * t2 - t1) / 30.0           # d eps / d th2
    M1 = k * (4.0 * t1 + 2.0 * t2) + N * l0 * e1
    M2 = k * (2.0 * t1 + 4.0 * t2) + N * l0 * e2
    zl0, zl1 = s / l, -c / l                 # z / l (entries 0, 1; 3, 4 are their negatives)
    # f = r N + b1 M1 + b2 M2
    Mz = M1 + M2
    f[0] = -c * N - zl0 * Mz
    f[1] = -s * N - zl1 * Mz
    f[2] = M1
    f[3] = c * N + zl0 * Mz
    f[4] = s * N + zl1 * Mz
    f[5] = M2
    if not tangent:
        return
    # local Hessian
    kuu = EA / l0
    ku1, ku2 = EA * e1, EA * e2
    k11 = 4.0 * k + EA * l0 * e1 * e1 + N * l0 * arch * 4.0 / 30.0
    k12 = 2.0 * k + EA * l0 * e1 * e2 - N * l0 * arch / 30.0
    k22 = 4.0 * k + EA * l0 * e2 * e2 + N * l0 * arch * 4.0 / 30.0
    r = (-c, -s, 0.0, c, s, 0.0)
    z = (s, -c, 0.0, -s, c, 0.0)
    b1 = (-zl0, -zl1, 1.0, zl0, zl1, 0.0)
    b2 = (-zl0, -zl1, 0.0, zl0, zl1, 1.0)
    gz = N / l
    gm = Mz / (l * l)
    for j in range(6):
        Aj = kuu * r[j] + ku1 * b1[j] + ku2 * b2[j] + gm * z[j]
        Pj = ku1 * r[j] + k11 * b1[j] + k12 * b2[j]
        Qj = ku2 * r[j] + k12 * b1[j] + k22 * b2[j]
        wj = gz * z[j] + gm * r[j]
        for i in range(6):
            K[i, j] = r[i] * Aj + z[i] * wj + b1[i] * Pj + b2[i] * Qj


def _hermite_matrix(le: float) -> np.ndarray:
    """int_0^le N^T N dx of the cubic Hermite functions on (w1, theta1, w2, theta2)."""
    return le / 420.0 * np.array([[156.0, 22 * le, 54.0, -13 * le],
                                  [22 * le, 4 * le * le, 13 * le, -3 * le * le],
                                  [54.0, 13 * le, 156.0, -22 * le],
                                  [-13 * le, -3 * le * le, -22 * le, 4 * le * le]])


def _rotation(c0: float, s0: float) -> np.ndarray:
    """Local (axial, transverse, rotation) per node from global (x, y, theta): p_l = R p."""
    r = np.array([[c0, s0, 0.0], [-s0, c0, 0.0], [0.0, 0.0, 1.0]])
    R = np.zeros((6, 6))
    R[:3, :3] = R[3:, 3:] = r
    return R


def element_mass(l0: float, c0: float, s0: float, rhoA: float) -> np.ndarray:
    """Constant consistent mass matrix (6, 6) in global coordinates: rho A int N^T N with
    linear axial and cubic Hermite transverse functions in the reference orientation."""
    Ml = np.zeros((6, 6))
    Ml[np.ix_([0, 3], [0, 3])] = rhoA * l0 / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    Ml[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = rhoA * _hermite_matrix(l0)
    R = _rotation(c0, s0)
    return R.T @ Ml @ R


def element_damping(l0: float, c0: float, s0: float, c: float) -> np.ndarray:
    """Damping (13) on the element: c int N^T N dx of the transverse Hermite field along the
    reference normal (6, 6), global coordinates; no axial damping."""
    Dl = np.zeros((6, 6))
    Dl[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = c * _hermite_matrix(l0)
    R = _rotation(c0, s0)
    return R.T @ Dl @ R
