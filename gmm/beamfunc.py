"""Solutions of the beam equation E I phi'''' = omega^2 rho phi (30) and their derivatives.

The general solution (31) is phi(x) = B cos(beta x) + C sin(beta x) + D cosh(beta x) + G sinh(beta x)
with beta = (rho omega^2 / E I)^(1/4). Three bases of the same four-dimensional space are offered,
because no single one is well conditioned for every beta*l:

``"paper"``
    cos, sin, cosh, sinh -- the paper's (31); Appendix A is written in it.
``"exp"``
    cos(beta x), sin(beta x), exp(-beta x), exp(beta (x - l)). Bounded by 1 on [0, l] for every
    beta*l, so no cancellation between cosh and sinh at high modes.
``"krylov"``
    The Krylov-Duncan functions S, T, U, V (cosh +- cos, sinh +- sin combinations scaled so they
    tend to 1, x, x^2/2, x^3/6 as beta -> 0): well conditioned for beta*l << 1, where the other
    two bases become nearly linearly dependent (very short beams).

All functions are vectorized over ``x``; derivatives of order 0..4 are analytic.
"""
from __future__ import annotations

import numpy as np

BASES = ("paper", "exp", "krylov")

#: beta*l below which a beam's modes are written in the Krylov-Duncan basis
KRYLOV_BELOW = 1.0


def _trig(beta, x, k):
    """d^k/dx^k of cos(beta x) and sin(beta x)."""
    arg = beta * x + 0.5 * np.pi * k
    return beta**k * np.cos(arg), beta**k * np.sin(arg)


def _hyp(beta, x, k):
    """d^k/dx^k of cosh(beta x) and sinh(beta x)."""
    ch, sh = np.cosh(beta * x), np.sinh(beta * x)
    if k % 2:
        ch, sh = sh, ch
    return beta**k * ch, beta**k * sh


def basis(beta: float, x, k: int = 0, kind: str = "exp", length: float | None = None) -> np.ndarray:
    """The four basis functions (or their k-th derivatives) at points x.

    Parameters
    ----------
    beta : float or array_like
        Wavenumber beta = (rho omega^2 / EI)^(1/4), 1/m.
    x : array_like
        Positions along the beam, m; broadcast against ``beta``.
    k : int
        Derivative order, 0..4.
    kind : {"paper", "exp", "krylov"}
        Which basis (see module docstring).
    length : float
        Beam length; needed by ``"exp"`` for exp(beta (x - l)).

    Returns
    -------
    ndarray, shape broadcast(beta, x).shape + (4,)
    """
    x = np.asarray(x, dtype=float)
    beta = np.asarray(beta, dtype=float)
    if k < 0 or k > 4:
        raise ValueError(f"derivative order {k} not in 0..4")
    if kind == "paper":
        c, s = _trig(beta, x, k)
        ch, sh = _hyp(beta, x, k)
        return np.stack([c, s, ch, sh], axis=-1)
    if kind == "exp":
        if length is None:
            raise ValueError("the 'exp' basis needs the beam length")
        c, s = _trig(beta, x, k)
        em = (-beta) ** k * np.exp(-beta * x)
        ep = beta**k * np.exp(beta * (x - length))
        return np.stack([c, s, em, ep], axis=-1)
    if kind == "krylov":
        # S = (ch + c)/2, T = (sh + s)/(2b), U = (ch - c)/(2b^2), V = (sh - s)/(2b^3);
        # d/dx cycles S -> b^4 V... written via the derivative-shift property:
        # S' = b^4 V, T' = S, U' = T, V' = U.
        return _krylov(beta, x, k)
    raise ValueError(f"unknown basis {kind!r}; expected one of {BASES}")


_FACT = np.cumprod(np.r_[1.0, np.arange(1, 40, dtype=float)])


def krylov_funcs(beta, x):
    """S, T, U, V: power series for |beta x| < 1 (exact to round-off with 8 terms, no
    cancellation), closed forms beyond."""
    beta, x = np.broadcast_arrays(np.asarray(beta, dtype=float), np.asarray(x, dtype=float))
    shape = x.shape
    beta, x = beta.ravel(), x.ravel()
    z = beta * x
    out = np.empty(x.shape + (4,))
    small = np.abs(z) < 1.0
    zs, xs = z[small], x[small]
    z4 = zs**4
    acc = np.zeros((4,) + zs.shape)
    term = np.ones_like(zs)
    for n in range(10):
        for j in range(4):
            acc[j] += term / _FACT[4 * n + j]
        term = term * z4
    out[small] = np.stack([acc[0], xs * acc[1], xs**2 * acc[2], xs**3 * acc[3]], axis=-1)
    big = ~small
    zb = z[big]
    ch, sh, c, s = np.cosh(zb), np.sinh(zb), np.cos(zb), np.sin(zb)
    bb = beta[big]
    out[big] = np.stack([0.5 * (ch + c), 0.5 * (sh + s) / bb, 0.5 * (ch - c) / bb**2,
                         0.5 * (sh - s) / bb**3], axis=-1)
    return out.reshape(shape + (4,))


def _krylov(beta, x, k):
    f = krylov_funcs(beta, x)
    # derivative shift: (S, T, U, V)' = (b^4 V, S, T, U)
    b4 = np.broadcast_to(np.asarray(beta, dtype=float) ** 4, f.shape[:-1])
    for _ in range(k):
        f = np.stack([b4 * f[..., 3], f[..., 0], f[..., 1], f[..., 2]], axis=-1)
    return f


def to_paper(coef, beta: float, kind: str, length: float | None = None) -> np.ndarray:
    """Convert coefficients in basis ``kind`` to the paper's (B, C, D, G) of (31)."""
    coef = np.asarray(coef, dtype=float)
    return transform(beta, kind, length) @ coef


def transform(beta: float, kind: str, length: float | None = None) -> np.ndarray:
    """Matrix T with paper_coefficients = T @ coefficients_in_kind."""
    if kind == "paper":
        return np.eye(4)
    if kind == "exp":
        # exp(-bx) = cosh - sinh ; exp(b(x-l)) = e^{-bl}(cosh + sinh)
        e = np.exp(-beta * length)
        return np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, e], [0, 0, -1, e]], dtype=float)
    if kind == "krylov":
        b = beta
        return np.array([[0.5, 0, -0.5 / b**2, 0],
                         [0, 0.5 / b, 0, -0.5 / b**3],
                         [0.5, 0, 0.5 / b**2, 0],
                         [0, 0.5 / b, 0, 0.5 / b**3]], dtype=float)
    raise ValueError(f"unknown basis {kind!r}")


#: sign of det(transform) for each basis: positive factors only, so constant in beta and l.
#: A determinant of H written in basis ``kind`` times this sign has the sign of the paper's.
DET_SIGN = {kind: float(np.sign(np.linalg.det(transform(1.3, kind, 0.7)))) for kind in BASES}
