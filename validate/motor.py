"""The DC motor, gearbox and voltage source of the slewing cases (balthazar2004), shared by gmm and fem.

A leaf module (numpy, scipy and :mod:`validate.case` only), so that the reduced models and the
exudyn model drive the hub with the same equations and the same voltage:
    armature   L di/dt + R i + Kb Ng theta' = U(t)
    hub        J theta'' + Ng^2 Cm theta' = Ng Kt i + M_root,      J = I_shaft + Ng^2 I_motor

(the paper's Table 1 symbols: L = L_m, R = R_a; theta is the angle of the slewing axis, the
rotor turns Ng theta). M_root is the moment the beam exerts on the hub; the *ideal* source drops
it ("motor alone", eq. 2 with G = H = 0) and prescribes the resulting theta(t) on the beam.

Power: U i = R i^2 + d/dt(L i^2 / 2) + Kb Ng theta' i and, with Kt = Kb (SI units),
Ng Kt i theta' = d/dt(J theta'^2 / 2) + Ng^2 Cm theta'^2 - M_root theta', so the energy balance
is  int U i = int R i^2 + int Ng^2 Cm theta'^2 + L i^2 / 2 + J theta'^2 / 2 + E_beam.

The motor alone is linear with a piecewise-linear input: :class:`MotorAlone` evaluates it exactly,
so the ideal runs of every model see the same theta(t) to round-off.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .case import Case, CaseError, Motor, Voltage


@dataclass(frozen=True)
class Drive:
    """Motor, gearbox and hub at one gear ratio."""

    motor: Motor
    gear_ratio: float
    shaft_inertia: float

    @property
    def J(self) -> float:
        """Hub-side inertia I_shaft + Ng^2 I_motor (kg m^2): the denominator of g3, g4, g5."""
        return self.shaft_inertia + self.gear_ratio**2 * self.motor.rotor_inertia

    @property
    def friction(self) -> float:
        """Viscous friction reflected to the hub, Ng^2 Cm (N m s/rad)."""
        return self.gear_ratio**2 * self.motor.viscous_friction

    def torque(self, current, theta_dot):
        """Motor torque on the hub minus friction, Ng Kt i - Ng^2 Cm theta'."""
        return self.gear_ratio * self.motor.torque_constant * current - self.friction * theta_dot

    def current_rate(self, voltage, current, theta_dot):
        """di/dt from the armature equation."""
        m = self.motor
        return (voltage - m.resistance * current - m.back_emf_constant * self.gear_ratio * theta_dot) / m.inductance

    def state_matrix(self) -> np.ndarray:
        """A (3, 3) of x' = A x + b U for x = (theta, theta', i), the motor alone."""
        m, ng, J = self.motor, self.gear_ratio, self.J
        return np.array([[0.0, 1.0, 0.0],
                         [0.0, -self.friction / J, ng * m.torque_constant / J],
                         [0.0, -m.back_emf_constant * ng / m.inductance, -m.resistance / m.inductance]])

    def input_vector(self) -> np.ndarray:
        return np.array([0.0, 0.0, 1.0 / self.motor.inductance])


def drive_from_case(case: Case, gear_ratio: float) -> Drive:
    """The :class:`Drive` of a slewing case at one of its gear ratios."""
    if case.hub is None or case.motor is None:
        raise CaseError(f"{case.path}: hub: missing; expected [hub] and [motor] tables (a slewing case)")
    return Drive(motor=case.motor, gear_ratio=float(gear_ratio), shaft_inertia=case.hub.inertia)


class VoltageProfile:
    """U(t), piecewise linear through the breakpoints of a case's ``[voltage]``, 0 outside them."""

    def __init__(self, voltage: Voltage):
        self.times = np.asarray(voltage.times, float)
        self.values = np.asarray(voltage.values, float)
        self.slopes = np.diff(self.values) / np.diff(self.times)

    def __call__(self, t):
        return np.interp(t, self.times, self.values, left=0.0, right=0.0)

    def rate(self, t):
        """dU/dt (right-continuous at breakpoints)."""
        t = np.asarray(t, float)
        k = np.searchsorted(self.times, t, side="right") - 1
        inside = (k >= 0) & (k < len(self.slopes))
        return np.where(inside, self.slopes[np.clip(k, 0, len(self.slopes) - 1)], 0.0)


@dataclass(frozen=True)
class MotorState:
    """Motor-alone solution sampled at times t."""

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    current: np.ndarray
    voltage: np.ndarray


class MotorAlone:
    """Exact solution of the motor alone (the ideal source), starting at rest at t = 0: on each
    piece where U is linear, z = (theta, theta', i, U, U') obeys z' = A5 z with constant A5, so
    z(t) = expm(A5 (t - t_k)) z(t_k), z at the breakpoints computed once (vectorized over t)."""

    def __init__(self, drive: Drive, voltage: VoltageProfile):
        self.drive, self.voltage = drive, voltage
        A5 = np.zeros((5, 5))
        A5[:3, :3] = drive.state_matrix()
        A5[:3, 3] = drive.input_vector()
        A5[3, 4] = 1.0
        self._A5 = A5
        self._t0 = np.r_[0.0, [t for t in voltage.times if t > 0.0]]
        states = [np.array([0.0, 0.0, 0.0, float(voltage(0.0)), float(voltage.rate(0.0))])]
        for k in range(1, len(self._t0)):
            z = expm(A5 * (self._t0[k] - self._t0[k - 1])) @ states[-1]
            # U' jumps at a breakpoint; U itself is continuous
            z = np.r_[z[:3], float(voltage(self._t0[k])), float(voltage.rate(self._t0[k]))]
            states.append(z)
        self._z0 = np.array(states)

    def _z(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        if np.any(t < 0):
            raise ValueError("the motor starts at rest at t = 0; no solution before")
        k = np.searchsorted(self._t0, t, side="right") - 1
        dt = t - self._t0[k]
        E = expm(self._A5[None, :, :] * dt[:, None, None])
        return np.einsum("mij,mj->mi", E, self._z0[k])

    def _state(self, t, z) -> MotorState:
        d = self.drive
        return MotorState(t=t, theta=z[:, 0], theta_dot=z[:, 1], theta_ddot=d.torque(z[:, 2], z[:, 1]) / d.J,
                          current=z[:, 2], voltage=np.asarray(self.voltage(t), float))

    def __call__(self, t) -> MotorState:
        t = np.atleast_1d(np.asarray(t, float))
        return self._state(t, self._z(t))

    def on_grid(self, h: float, n: int) -> MotorState:
        """The solution at t_k = k h, k = 0..n-1, by the exact one-step map z_{k+1} = expm(A5 h) z_k
        inside each piece where U is linear (restarted at a breakpoint): ``self(t)`` to round-off
        for one 5 x 5 exponential per piece instead of one per time."""
        t = np.arange(int(n)) * float(h)
        piece = np.searchsorted(self._t0, t, side="right") - 1
        E = expm(self._A5 * float(h))
        z = np.empty((len(t), 5))
        for k in range(len(t)):
            if k and piece[k] == piece[k - 1]:
                z[k] = E @ z[k - 1]
            else:
                z[k] = self._z(t[k])[0]
        return self._state(t, z)

    def theta(self, t: float) -> float:
        """theta at one time (for prescribed-motion user functions)."""
        return float(self._z(t)[0, 0])

    def theta_dot(self, t: float) -> float:
        return float(self._z(t)[0, 1])


def motor_alone(case: Case, gear_ratio: float) -> MotorAlone:
    """The ideal source of a slewing case at one gear ratio."""
    return MotorAlone(drive_from_case(case, gear_ratio), VoltageProfile(case.voltage))
