"""benchmarks/active_zone.py's arithmetic on arrays: the marginal cost per particle is the CPU's
slope over the particles in each size's window, the exponent is the log-log slope of the costs,
and the recorded command leaves out the machine's --keep folder. Exact on made-up logs."""

import math

import pytest

from benchmarks.active_zone import WINDOW, marginal_costs, power_law, recorded_command


def log_of(cpu_of_n, sizes):
    """Log rows (particles, inserted, CPU s) of a run whose CPU is cpu_of_n(n)."""
    return [(n, n, cpu_of_n(n)) for n in sizes]


def test_the_marginal_cost_is_the_slope_in_each_window_not_the_mean():
    # CPU = n^2 / 2000: the marginal cost at n is about n / 1000, the mean cost n / 2000
    log = log_of(lambda n: n * n / 2000.0, range(100, 2001, 100))
    costs = marginal_costs(log, [1000, 2000, 4500])
    # the least-squares slope of a parabola over rows in (n / WINDOW, n] is the derivative at
    # the window's middle row: rows 900, 1000 (n 1000) and 1700-2000 (n 2000)
    assert costs[1000] == pytest.approx(950 / 1000.0, rel=1e-12)
    assert costs[2000] == pytest.approx(1850 / 1000.0, rel=1e-12)
    assert costs[4500] is None  # never reached
    assert WINDOW == 1.25


def test_a_flat_cost_has_exponent_zero_and_a_linear_one_exponent_one():
    assert power_law({1000: 0.1, 2000: 0.1, 4500: 0.1}) == pytest.approx(0.0, abs=1e-12)
    assert power_law({1000: 1.0, 2000: 2.0, 4000: 4.0}) == pytest.approx(1.0, rel=1e-12)
    assert power_law({1000: 1.0, 2000: None}) is None
    assert math.isclose(power_law({10: 1.0, 1000: 100.0}), 1.0)


def test_the_recorded_command_drops_the_keep_folder_and_nothing_else():
    argv = ["scaling", "--keep", "runs/kept", "--every", "100", "--keep=kept2", "--out", "a.json"]
    assert recorded_command(argv) == \
        "python -m benchmarks.active_zone scaling --every 100 --out a.json"


@pytest.mark.parametrize("argv, message", [
    (["scaling", "--reuse", "active_zone:/nowhere/log.json"],
     "active_zone.py: error: cannot read /nowhere/log.json: No such file or directory"),
    (["scaling", "--reuse", "zone:/nowhere/log.json"],
     "active_zone.py: error: --reuse zone:/nowhere/log.json: MODE:JSON with MODE one of "
     "active_zone, full"),
])
def test_a_reused_log_that_cannot_be_used_is_one_line_before_any_run(argv, message,
                                                                     monkeypatch):
    import benchmarks.active_zone as benchmark

    def no_run(*args):
        raise AssertionError("a bad --reuse must stop before any run")
    monkeypatch.setattr(benchmark, "grow", no_run)
    monkeypatch.setattr("sys.argv", ["active_zone.py"] + argv)
    with pytest.raises(SystemExit) as stop:
        benchmark.main()
    assert str(stop.value) == message
