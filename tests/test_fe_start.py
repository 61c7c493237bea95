"""An FE run started on a large ROM orbit near resonance takes its first steps (regression: the
second-order foreshortening of the start state stretched the beams and Newton diverged at step 2)."""
import json

from validate.cli import main

from .conftest import TBEAM


def test_fem_response_starts_on_a_resonant_rom_orbit(capsys):
    # Omega = 32.15, w0 = 0.0008: the LAGRANGE orbit has a 40 mm tip amplitude, slopes ~0.3 rad; 0.05 s
    # do not settle: not a success (exit 1), the run's JSON printed all the same
    assert main(["fem-response", str(TBEAM), "--omega", "32.15", "--w0", "0.0008", "--start", "rom",
                 "--t-max", "0.05", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["ended"] == "max_time"
