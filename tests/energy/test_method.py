"""energy.measure: calibrated windows, warm-up, repeats, per-call medians, spread, baseline."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import energy
from energy.errors import EnergyError, MeterUnavailableError
from energy.method import calibrate, subtract_idle, window
from energy.testing import ZoneSpec, add_energy, build_powercap, server


def spin(iterations: int = 2_000) -> int:
    return sum(i * i for i in range(iterations))


def test_powercap_energy_per_call_is_exact_whatever_the_window(tmp_path: Path) -> None:
    # Every call moves the package counter by 1234 µJ and dram by 100 µJ: per call, whatever
    # the calibrated number of calls, that is 1.334 mJ exactly.
    root = build_powercap(tmp_path, server(1))
    calls = []

    def work(tag: str, *, scale: int) -> None:
        calls.append(tag)
        add_energy(root, "intel-rapl:0", 1234 * scale)
        add_energy(root, "intel-rapl:0:0", 100 * scale)

    m = energy.measure(work, "x", scale=1, meter=energy.PowercapMeter(root),
                       min_window_s=0.01, repeats=3, warmup=1)
    assert m.joules == pytest.approx(1334e-6)
    assert m.joules_spread == pytest.approx((1334e-6, 1334e-6))
    assert m.domains == pytest.approx({"package-0": 1234e-6, "dram": 100e-6})
    assert m.meter == "powercap" and m.estimated is False
    assert m.source == "measured: RAPL powercap package-0+dram"
    assert m.repeats == 3 and m.calls_per_window >= 1
    assert set(calls) == {"x"} and len(calls) >= (1 + 3) * m.calls_per_window
    assert m.baseline_subtracted is False


def test_windows_are_long_enough_for_the_counter(tmp_path: Path) -> None:
    # A powercap meter resolves 100 ms windows to ~1 %: even with min_window_s tiny, a
    # measured window is never shorter than that.
    root = build_powercap(tmp_path, [ZoneSpec("intel-rapl:0", "package-0")])
    meter = energy.PowercapMeter(root)
    target = max(0.001, meter.resolution_window_s)
    n = calibrate(spin, target)
    for _ in range(3):
        sample, count = window(meter, spin, n, target)
        assert count >= n
        assert sample.seconds >= target


def test_medians_and_spread_bracket_each_other_with_the_model() -> None:
    m = energy.measure(spin, 5_000, meter=energy.ModelMeter(5.0), min_window_s=0.02, repeats=5)
    assert m.joules is not None and m.joules_spread is not None
    lo, hi = m.joules_spread
    assert lo <= m.joules <= hi
    assert m.seconds_spread[0] <= m.seconds <= m.seconds_spread[1]
    assert m.joules == pytest.approx(m.cpu_seconds * 5.0)
    assert m.estimated is True and m.source.startswith("estimated: model, 5.0 W")
    assert m.watts == pytest.approx(m.joules / m.seconds)
    assert m.to_dict()["joules"] == m.joules


def test_time_only_meter_has_no_joules_and_says_so() -> None:
    m = energy.measure(spin, meter=energy.NullMeter(), min_window_s=0.01, repeats=2,
                       baseline=True)
    assert m.joules is None and m.joules_spread is None and m.watts is None
    assert m.seconds > 0 and m.meter == "none" and "time only" in m.source
    assert m.baseline_subtracted is False


def test_baseline_subtracts_idle_energy_scaled_to_the_window() -> None:
    work = energy.Sample(joules=10.0, domains={"package-0": 8.0, "dram": 2.0}, seconds=2.0)
    idle = energy.Sample(joules=1.0, domains={"package-0": 0.75, "dram": 0.25}, seconds=1.0)
    subtract_idle(work, idle)
    assert work.joules == pytest.approx(8.0)
    assert work.domains == pytest.approx({"package-0": 6.5, "dram": 1.5})


def test_baseline_with_the_model_removes_next_to_nothing() -> None:
    # An idle process burns (almost) no CPU time, so the model's idle baseline is ~0.
    m = energy.measure(spin, meter=energy.ModelMeter(4.0), min_window_s=0.02, repeats=2,
                       baseline=True)
    assert m.baseline_subtracted is True
    assert m.joules is not None and m.joules == pytest.approx(m.cpu_seconds * 4.0, rel=0.2)


@pytest.mark.parametrize("kwargs, needle", [
    ({"repeats": 0}, "repeats"), ({"repeats": 1.5}, "repeats"),
    ({"min_window_s": -1}, "min_window_s"), ({"min_window_s": math.nan}, "min_window_s"),
    ({"warmup": -1}, "warmup"),
])
def test_bad_arguments_name_the_value(kwargs: dict, needle: str) -> None:
    with pytest.raises(EnergyError, match=needle):
        energy.measure(spin, meter=energy.NullMeter(), **kwargs)


def test_not_callable_and_unavailable_meter_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EnergyError, match="callable"):
        energy.measure(42)  # type: ignore[arg-type]
    with pytest.raises(MeterUnavailableError, match="does not exist"):
        energy.measure(spin, meter=energy.PowercapMeter(tmp_path / "absent"))


def test_known_call_count_skips_calibration():
    calls = []
    m = energy.measure(lambda: calls.append(1), meter=energy.NullMeter(), min_window_s=1e-6,
                       repeats=2, warmup=0, calls=7)
    assert m.calls_per_window == 7
    assert len(calls) == 14  # two windows of seven calls, no calibration calls
    with pytest.raises(EnergyError, match="calls=0"):
        energy.measure(lambda: None, calls=0)
