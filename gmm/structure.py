"""The T-shaped structure of chen2022 in the paper's numbering (beam 1, 2, 3).

Beam 1 is clamped at x1 = 0 and carries beams 2 and 3 at x1 = l1; x2 and x3 run from the
junction to the free ends. v1 is transverse to beam 1; v2 is positive along beam 1's axis and
v3 opposite to it, so that phi1'(l1) = phi2'(0) = phi3'(0) (the sign convention of README, "Case files").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from validate.case import Case, tee_roles


class Wavenumbers:
    """The wavenumbers of a structure's beams (fields ``rho`` = rho A and ``EI``, one per beam,
    beam 1 first): what the frequency equation is scanned in."""

    def beta(self, omega) -> np.ndarray:
        """beta_i = (rho_i omega^2 / E_i I_i)^(1/4) for every beam; shape omega.shape + (beams,)."""
        omega = np.asarray(omega, dtype=float)
        return (self.rho * omega[..., None] ** 2 / self.EI) ** 0.25

    def beta_ratio(self) -> np.ndarray:
        """beta_i / beta_1, independent of omega."""
        return (self.rho * self.EI[0] / (self.rho[0] * self.EI)) ** 0.25

    def omega_of_beta1(self, beta1):
        return np.asarray(beta1) ** 2 * np.sqrt(self.EI[0] / self.rho[0])

@dataclass(frozen=True)
class TeeStructure(Wavenumbers):
    """Lengths, mass per length and bending stiffness of the three beams, paper order.

    Attributes
    ----------
    l : ndarray (3,)
        Lengths l_i, m.
    rho : ndarray (3,)
        Mass per unit length rho_i A_i (the paper's rho_i), kg/m.
    EI : ndarray (3,)
        Bending stiffness E_i I_i, N m^2.
    names : tuple of str
        Case beam names in paper order.
    """

    l: np.ndarray
    rho: np.ndarray
    EI: np.ndarray
    names: tuple[str, str, str] = ("beam1", "beam2", "beam3")

    @classmethod
    def from_case(cls, case: Case) -> "TeeStructure":
        roles = tee_roles(case)
        beams = [case.beams[i] for i in roles.order]
        return cls(l=np.array([b.length for b in beams]), rho=np.array([b.rhoA for b in beams]),
                   EI=np.array([b.EI for b in beams]), names=tuple(b.name for b in beams))

    @property
    def m23(self) -> float:
        """Mass of beams 2 and 3, rho2 l2 + rho3 l3: a tip mass on beam 1 in the linear model
        (they move rigidly with v1(l1), being inextensible), kg."""
        return float(self.rho[1] * self.l[1] + self.rho[2] * self.l[2])

