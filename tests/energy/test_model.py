"""The model meter on real CPU work, its power figure and where that figure came from."""

from __future__ import annotations

import math
import time

import pytest

import energy
from energy.errors import EnergyError
from energy.model import DEFAULT_WATTS_PER_THREAD, tdp_for


def busy(iterations: int) -> int:
    total = 0
    for i in range(iterations):
        total += i * i
    return total


def test_estimate_grows_with_cpu_time_and_is_cpu_time_times_power() -> None:
    meter = energy.ModelMeter(watts_per_thread=6.0)
    samples = []
    for iterations in (50_000, 400_000):
        with meter.measure() as sample:
            busy(iterations)
        samples.append(sample)
    short, long = samples
    assert long.cpu_seconds > short.cpu_seconds > 0
    assert long.joules is not None and short.joules is not None
    assert long.joules > short.joules
    for s in samples:
        assert s.joules == pytest.approx(s.cpu_seconds * 6.0)
        assert s.domains == {"cpu": s.joules}
        assert s.estimated is True
        assert s.source == "estimated: model, 6.0 W per hardware thread (user-given)"


def test_sleeping_costs_far_less_than_spinning_for_as_long() -> None:
    meter = energy.ModelMeter()
    with meter.measure() as idle:
        time.sleep(0.05)
    with meter.measure() as spin:  # 50 ms of this process's CPU, however busy the machine is
        deadline = time.process_time() + 0.05
        while time.process_time() < deadline:
            pass
    assert idle.joules is not None and spin.joules is not None
    assert spin.cpu_seconds >= 0.05
    assert idle.joules < spin.joules / 5


def test_default_power_is_stated_for_an_unknown_cpu() -> None:
    meter = energy.ModelMeter(cpu_model="Imaginary CPU 9000")
    assert meter.watts_per_thread == DEFAULT_WATTS_PER_THREAD
    assert meter.source == "estimated: model, 4.0 W per hardware thread (default)"


def test_tdp_table_gives_power_per_thread_and_says_so() -> None:
    meter = energy.ModelMeter(cpu_model="Intel(R) Core(TM) i7-8650U CPU @ 1.90GHz")
    assert meter.watts_per_thread == pytest.approx(15 / 8)
    assert "TDP 15 W / 8 threads of Intel(R) Core(TM) i7-8650U" in meter.source
    assert tdp_for("AMD EPYC 7742 64-Core Processor") == (225.0, 128)


def test_tdp_table_does_not_match_a_different_model_with_a_shared_prefix() -> None:
    assert tdp_for("Intel(R) Core(TM) i9-9900KS CPU @ 4.00GHz") is None
    assert tdp_for("Intel(R) Xeon(R) Gold 6248R CPU @ 3.00GHz") is None
    assert tdp_for("AMD Ryzen 7 5800X3D 8-Core Processor") is None


def test_user_power_overrides_the_table() -> None:
    meter = energy.ModelMeter(12.5, cpu_model="Intel(R) Core(TM) i7-8650U CPU @ 1.90GHz")
    assert meter.watts_per_thread == 12.5 and "user-given" in meter.source


@pytest.mark.parametrize("bad", [-1, 0, 0.0, math.nan, math.inf, "4", True])
def test_bad_power_is_refused_with_the_value(bad: object) -> None:
    with pytest.raises(EnergyError, match="finite number > 0") as info:
        energy.ModelMeter(bad)  # type: ignore[arg-type]
    assert repr(bad) in str(info.value)
