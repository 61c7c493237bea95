"""Slewing cases through the validate layer: case files, run_slewing + cache, metrics, checks, CLI."""
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from validate.case import CaseError, load_case

ROOT = Path(__file__).resolve().parents[1]
NULL = ROOT / "cases" / "slewing_balthazar_null.toml"
COUPLED = ROOT / "cases" / "slewing_balthazar_coupled.toml"


@pytest.mark.parametrize("path", [NULL, COUPLED])
def test_cases_load_with_every_assumption_labeled(path):
    case = load_case(path)
    assert case.hub.gear_ratios == (1.0, 2.0, 3.0)
    # every "ASSUMPTION" comment of the file has an entry in [assumptions], and vice versa some
    text = path.read_text()
    n_marked = len(re.findall(r"ASSUMPTION", text))
    assert n_marked >= 5 and len(case.assumptions) >= n_marked - 1
    for key in ("density", "bending_axis", "modes", "time_scale", "epsilon", "f2", "x8", "G_H", "voltage"):
        assert key in case.assumptions
    # the printed Table 1 values are untouched (both cases)
    m, b = case.motor, case.beams[0]
    assert (m.resistance, m.inductance, m.torque_constant, m.back_emf_constant, m.rotor_inertia,
            m.viscous_friction) == (1.9149, 0.0031, 0.0528, 0.0528, 6.54e-5, 0.0046)
    assert (b.length, b.section.b, b.section.h, b.material.E) == (0.3, 0.005, 0.0005, 0.7e11)
    assert case.voltage.u_max == 7.0


def test_the_two_cases_differ_only_in_the_shaft_inertia():
    a, b = (tomllib.loads(p.read_text()) for p in (NULL, COUPLED))
    assert a["hub"].pop("inertia") == 3.69 and b["hub"].pop("inertia") == 1e-4
    for d in (a, b):
        d.pop("case"), d["slewing"].pop("null_check"), d["assumptions"].pop("shaft_inertia", None)
        d.pop("thresholds")
    assert a == b


@pytest.mark.parametrize("override, key", [
    ("hub.inertia=-1", "hub.inertia"), ("voltage.ramp_up=0", "voltage.ramp_up"),
    ("slewing.fast.fem_step=0.0007", "slewing.fast.fem_step"), ("motor.inductance=0", "motor.inductance"),
    ("slewing.paper.moment_modes=[1, 3]", "slewing.paper.moment_modes"), ("hub.gear_ratios=[]", "hub.gear_ratios"),
    ("slewing.full.rom_modes=9", "slewing.full.rom_modes"),
])
def test_bad_values_are_one_line_errors_naming_the_key(override, key):
    with pytest.raises(CaseError) as e:
        load_case(COUPLED, [override])
    msg = str(e.value)
    assert "\n" not in msg and key in msg and "expected" in msg and str(COUPLED.name) in msg


def test_run_slewing_caches_and_measures(tmp_path):
    from validate.cache import Cache
    from validate.runs import Runs
    from validate.slewing import run_slewing, slewing_checks, slewing_metrics

    case = load_case(COUPLED, ["slewing.fast.t_end=0.6"])
    cache = Cache(tmp_path / "cache")
    res = run_slewing(case, "fast", runs=Runs(case, cache), models=("rom_a", "rom_b"), gear_ratios=(1.0, 3.0))
    assert cache.stats.computed == 8 and not res.missing
    again = run_slewing(case, "fast", runs=Runs(case, cache), models=("rom_a", "rom_b"), gear_ratios=(1.0, 3.0))
    assert cache.stats.hits == 8 and cache.stats.computed == 8
    assert np.array_equal(res.get("rom_b", "nonideal", 3.0)["tip"], again.get("rom_b", "nonideal", 3.0)["tip"])
    mt = slewing_metrics(res)
    assert mt["ideal_vs_nonideal/rom_b/Ng=1/tip_rel"] > mt["ideal_vs_nonideal/rom_b/Ng=3/tip_rel"] > 0
    assert mt["energy_closure/rom_b/nonideal/Ng=1"] < 1e-8
    assert "energy_closure/rom_a/nonideal/Ng=1" not in mt        # the printed model has no energy
    rows = slewing_checks(res)
    assert all(r["ok"] for r in rows if r["value"] is not None)
    assert any(r["value"] is None for r in rows)                 # FE not run: reported, not faked
    assert len(res.coefficients) == 52
    # ROM (a) is flagged as the printed model, with its reading of the print
    ra = res.get("rom_a", "nonideal", 1.0)
    assert "AS PRINTED" in ra.warnings[0] and ra.provenance.settings["voltage_gain"] == "T/Kb"
    # a different profile is a different cache entry
    run_slewing(case, "full", runs=Runs(case, cache), models=("rom_b",), gear_ratios=(1.0,))
    assert cache.stats.computed == 10


def test_cli_slewing(tmp_path, capsys, monkeypatch):
    from validate.cli import main

    monkeypatch.chdir(tmp_path)
    rc = main(["slewing", str(COUPLED), "--set", "slewing.fast.t_end=0.3", "--model", "rom_b",
               "--cache", str(tmp_path / "c"), "--no-progress", "--coefficients"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "ideal vs nonideal" in out and "c1" in out and "[agrees]" in out
    rc = main(["slewing", str(ROOT / "cases" / "tbeam_chen2022.toml")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "not a slewing case" in err
    rc = main(["slewing", str(COUPLED), "--model", "ROM_C"])
    err = capsys.readouterr().err
    assert rc == 2 and "--model" in err and err.count("\n") == 1


def test_aggregate_metrics_are_known_threshold_keys():
    from validate.case import THRESHOLD_KEYS
    from validate.slewing import AGGREGATES

    assert set(AGGREGATES) <= set(THRESHOLD_KEYS)
    for p in (NULL, COUPLED):
        assert set(load_case(p).thresholds.values) <= set(AGGREGATES)
