"""ROM (a): balthazar2004's printed 2-mode model, equations (1) (nonideal) and (2) (ideal).

AS PRINTED. The coefficients c1..c34 and d1..d34 are transcribed from the paper and never
"corrected"; where the print is incomplete or inconsistent the reading is an explicit choice of
the case (``[slewing.paper]``, :class:`validate.case.PaperReading`) and is reported with every
result of this model:

- f2 is not printed: it is f1 with c -> d and w1 -> w2 (``f2 = "analogy"``).
- f1 uses x8, a state the model does not have: read as theta' = x6 (``x8 = "theta_dot"``).
- G and H are both printed as g5 phi1''(0): G = g5 phi_i''(0), H = g5 phi_j''(0) with
  (i, j) = ``moment_modes`` ((1, 2) by default).
- epsilon is not defined: ``epsilon`` (1 by default) multiplies every epsilon^2 bracket.
- g4 = Ng Kt Kb T^2 / (L_m J) implies x7 = L_m i / K_b, for which the armature equation reads
  x7' = -g1 x7 - g2 x6 + (T / K_b) U; the print writes "c1 U" (c1 = 0.570157 is also the modal
  coupling coefficient): ``voltage_gain`` "T/Kb" (default) or "c1" (literal).
- c21 is printed "-1.9865700 w1^2, -0.0219336": read as -1.98657 w1^2 - 0.0219336.
- w_k (nondimensional frequencies, undefined in the print) = omega_k T with omega_k the
  clamped-free frequencies; with T's 1.8780 this gives w1 = (1.87510 / 1.8780)^2 = 0.99691.

Nondimensional variables: tau = t / T, v(s) = L sum phi_k(s / L) x_{2k-1} (the unit-mean-square
cantilever modes; the paper's c1, d1 are their int xi phi), theta = x5, theta' = x6 / T.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.case import PaperReading

from .slewing_modes import CantileverModes
from .slewing_rom import HubBeamRom

#: As printed (section 2). Entries (a, b) mean a * w^2 + b with w = w1 for c20..c27 and w = w2
#: for d20..d27. Combinations (c28..c34, d28..d34) are evaluated from these by :func:`printed`.
PRINTED_C = {
    1: 0.5701570, 2: -0.2851750, 3: -1.7208800, 4: -1.3361900, 5: 47.1697000, 6: 49.6914000,
    7: -0.0762640, 8: 0.9725700, 9: -11.8426000, 10: -13.1035000, 11: 0.3021690, 12: 0.7803060,
    13: -0.8595480, 14: 30.8545000, 15: -37.7213000, 16: 30.8550000, 17: -37.7213000, 18: 0.6784830,
    19: -0.7643460, 20: (1.8259900, -0.0560091), 21: (-1.9865700, -0.0219336),
    22: (-0.3290320, 0.1494660), 23: (1.2589900, -0.0352172), 24: (5.4885000, -0.0116806),
    25: (-13.1073000, -0.0110353), 26: (0.8074250, -0.0560069), 27: (-1.0981600, 0.0226799),
}
PRINTED_D = {
    1: 0.0906697, 2: -1.1686000, 3: -0.4543710, 4: 0.8107680, 5: -24.8756000, 6: -24.6273000,
    7: 0.8949940, 8: -0.4355640, 9: 6.7840200, 10: 6.6598900, 11: -0.4958880, 12: -0.3491580,
    13: 0.6370520, 14: -24.5398000, 15: 34.1991000, 16: -24.5398000, 17: 34.1995000, 18: -0.3721480,
    19: 0.6663030, 20: (-0.7527160, -0.0913507), 21: (1.4485700, -0.1260100),
    22: (1.4789800, 0.1876150), 23: (-0.6607630, 0.0986172), 24: (19.0692000, -0.1049100),
    25: (-21.7338000, -0.0348521), 26: (-1.0796100, 0.0412387), 27: (1.6448700, -0.0756208),
}
#: c28 = c9 + c10, c29 = c13 + c14, c30 = c17 + c18, c31 = c21 + c22 + c24,
#: c32 = c23 + c25 + c26, c33 = c14 + c16, c34 = c15 + c17 (the same for d)
COMBINATIONS = {28: (9, 10), 29: (13, 14), 30: (17, 18), 31: (21, 22, 24), 32: (23, 25, 26),
                33: (14, 16), 34: (15, 17)}


def printed(table: dict, w: float) -> dict[int, float]:
    """All 34 coefficients of one table at nondimensional frequency w (combinations evaluated)."""
    out = {}
    for k, v in table.items():
        out[k] = v[0] * w**2 + v[1] if isinstance(v, tuple) else float(v)
    for k, parts in COMBINATIONS.items():
        out[k] = sum(out[p] for p in parts)
    return out


@dataclass(frozen=True)
class PaperRom:
    """ROM (a) for one beam and one drive (gear ratio), with the reading of the print.

    Attributes
    ----------
    T : float
        Time scale of the print, sqrt(rho A L^4 / EI) / beta1_time_scale^2 (s).
    w : (2,) nondimensional frequencies omega_k T.
    c, d : dicts of the 34 printed coefficients (evaluated at w1, w2).
    g : dict g1..g5; G, H : root-moment coefficients; gain : coefficient of U (1/V).
    """

    L: float
    T: float
    w: np.ndarray
    c: dict
    d: dict
    g: dict
    G: float
    H: float
    gain: float
    epsilon: float
    J: float
    inductance: float
    back_emf_constant: float
    tip: np.ndarray
    reading: PaperReading

    @classmethod
    def build(cls, L: float, rhoA: float, EI: float, drive, reading: PaperReading) -> "PaperRom":
        """``drive`` is a :class:`validate.motor.Drive` (motor, gear ratio, J)."""
        modes = CantileverModes(2)
        T = np.sqrt(rhoA * L**4 / EI) / reading.beta1_time_scale**2
        w = modes.omega(EI, rhoA, L) * T
        mo, ng, J = drive.motor, drive.gear_ratio, drive.J
        g = {1: mo.resistance * T / mo.inductance, 2: ng, 3: ng**2 * mo.viscous_friction * T / J,
             4: ng * mo.torque_constant * mo.back_emf_constant * T**2 / (mo.inductance * J),
             5: EI * T**2 / (L * J)}
        pp0 = modes.phi(0.0, 2)[:, 0]
        i, j = reading.moment_modes
        c, d = printed(PRINTED_C, w[0]), printed(PRINTED_D, w[1])
        gain = T / mo.back_emf_constant if reading.voltage_gain == "T/Kb" else c[1]
        return cls(L=L, T=T, w=w, c=c, d=d, g=g, G=g[5] * pp0[i - 1], H=g[5] * pp0[j - 1], gain=gain,
                   epsilon=reading.epsilon, J=J, inductance=mo.inductance, back_emf_constant=mo.back_emf_constant,
                   tip=modes.phi(1.0, 0)[:, 0].copy(), reading=reading)

    def rhs(self, x: np.ndarray, U: float, ideal: bool) -> np.ndarray:
        """dx/dtau of eq. (1) (``ideal=False``) or (2), x = (x1..x7)."""
        c, d, g, e2 = self.c, self.d, self.g, self.epsilon**2
        x1, x2, x3, x4, _, x6, x7 = x
        x8 = x6
        A = 1 + e2 * (c[12] * x1**2 + c[33] * x1 * x3 + c[18] * x3**2)
        B = e2 * (c[13] * x1**2 + c[34] * x1 * x3 + c[19] * x3**2)
        C = e2 * (d[12] * x1**2 + d[33] * x1 * x3 + d[18] * x3**2)
        D = 1 + e2 * (d[13] * x1**2 + d[34] * x1 * x3 + d[19] * x3**2)
        E = c[1] + e2 * (c[8] * x1**2 + c[28] * x1 * x3 + c[11] * x3**2)
        F = d[1] + e2 * (d[8] * x1**2 + d[28] * x1 * x3 + d[11] * x3**2)
        f1 = -self.w[0] ** 2 * x1 - e2 * self._bracket(c, x1, x2, x3, x4, x8)
        f2 = -self.w[1] ** 2 * x3 - e2 * self._bracket(d, x1, x2, x3, x4, x8)
        hub = -g[3] * x6 + g[4] * x7 + (0.0 if ideal else self.G * x1 + self.H * x3)
        det = A * D - B * C
        return np.array([x2, (D * f1 - B * f2 + (B * F - D * E) * hub) / det, x4,
                         (-C * f1 + A * f2 + (C * E - A * F) * hub) / det, x6, hub,
                         -g[1] * x7 - g[2] * x6 + self.gain * U])

    @staticmethod
    def _bracket(k, x1, x2, x3, x4, x8):
        """The epsilon^2 bracket of f1 (k = c) or, by analogy, of f2 (k = d)."""
        return (k[2] * x8**2 * x1 + k[3] * x8**2 * x3 - k[4] * x8 * x1 * x2 - k[5] * x8 * x1 * x4
                - k[6] * x8 * x3 * x2 - k[7] * x8 * x3 * x4 + k[12] * x1 * x2**2 + k[29] * x1 * x2 * x4
                + k[15] * x1 * x4**2 + k[16] * x3 * x2**2 + k[30] * x2 * x3 * x4 + k[19] * x3 * x4**2
                + k[20] * x1**3 + k[31] * x1**2 * x3 + k[32] * x1 * x3**2 + k[27] * x3**3)

    # physical outputs ----------------------------------------------------------------------

    def current(self, x7):
        """i = K_b x7 / L_m (A)."""
        return self.back_emf_constant * np.asarray(x7) / self.inductance

    def root_moment(self, x1, x3):
        """The moment the hub equation sees, J (G x1 + H x3) / T^2 = EI/L sum phi''(0) x (N m)."""
        return self.J * (self.G * np.asarray(x1) + self.H * np.asarray(x3)) / self.T**2


# --------------------------------------------------------------------------- ROM (a) vs ROM (b)


def derived_coefficients(n_quadrature: int = 24) -> dict[str, float]:
    """The coefficients of eqs. (1) as ROM (b) gives them (2 modes, root on the axis).

    ROM (b)'s mode rows, nondimensionalized like the print (q_k = L x_{2k-1}, t = T tau, theta' =
    x6 / T) and divided by m L^2 / T^2, read

        A x1'' + B x3'' + E theta'' + w1^2 x1 + [bracket of f1] = 0        (row 1, c's)
        C x1'' + D x3'' + F theta'' + w2^2 x3 + [bracket of f2] = 0        (row 2, d's)

    with A = 1 + (L/m) N_11kl x_k x_l, E = a_1 / (m L^2) + B_1jk x_j x_k / m, the centrifugal
    terms -S2_1j / (m L) x6^2 x_j, the Coriolis terms 2 (B_1jk - B_kj1) / m x6 x_j x_k', the
    velocity terms (L/m)(2 N_1bkl - N_bk1l) x_b' x_k' x_l and the curvature terms
    2 W_1bcd L T^2 / m x_b x_c x_d (tensors of :class:`gmm.slewing_rom.HubBeamRom`). The result
    is independent of the beam's size and material. Keys as in the print ("c12", "d33", ...);
    cubic-stiffness entries "c20", "c31", "c32", "c27" (and d) are given as the multiplier of
    w^2 (the print's "a w^2 + b": the derived b is 0), and their printed counterparts by
    :func:`coefficient_table`.
    """

    # unit beam: L = m = EI = 1 (the nondimensional coefficients do not depend on them)
    rom = HubBeamRom.build(2, 1.0, 1.0, 1.0, 0.0, points=n_quadrature)
    N, Bt, S2, W, a = rom.N, rom.B, rom.S2, rom.W, rom.a
    w2 = rom.omega0**2          # = beta^4 (L = m = EI = 1)
    out: dict[str, float] = {}
    for r, p in ((0, "c"), (1, "d")):
        # inertia: A/B (row 1) or C/D (row 2): coefficient of x_b'' = N_rbkl x_k x_l
        first, second = ((12, 33, 18), (13, 34, 19))
        for b, ids in ((0, first), (1, second)):
            out[f"{p}{ids[0]}"] = N[r, b, 0, 0]
            out[f"{p}{ids[1]}"] = 2.0 * N[r, b, 0, 1]
            out[f"{p}{ids[2]}"] = N[r, b, 1, 1]
        # theta'' coefficient E (row 1) / F (row 2)
        out[f"{p}1"] = a[r]
        out[f"{p}8"], out[f"{p}28"], out[f"{p}11"] = Bt[r, 0, 0], 2.0 * Bt[r, 0, 1], Bt[r, 1, 1]
        # centrifugal x8^2 x1, x8^2 x3
        out[f"{p}2"], out[f"{p}3"] = -S2[r, 0], -S2[r, 1]
        # Coriolis: the print writes "- c4 x8 x1 x2 - c5 x8 x1 x4 - c6 x8 x3 x2 - c7 x8 x3 x4"
        for (j, k), cid in (((0, 0), 4), ((0, 1), 5), ((1, 0), 6), ((1, 1), 7)):
            out[f"{p}{cid}"] = -2.0 * (Bt[r, j, k] - Bt[k, j, r])
        # velocity terms: G[b, k, l] multiplies x_b' x_k' x_l
        G = 2.0 * N[r] - np.transpose(N, (0, 1, 2, 3))[:, :, r, :]
        out[f"{p}12v"] = G[0, 0, 0]
        out[f"{p}29"] = G[0, 1, 0] + G[1, 0, 0]
        out[f"{p}15"] = G[1, 1, 0]
        out[f"{p}16"] = G[0, 0, 1]
        out[f"{p}30"] = G[0, 1, 1] + G[1, 0, 1]
        out[f"{p}19v"] = G[1, 1, 1]
        # curvature cubic terms, as multipliers of the row's own w^2
        for ids, val in ((20, W[r, 0, 0, 0]), (31, 3.0 * W[r, 0, 0, 1]), (32, 3.0 * W[r, 0, 1, 1]),
                         (27, W[r, 1, 1, 1])):
            out[f"{p}{ids}w2"] = 2.0 * val / w2[r]
    return {k: float(v) for k, v in out.items()}


#: (key of :func:`derived_coefficients`, printed coefficient, where it multiplies what)
_TABLE = [
    ("1", "1", "theta'' in row k (E, F): int xi phi_k (= 2 / beta_k^2)"),
    ("8", "8", "theta'' x1^2 (E, F)"), ("28", "28", "theta'' x1 x3 (E, F)"), ("11", "11", "theta'' x3^2 (E, F)"),
    ("12", "12", "x1'' x1^2 (A, C)"), ("33", "33", "x1'' x1 x3 (A, C)"), ("18", "18", "x1'' x3^2 (A, C)"),
    ("13", "13", "x3'' x1^2 (B, D)"), ("34", "34", "x3'' x1 x3 (B, D)"), ("19", "19", "x3'' x3^2 (B, D)"),
    ("2", "2", "x8^2 x1 (centrifugal)"), ("3", "3", "x8^2 x3 (centrifugal)"),
    ("4", "4", "-x8 x1 x2 (Coriolis)"), ("5", "5", "-x8 x1 x4 (Coriolis)"), ("6", "6", "-x8 x3 x2 (Coriolis)"),
    ("7", "7", "-x8 x3 x4 (Coriolis)"),
    ("12v", "12", "x1 x2^2 (velocity; printed with the A coefficient)"), ("29", "29", "x1 x2 x4 (velocity)"),
    ("15", "15", "x1 x4^2 (velocity)"), ("16", "16", "x3 x2^2 (velocity)"), ("30", "30", "x2 x3 x4 (velocity)"),
    ("19v", "19", "x3 x4^2 (velocity; printed with the B/D coefficient)"),
    ("20w2", "20", "x1^3 (curvature), multiplier of w^2"), ("31w2", "31", "x1^2 x3 (curvature), multiplier of w^2"),
    ("32w2", "32", "x1 x3^2 (curvature), multiplier of w^2"), ("27w2", "27", "x3^3 (curvature), multiplier of w^2"),
]


def _printed_w2_parts(table: dict, k: int) -> tuple[float, float]:
    """(multiplier of w^2, constant) of printed coefficient k (combinations summed)."""
    parts = COMBINATIONS.get(k, (k,))
    a = sum(table[p][0] if isinstance(table[p], tuple) else 0.0 for p in parts)
    b = sum(table[p][1] if isinstance(table[p], tuple) else float(table[p]) for p in parts)
    return a, b


def coefficient_table(case=None, agree_rel: float = 0.02) -> list[dict]:
    """ROM (a) printed vs ROM (b) derived coefficients, one row per coefficient and row.

    Columns: coefficient ("c12"), term, printed, derived, rel_diff ((printed - derived) /
    |derived|, None where derived is ~0), agree (|printed - derived| <= agree_rel * max(|derived|,
    |printed|) or both below 1e-9), and for the curvature terms the printed constant that ROM (b)
    does not have (``printed_constant``). The coefficients do not depend on the case (root on the
    axis); ``case`` is accepted for the pipeline's call and must have hub radius 0.
    """
    if case is not None and getattr(case, "hub", None) is not None and case.hub.radius != 0.0:
        return []
    der = derived_coefficients()
    rows = []
    for p, table in (("c", PRINTED_C), ("d", PRINTED_D)):
        for dkey, pkey, what in _TABLE:
            k = int(pkey)
            a, b = _printed_w2_parts(table, k) if dkey.endswith("w2") else (None, None)
            printed_v = a if a is not None else (
                sum(float(table[q]) for q in COMBINATIONS[k]) if k in COMBINATIONS else float(table[k]))
            derived_v = der[f"{p}{dkey}"]
            diff = printed_v - derived_v
            scale = max(abs(derived_v), abs(printed_v))
            ok = scale < 1e-9 or abs(diff) <= agree_rel * scale
            rows.append({"coefficient": f"{p}{pkey}" + (" (velocity)" if dkey.endswith("v") else ""), "row": 1 if p == "c" else 2, "term": what,
                         "printed": printed_v, "derived": derived_v,
                         "rel_diff": None if abs(derived_v) < 1e-9 else diff / abs(derived_v),
                         "agree": bool(ok), "printed_constant": b})
    return rows
