"""The exudyn transient of a force-driven case (``[excitation] kind = "force"``): the base held,
each point force a load at the end node of its beam, checked against the corotational FE's
harmonic-balance orbit of the same case.

The L-frame driven at its tip mass along x, at 0.98 omega_1. Each run starts on the orbit (the
light damping of mode 1 leaves a transient from rest for hundreds of periods) and runs 10 periods
at h = 1.25e-4 s (T / 1770); whatever leaves the orbit is the time step's O(h^2) error, which
builds up as the run drifts toward the integrator's own steady state (the step shifts the
numerical omega_1, and at 0.98 omega_1 the amplitude moves ~50 times as much): measured 3.0e-5
on the amplitude here, 1.2e-4 at 2h. A load 0.1 % too large leaves the orbit by 6.7e-4 in the
same 10 periods, so the limits below resolve the load to about 0.015 %.

Print the measured numbers: ``python3 -m pytest tests/test_exudyn_forces.py -q -n 0 -s``.
"""
import math
import tomllib

import numpy as np
import pytest

import validate.case
from fem.build import build_model
from fem.corotational.fields import node_displacements
from fem.corotational.frc import case_model, orbit
from fem.corotational.hb import tip_coefficients
from fem.corotational.modal import solve_modes
from fem.transient import fem_response
from validate.fourier import at_phase
from validate.results import BeamState, InitialState

from .conftest import ROOT

LFRAME = ROOT / "cases" / "lframe.toml"
TIP = {"at": "beam2.end", "direction": 0.0}
STEP = 1.25e-4
PERIODS = 10


def _forced(forces=(TIP,), **fem):
    """The L-frame on a held base with the point forces ``forces`` (the case file's
    ``[[excitation.forces]]`` tables) and ``[fem]`` keys ``fem``."""
    data = tomllib.loads(LFRAME.read_text())
    data["excitation"] = {"kind": "force", "forces": [dict(f) for f in forces]}
    data["fem"].update(fem)
    return validate.case.build_case(data, str(LFRAME))


def _start(model, o, tau: float) -> InitialState:
    """The orbit's state at phase tau = Omega t as beam fields for the exudyn model (t0 = 0)."""
    q, dq = at_phase(o.c, tau)
    beams = []
    for bm in model.beams:
        d, dv = node_displacements(model, bm.name, q), node_displacements(model, bm.name, o.omega * dq)
        beams.append(BeamState(beam=bm.name, x=np.asarray(bm.s), v=d[:, :2] @ bm.normal,
                               v_dot=dv[:, :2] @ bm.normal, u=d[:, :2] @ bm.axis, u_dot=dv[:, :2] @ bm.axis))
    return InitialState(t0=0.0, beams=tuple(beams))


def _tip_history(model, o, t: np.ndarray, tau0: float) -> np.ndarray:
    """The orbit's tip channel at times t, shifted by the phase tau0."""
    a = tip_coefficients(model, o.c)
    tau = o.omega * t + tau0
    H = (len(a) - 1) // 2
    return a[0] + sum(a[2 * m - 1] * np.cos(m * tau) + a[2 * m] * np.sin(m * tau) for m in range(1, H + 1))


def _run(case, model, o, tau0=0.0, **fem):
    """The exudyn run from the orbit at phase tau0 over PERIODS periods, and its deviation from
    the orbit: (result, relative amplitude error, max |tip - orbit's tip| / amplitude)."""
    T = 2 * math.pi / o.omega
    r = fem_response(case, o.omega, o.w0, initial_state=_start(model, o, tau0), t_max=PERIODS * T,
                     time_step=STEP, steady_periods=2, steady_tol=1e-12, **fem)
    history = np.abs(r.channels["tip"] - _tip_history(model, o, r.t, tau0)).max() / o.amplitude
    amp = r.amplitude / o.amplitude - 1
    print(f"\n  {r.provenance.settings['element']} F={o.w0:g} N tau0={tau0:.4f}: amplitude {r.amplitude:.7e} m "
          f"(orbit {o.amplitude:.7e}, {amp:+.2e}), history {history:.2e}, mean {r.mean:.4e} "
          f"(orbit {o.mean:.4e}), {r.wall_time:.1f} s")
    return r, amp, history


@pytest.fixture(scope="module")
def tip_case():
    return _forced()


@pytest.fixture(scope="module")
def cmodel(tip_case):
    return case_model(tip_case)


@pytest.fixture(scope="module")
def omega(cmodel):
    return 0.98 * float(solve_modes(cmodel, 1)[0][0])


@pytest.fixture(scope="module")
def linear_orbit(cmodel, omega):
    o = orbit(cmodel, omega, 1e-6)
    assert o.converged and o.stable
    return o


@pytest.fixture(scope="module")
def linear_run(tip_case, cmodel, linear_orbit):
    return _run(tip_case, cmodel, linear_orbit)


@pytest.mark.parametrize("element", ["ancf", "beam2d"])
def test_each_force_is_one_load_on_its_end_node(element):
    """One force vector load per point force, on the end node of its beam (a segment's end at
    an interior point), with the complex vector a exp(i phase) d; no base motion, and none of
    this in a model built for modal analysis."""
    case = _forced([TIP, {"at": "beam1@40%", "direction": 90.0, "amplitude": 0.5, "phase": 90.0}], element=element,
                   element_length=0.05)
    model = build_model(case, point_forces=True)
    assert model.base_motion is None and model.timed_force is None
    assert len(model.loads) == len(model.timed_loads) == 2
    nodes = [int(model.mbs.GetMarker(model.mbs.GetLoad(ld)["markerNumber"])["nodeNumber"]) for ld in model.loads]
    assert nodes == [model.beam("beam2").nodes[-1], model.beam("beam1#1").nodes[-1]]
    vectors = [vec for _, vec, kind in model.timed_loads if kind == "force"]
    np.testing.assert_allclose(vectors[0], [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(vectors[1], [0.0, 0.5j, 0.0], atol=1e-15)
    assert not build_model(case).loads
    with pytest.raises(ValueError, match="held base"):
        build_model(case, base_motion="inertial", point_forces=True)


def test_linear_limit_matches_the_corotational_orbit(linear_run):
    """F = 1 uN: ANCF stays on the corotational orbit (amplitude measured 3.0e-5, history 5.6e-5;
    the limits allow 3x that) on its held base; no mean, no base motion."""
    r, amp, history = linear_run
    assert abs(amp) < 1e-4 and history < 2e-4
    assert abs(r.mean) < 1e-4 * r.amplitude
    assert r.info["base_motion"] == r.provenance.settings["base_motion"] == "held (point forces)"


def test_phase_of_90_deg_shifts_the_response_by_a_quarter_period(tip_case, cmodel, linear_orbit, linear_run):
    """phase = 90 deg: the load Re(i F e^{i Omega t}) = F cos(Omega (t + T / 4)), so the response is
    the orbit a quarter period ahead. Started on the orbit at tau = pi / 2, the run follows the
    shifted orbit as closely as the phase-0 run follows the orbit (measured 5.9e-5), with the same
    amplitude (measured 2.5e-6 apart). Started at tau = 0 instead it leaves the orbit at once."""
    case = _forced([{**TIP, "phase": 90.0}])
    r, amp, history = _run(case, cmodel, linear_orbit, 0.5 * math.pi)
    assert abs(amp) < 1e-4 and history < 2e-4
    assert abs(r.amplitude / linear_run[0].amplitude - 1) < 2e-5
    T = 2 * math.pi / linear_orbit.omega
    early = fem_response(case, linear_orbit.omega, linear_orbit.w0, initial_state=_start(cmodel, linear_orbit, 0.0),
                         t_max=T, time_step=STEP, steady_periods=1, steady_tol=1e-12)
    off = np.abs(early.channels["tip"] - _tip_history(cmodel, linear_orbit, early.t, 0.5 * math.pi)).max()
    assert off > 0.5 * linear_orbit.amplitude


def test_nonlinear_point_matches_the_corotational_orbit(tip_case, cmodel, omega, linear_orbit):
    """F = 0.05 N (27 mm at the tip, 1.1 % above the linear response scaled up): ANCF stays on
    the corotational orbit (amplitude measured 4.9e-5, history 9.9e-5), its mean offset (the
    foreshortening, -0.47 mm) included."""
    o = orbit(cmodel, omega, 0.05)
    assert o.converged and o.stable
    assert o.amplitude / (0.05 / 1e-6 * linear_orbit.amplitude) - 1 > 0.01
    r, amp, history = _run(tip_case, cmodel, o)
    assert abs(amp) < 1.5e-4 and history < 3e-4
    assert abs(r.mean / o.mean - 1) < 2e-3


def test_beam2d_takes_the_forces(cmodel, linear_orbit):
    """Beam2D (48 elements per 0.3 m) from the same orbit, F = 1 uN: measured 3.3e-6 on the
    amplitude, 3.3e-5 on the history. Its shear and mesh move omega_1 against the corotational
    model's (+1.4e-6 at 48 elements, -5.0e-6 at 96, by ``fem_modal``), which 10 periods at
    0.98 omega_1 amplify ~35 times: 1.8e-4 on the amplitude at 96 elements, hence the looser
    limits."""
    case = _forced(element="beam2d")
    _, amp, history = _run(case, cmodel, linear_orbit, elements_per_beam=[48, 48])
    assert abs(amp) < 5e-4 and history < 1e-3
