"""``gmmval bench --fe``: the FE speed benchmark reports per-simulated-second cost of the run it timed."""
import json

import pytest

from validate.cli import main


def test_bench_fe_times_the_transient_it_ran(capsys):
    assert main(["bench", "--fe", "--t-max", "0.2", "--fe-elements", "ancf", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the run covers the requested simulated time (the steady-state check must not stop it early)
    assert abs(out["transient_sim_s"] - 0.2) < 2 * out["time_step"]
    assert out["wall_per_sim_s"] > 0 and out["cpu_per_sim_s"] > 0
    assert out["modal_wall_s"] > 0


def test_bench_fe_bad_sim_time_is_one_line(capsys):
    assert main(["bench", "--fe", "--t-max", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--t-max" in err[0]


@pytest.mark.slow
def test_bench_workers_times_the_sweep_serially_and_on_the_cluster(capsys):
    """``bench --workers 1`` with 2 simulated s per run: six FE runs serially and on one worker
    process, each exactly the requested time (steady_tol below round-off: none stops early), with
    bit-identical results (the ratio itself is the machine's, not checked here). Slow (~10 s): the
    executor's identical-results and failure tests are in the default run (tests/test_executor.py)."""
    assert main(["bench", "--workers", "1", "--t-max", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["runs"] == 6 and out["workers"] == 1 and out["identical_results"] is True
    assert out["serial_wall_s"] > 0 and out["parallel_wall_s"] > 0
    assert out["ratio"] == out["serial_wall_s"] / out["parallel_wall_s"]
    assert len(out["run_wall_s_serial"]) == len(out["run_wall_s_parallel"]) == 6


def test_bench_workers_bad_input_is_one_line(capsys):
    for args, word in ((["--workers", "0"], "--workers 0"), (["--workers", "2", "--fe"], "--fe and --workers"),
                       (["--workers", "1", "--t-max", "1"], "--t-max 1")):
        assert main(["bench", *args]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0], err
