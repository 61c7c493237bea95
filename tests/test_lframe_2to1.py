"""The L-shaped beam-mass structure tuned to a 2:1 internal resonance (cases/lframe_2to1.toml):
the GMM's omega_2 / omega_1 is 2 to 0.2 %, the FE model agrees, the detuned variant of its
comments is 2.05, and its vertical base motion drives mode 2 (the one excited near omega_2)."""
import pytest

from fem.modal import fem_modal
from gmm.linear import participation
from gmm.modes import modes_from_case
from validate.case import load_case
from validate.cli import main

from .conftest import ROOT

CASE = ROOT / "cases" / "lframe_2to1.toml"


def test_tuned_to_two_to_one_by_the_gmm_and_the_fe():
    case = load_case(CASE)
    w = modes_from_case(case, 3).omega
    assert abs(w[1] / w[0] / 2 - 1) < 2e-3                  # the design target: 0.2 %
    fe = fem_modal(case, n_modes=3).omega
    assert abs(fe[1] / fe[0] / 2 - 1) < 2e-3
    assert fe[:2] / w[:2] == pytest.approx(1.0, abs=1e-4)   # the FE's extensible beams: 4e-6 measured
    assert w[2] > 6 * w[1]                                  # mode 3 far from both: two interacting modes


def test_detuned_variant_and_the_direction_that_drives_mode_2():
    detuned = modes_from_case(load_case(CASE, ["masses.0.mass=0.0242"]), 2).omega
    assert detuned[1] / detuned[0] == pytest.approx(2.05, abs=0.005)
    vertical = participation(modes_from_case(load_case(CASE), 2))
    horizontal = participation(modes_from_case(load_case(CASE, ["excitation.along=0"]), 2))
    assert abs(vertical[1] / vertical[0]) > 2 and abs(horizontal[1] / horizontal[0]) < 0.5


def test_modal_prints_the_ratio_of_the_case_comment(capsys):
    assert main(["modal", str(CASE), "--modes", "2"]) == 0
    rows = [ln.split() for ln in capsys.readouterr().out.splitlines() if ln.strip()[:1].isdigit()]
    w1, w2 = float(rows[0][1]), float(rows[1][1])
    assert (w1, w2) == (pytest.approx(35.6937, abs=1e-4), pytest.approx(71.4158, abs=1e-4))
    assert w2 / w1 == pytest.approx(2.0008, abs=1e-4)
