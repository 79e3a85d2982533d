"""meters(), auto(), get_meter() and the pyRAPL adapter, on this machine and on built trees."""

from __future__ import annotations

import sys
import types
from dataclasses import dataclass
from pathlib import Path

import pytest

import energy
from energy.errors import CounterError, EnergyError, MeterUnavailableError
from energy.powercap import DEFAULT_ROOT


def test_every_backend_is_listed_in_preference_order() -> None:
    statuses = energy.meters()
    assert [s.name for s in statuses] == ["powercap", "pyrapl", "model", "none"]
    assert all(s.reason for s in statuses)
    assert statuses[2].available and statuses[3].available


@pytest.fixture
def no_counters(monkeypatch: pytest.MonkeyPatch) -> None:
    """powercap and pyRAPL unavailable, whatever this machine has."""
    monkeypatch.setattr(energy.PowercapMeter, "_unavailable_reason", lambda self: "no RAPL (test)")
    monkeypatch.setattr(energy.PyRAPLMeter, "_unavailable_reason", lambda self: "no pyRAPL (test)")


def test_powercap_here_says_why_it_is_unavailable() -> None:
    powercap = energy.PowercapMeter().status()
    if powercap.available:
        pytest.skip(f"this machine has readable RAPL counters: {powercap.reason}")
    assert DEFAULT_ROOT in powercap.reason or "root" in powercap.reason


def test_without_counters_auto_picks_the_model_with_its_power(no_counters: None) -> None:
    meter = energy.auto()
    assert isinstance(meter, energy.ModelMeter)
    with meter.measure() as s:
        sum(range(10_000))
    assert s.estimated is True and s.source.startswith("estimated: model")
    powered = energy.auto(watts_per_thread=9.0)
    assert isinstance(powered, energy.ModelMeter) and powered.watts_per_thread == 9.0


def test_get_meter_by_name(no_counters: None) -> None:
    assert isinstance(energy.get_meter("none"), energy.NullMeter)
    assert isinstance(energy.get_meter("model", watts_per_thread=3.0), energy.ModelMeter)
    with pytest.raises(EnergyError, match="unknown meter 'rapl'; choose from auto, powercap"):
        energy.get_meter("rapl")
    with pytest.raises(MeterUnavailableError, match="powercap"):
        energy.get_meter("powercap")


def test_pyrapl_status_says_it_is_not_installed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pyRAPL", None)  # import pyRAPL raises ImportError
    assert energy.PyRAPLMeter().status() == energy.MeterStatus(
        "pyrapl", False, "pyRAPL is not installed (pip install 'approxkit[rapl]')")


def test_pyrapl_status_says_why_an_installed_pyrapl_cannot_measure(
        monkeypatch: pytest.MonkeyPatch) -> None:
    module = types.ModuleType("pyRAPL")

    def setup() -> None:
        raise PermissionError("/sys/class/powercap/intel-rapl:0/energy_uj")

    module.setup = setup  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "pyRAPL", module)
    status = energy.PyRAPLMeter().status()
    assert not status.available
    assert status.reason == ("pyRAPL is installed but cannot read RAPL: PermissionError: "
                             "/sys/class/powercap/intel-rapl:0/energy_uj")


@dataclass
class _Result:
    pkg: list[float] | None
    dram: list[float] | None


def _fake_pyrapl(monkeypatch: pytest.MonkeyPatch, pkg: list[float], dram: list[float] | None):
    """A pyRAPL module whose Measurement reports the given µJ per socket (pyRAPL's own shape)."""
    module = types.ModuleType("pyRAPL")

    class Measurement:
        def __init__(self, label: str) -> None:
            self.result: _Result | None = None

        def begin(self) -> None:
            pass

        def end(self) -> None:
            self.result = _Result(pkg, dram)

    module.setup = lambda: None  # type: ignore[attr-defined]
    module.Measurement = Measurement  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "pyRAPL", module)


def test_pyrapl_adapter_converts_sockets_and_dram(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_pyrapl(monkeypatch, pkg=[2e6, 3e6], dram=[0.5e6, 1.5e6])
    meter = energy.PyRAPLMeter()
    assert meter.status().available
    with meter.measure() as s:
        pass
    assert s.joules == pytest.approx(7.0)
    assert s.domains == pytest.approx({"package-0": 2.0, "package-1": 3.0, "dram": 2.0})
    assert s.source == "measured: RAPL via pyRAPL package-0+package-1+dram"
    assert s.estimated is False


def test_pyrapl_adapter_refuses_a_wrapped_reading(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_pyrapl(monkeypatch, pkg=[-4e9], dram=None)
    meter = energy.PyRAPLMeter()
    with pytest.raises(CounterError, match="does not correct"), meter.measure():
        pass


def test_auto_prefers_powercap_when_it_works(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from energy import status
    from energy.testing import build_powercap, server

    root = build_powercap(tmp_path, server(1))
    real = status.candidates

    def with_tree(**kwargs: object) -> list[energy.Meter]:
        return [energy.PowercapMeter(root), *real(**kwargs)[1:]]  # type: ignore[arg-type]

    monkeypatch.setattr(status, "candidates", with_tree)
    assert isinstance(energy.auto(), energy.PowercapMeter)
    assert energy.meters()[0].available
