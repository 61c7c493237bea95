"""``gmmval bench --fe``: the FE speed benchmark reports per-simulated-second cost of the run it timed."""
import json

from validate.cli import main


def test_bench_fe_times_the_transient_it_ran(capsys):
    assert main(["bench", "--fe", "--fe-sim", "0.2", "--fe-elements", "ancf", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the run covers the requested simulated time (the steady-state check must not stop it early)
    assert abs(out["transient_sim_s"] - 0.2) < 2 * out["time_step"]
    assert out["wall_per_sim_s"] > 0 and out["cpu_per_sim_s"] > 0
    assert out["modal_wall_s"] > 0


def test_bench_fe_bad_sim_time_is_one_line(capsys):
    assert main(["bench", "--fe", "--fe-sim", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--fe-sim" in err[0]
