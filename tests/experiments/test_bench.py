"""armtrack bench's scenarios: the shortened baseline resolves and runs (the metric
windows of the 22 s scenario do not fit a 1 s run)."""

from armtrack.experiments.bench import _with_duration, format_bench
from armtrack.scenario import builtin_scenario_path, load_scenario


def test_the_shortened_baseline_scenario_resolves_and_keeps_what_fits():
    sc = load_scenario(builtin_scenario_path("planar2_load_change"))
    short = _with_duration(sc, 1.0)
    assert short.options.duration_s == 1.0 and short.events == ()
    assert _with_duration(sc, 6.0).events[0].time_s == 5.0


def test_the_bench_table_has_measurements_not_targets():
    from armtrack.experiments.bench import BenchReport, Timing

    t = Timing("engine planar2", 1000, 0.01, 0.002)
    text = format_bench(BenchReport(t, t, t, t, 1e-16, (0.5, 0.5, 0.5)))
    assert "target" not in text.lower() and "MISSED" not in text
    assert "x the fused loop" in text and "speed-up" in text
