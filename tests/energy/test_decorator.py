"""@energy.measured, the CSV energy log, meter reprs, and the `with energy.measure(...)` slip."""

from __future__ import annotations

import csv
import io
import time
from datetime import datetime
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import energy
from energy.errors import EnergyError
from energy.log import COLUMNS, write_csv
from energy.testing import add_energy, build_powercap, server


def read_log(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_every_call_is_one_sample_with_the_energy_of_that_call(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1))
    meter = energy.PowercapMeter(root)

    @energy.measured(meter=meter)
    def work(uj: int, *, dram: int = 0) -> int:
        add_energy(root, "intel-rapl:0", uj)
        add_energy(root, "intel-rapl:0:0", dram)
        return uj + dram

    assert work(1000) == 1000 and work(250, dram=50) == 300
    assert [s.joules for s in work.samples] == pytest.approx([1000e-6, 300e-6])
    assert work.samples[1].domains == pytest.approx({"package-0": 250e-6, "dram": 50e-6})
    assert all(s.meter == "powercap" and not s.estimated for s in work.samples)
    assert work.__name__ == "work" and work.samples.name.endswith("work")
    assert "(2 calls)" in repr(work)


def test_the_model_meter_estimates_each_call_from_its_cpu_time() -> None:
    @energy.measured(meter=energy.ModelMeter(10.0))
    def spin(n: int) -> int:
        return sum(i * i for i in range(n))

    before = time.time()
    spin(200_000)
    (sample,) = spin.samples
    assert sample.estimated and sample.source.startswith("estimated: model, 10.0 W")
    assert sample.joules == pytest.approx(10.0 * sample.cpu_seconds)
    assert sample.cpu_seconds > 0 and sample.seconds > 0
    assert before <= sample.started_at <= time.time()


def test_bare_decorator_uses_the_best_meter_and_a_raising_call_is_not_recorded() -> None:
    @energy.measured
    def fails(flag: bool) -> str:
        if flag:
            raise KeyError("boom")
        return "ok"

    with pytest.raises(KeyError):
        fails(True)
    assert fails.samples == []
    assert fails(False) == "ok" and len(fails.samples) == 1
    assert fails.meter is not None and fails.samples[0].meter == energy.auto().name


def test_methods_are_bound_and_share_the_functions_samples() -> None:
    class Planner:
        def __init__(self, k: int) -> None:
            self.k = k

        @energy.measured(meter=energy.NullMeter())
        def plan(self, x: int) -> int:
            return self.k * x

    assert Planner(2).plan(5) == 10 and Planner(3).plan(5) == 15
    assert len(Planner.plan.samples) == 2
    assert all(s.joules is None and s.seconds >= 0 for s in Planner.plan.samples)


def test_a_meter_given_positionally_or_not_a_meter_is_refused_by_name() -> None:
    with pytest.raises(EnergyError, match=r"meter=\.\.\."):
        energy.measured(energy.NullMeter())  # type: ignore[call-overload]
    with pytest.raises(EnergyError, match="'watts'"):
        energy.measured(meter="watts")  # type: ignore[arg-type]
    with pytest.raises(EnergyError, match="42"):
        energy.measured(42)  # type: ignore[call-overload]


def test_samples_go_to_a_csv_log_appended_with_one_header(tmp_path: Path) -> None:
    @energy.measured(meter=energy.ModelMeter(4.0))
    def spin() -> int:
        return sum(range(50_000))

    for _ in range(3):
        spin()
    log = tmp_path / "logs" / "energy.csv"
    assert spin.samples.to_csv(log) == 3
    assert write_csv(spin.samples[:1], log, name="again") == 1
    assert log.read_text().count("timestamp,") == 1
    rows = read_log(log)
    assert tuple(rows[0]) == COLUMNS and len(rows) == 4
    assert [r["name"] for r in rows] == [spin.samples.name] * 3 + ["again"]
    for r, s in zip(rows, [*spin.samples, spin.samples[0]], strict=True):
        assert float(r["joules"]) == s.joules and float(r["seconds"]) == s.seconds
        assert float(r["watts"]) == pytest.approx(s.joules / s.seconds)
        assert r["estimated"] == "true" and r["source"] == s.source and r["meter"] == "model"
        assert r["domains"] == f"cpu={s.domains['cpu']!r}"
        assert datetime.fromisoformat(r["timestamp"]).timestamp() == pytest.approx(s.started_at)


def test_time_only_samples_have_empty_energy_columns(capsys: pytest.CaptureFixture[str]) -> None:
    @energy.measured(meter=energy.NullMeter())
    def nothing() -> None:
        return None

    nothing()
    nothing.samples.to_csv("-")
    (row,) = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert row["joules"] == "" and row["watts"] == "" and row["domains"] == ""
    assert row["source"] == "none: time only, no energy meter"


@given(st.dictionaries(st.sampled_from(["package-0", "dram", "core", "package-1"]),
                       st.floats(0, 1e6, allow_nan=False), min_size=1),
       st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=20))
def test_a_csv_row_reads_back_to_the_sample(domains: dict[str, float], name: str) -> None:
    sample = energy.Sample(joules=sum(domains.values()), domains=domains, seconds=0.5,
                           cpu_seconds=0.25, source='measured: "quoted", and, commas',
                           meter="powercap", started_at=1.5e9)
    out = io.StringIO()
    csv.DictWriter(out, fieldnames=COLUMNS).writerow(energy.log.row(sample, name))
    (back,) = list(csv.DictReader(io.StringIO(out.getvalue()), fieldnames=COLUMNS))
    assert back["name"] == name and back["source"] == sample.source
    assert float(back["joules"]) == sample.joules
    parsed = dict(part.split("=") for part in back["domains"].split(";"))
    assert {k: float(v) for k, v in parsed.items()} == domains


def test_a_file_that_is_not_an_energy_log_is_refused_untouched(tmp_path: Path) -> None:
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(EnergyError, match="other.csv is not an energy log"):
        write_csv([energy.Sample(joules=1.0)], other)
    assert other.read_text() == "a,b\n1,2\n"


def test_meters_print_as_what_they_are(tmp_path: Path) -> None:
    assert repr(energy.ModelMeter(4.0)) == "ModelMeter(4.0 W per hardware thread, estimated)"
    assert repr(energy.ModelMeter(1.875)) == "ModelMeter(1.88 W per hardware thread, estimated)"
    assert repr(energy.NullMeter()) == "NullMeter(time only, no joules)"
    assert repr(energy.PowercapMeter(tmp_path)) == f"PowercapMeter({str(tmp_path)!r}, measured RAPL)"
    assert repr(energy.PyRAPLMeter()) == "PyRAPLMeter(measured RAPL through pyRAPL)"
    assert " object at 0x" not in repr(energy.auto())


def test_measure_used_as_a_context_manager_says_what_to_use() -> None:
    def work() -> int:
        return sum(range(100))

    with pytest.raises(TypeError, match=r"not a context manager.*meter\.measure\(\).*@energy\.measured"):
        with energy.measure(work, meter=energy.NullMeter(), min_window_s=0.001, repeats=1):
            pass
    with pytest.raises(TypeError, match=r"energy\.auto\(\)\.measure\(\)"):
        with energy.measure():  # type: ignore[misc]
            pass
