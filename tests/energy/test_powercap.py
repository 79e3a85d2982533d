"""The powercap reader against sysfs-shaped trees (energy.testing lays them out as the kernel does)."""

from __future__ import annotations

import errno
import os
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import energy
from energy.errors import CounterError, CounterWrapError, MeterUnavailableError
from energy.testing import (
    DRAM_RANGE_UJ,
    PACKAGE_RANGE_UJ,
    ZoneSpec,
    add_energy,
    amd,
    build_powercap,
    laptop,
    multi_die,
    server,
    set_energy,
)


def measure_deltas(meter: energy.PowercapMeter, root: Path, deltas: dict[str, int]) -> energy.Sample:
    """One window during which each zone's counter advances by `deltas[zone id]` µJ."""
    with meter.measure() as sample:
        for zone_id, delta in deltas.items():
            add_energy(root, zone_id, delta)
    return sample


def test_one_socket_laptop_adds_neither_children_nor_psys_nor_mmio(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, laptop())
    meter = energy.PowercapMeter(root)
    sample = measure_deltas(meter, root, {
        "intel-rapl:0": 5_000_000, "intel-rapl:0:0": 3_000_000, "intel-rapl:0:1": 1_000_000,
        "intel-rapl:1": 9_000_000, "intel-rapl-mmio:0": 7_000_000,
    })
    assert sample.joules == pytest.approx(5.0)
    assert sample.domains == pytest.approx(
        {"package-0": 5.0, "core": 3.0, "uncore": 1.0, "psys": 9.0})
    assert sample.source == "measured: RAPL powercap package-0"
    assert sample.estimated is False
    assert sample.meter == "powercap"
    reason = meter.status().reason
    assert "intel-rapl-mmio:0 duplicates package-0" in reason
    assert "psys" in reason and "not added" in reason


def test_two_sockets_add_packages_and_their_dram(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(2, core=True))
    sample = measure_deltas(energy.PowercapMeter(root), root, {
        "intel-rapl:0": 10_000_000, "intel-rapl:0:0": 6_000_000, "intel-rapl:0:1": 2_000_000,
        "intel-rapl:1": 20_000_000, "intel-rapl:1:0": 8_000_000, "intel-rapl:1:1": 3_000_000,
    })
    assert sample.joules == pytest.approx(10 + 2 + 20 + 3)
    assert sample.domains == pytest.approx(
        {"package-0": 10.0, "package-1": 20.0, "core": 14.0, "dram": 5.0})
    assert sample.source == "measured: RAPL powercap package-0+package-1+dram"


def test_multi_die_packages_are_each_counted_once(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, multi_die(2))
    sample = measure_deltas(energy.PowercapMeter(root), root, {
        "intel-rapl:0": 4_000_000, "intel-rapl:0:0": 1_000_000,
        "intel-rapl:1": 6_000_000, "intel-rapl:1:0": 2_000_000,
    })
    assert sample.joules == pytest.approx(13.0)
    assert set(sample.domains) == {"package-0-die-0", "package-0-die-1", "dram"}
    assert sample.source == "measured: RAPL powercap package-0-die-0+package-0-die-1+dram"


def test_hex_zone_ids_beyond_nine_are_read(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(12, dram=False))
    assert (root / "intel-rapl:b").is_dir()
    meter = energy.PowercapMeter(root)
    deltas = {f"intel-rapl:{i:x}": (i + 1) * 1_000_000 for i in range(12)}
    sample = measure_deltas(meter, root, deltas)
    assert sample.domains["package-11"] == pytest.approx(12.0)
    assert sample.domains["package-10"] == pytest.approx(11.0)
    assert sample.joules == pytest.approx(sum(range(1, 13)))
    assert [z.index for z in meter.topology.zones][-2:] == [(10,), (11,)]


def test_mmio_alone_is_used(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, [ZoneSpec("intel-rapl-mmio:0", "package-0", 100)])
    sample = measure_deltas(energy.PowercapMeter(root), root, {"intel-rapl-mmio:0": 2_500_000})
    assert sample.joules == pytest.approx(2.5)


def test_missing_dram_leaves_the_package(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1, dram=False))
    sample = measure_deltas(energy.PowercapMeter(root), root, {"intel-rapl:0": 1_500_000})
    assert sample.joules == pytest.approx(1.5)
    assert sample.domains == pytest.approx({"package-0": 1.5})


def test_amd_package_and_core(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, amd(1))
    sample = measure_deltas(energy.PowercapMeter(root), root,
                            {"intel-rapl:0": 3_000_000, "intel-rapl:0:0": 2_000_000})
    assert sample.joules == pytest.approx(3.0)
    assert sample.domains == pytest.approx({"package-0": 3.0, "core": 2.0})


def test_psys_alone_is_the_total(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, [ZoneSpec("intel-rapl:0", "psys", 0)])
    sample = measure_deltas(energy.PowercapMeter(root), root, {"intel-rapl:0": 4_000_000})
    assert sample.joules == pytest.approx(4.0)
    assert sample.source == "measured: RAPL powercap psys"


def test_nested_device_tree_reads_like_the_class_directory(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, laptop())
    nested = tmp_path / "devices" / "virtual" / "powercap"
    flat, deep = energy.PowercapMeter(root).topology, energy.PowercapMeter(nested).topology
    assert [z.id for z in flat.zones] == [z.id for z in deep.zones]
    assert flat.total == deep.total


def test_one_wrap_is_corrected(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, [ZoneSpec("intel-rapl:0", "package-0", PACKAGE_RANGE_UJ - 1_000)])
    meter = energy.PowercapMeter(root)
    with meter.measure() as sample:
        set_energy(root, "intel-rapl:0", 4_000)
    assert sample.joules == pytest.approx(5_000 / 1e6)


def test_window_longer_than_one_wrap_is_refused_with_the_reason(tmp_path: Path) -> None:
    # 1 J of counter range at 100 W plausible power wraps every 10 ms: a 30 ms window may
    # have wrapped several times, so no reading can be trusted.
    root = build_powercap(tmp_path, [ZoneSpec("intel-rapl:0", "package-0", 10, 1_000_000)])
    meter = energy.PowercapMeter(root, max_plausible_watts=100)
    with pytest.raises(CounterWrapError, match="more than one wrap") as info:
        with meter.measure() as sample:
            time.sleep(0.03)
            set_energy(root, "intel-rapl:0", 20)
    assert "max_energy_range_uj = 1000000" in str(info.value)
    assert sample.seconds >= 0.03  # the window's time is still there to inspect


@pytest.fixture
def denying_opener():
    """An opener that refuses energy_uj as the kernel does for non-root users since 5.10."""
    def opener(path: str, flags: int) -> int:
        if path.endswith("energy_uj"):
            raise PermissionError(errno.EACCES, "Permission denied", path)
        return os.open(path, flags)
    return opener


def test_root_only_counter_is_explained_in_the_status(tmp_path: Path, denying_opener) -> None:
    root = build_powercap(tmp_path, laptop())
    meter = energy.PowercapMeter(root, opener=denying_opener)
    status = meter.status()
    assert status.available is False
    for needed in ("readable only by root", "CVE-2020-8694", "udev", "chmod", str(root)):
        assert needed in status.reason
    with pytest.raises(MeterUnavailableError, match="readable only by root"):
        meter.measure()


def test_garbage_counter_is_reported_not_parsed(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1))
    (root / "intel-rapl:0:0" / "energy_uj").write_text("not-a-number\n")
    status = energy.PowercapMeter(root).status()
    assert status.available is False
    assert "intel-rapl:0:0/energy_uj" in status.reason and "'not-a-number'" in status.reason


def test_garbage_range_is_reported(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1))
    (root / "intel-rapl:0" / "max_energy_range_uj").write_text("0\n")
    reason = energy.PowercapMeter(root).status().reason
    assert "max_energy_range_uj" in reason and "wrap-around" in reason


def test_garbage_during_a_window_raises_counter_error(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1))
    meter = energy.PowercapMeter(root)
    with pytest.raises(CounterError, match="intel-rapl|RAPL"), meter.measure():
        (root / "intel-rapl:0" / "energy_uj").write_text("garbage")


def test_missing_root_and_empty_root_say_why(tmp_path: Path) -> None:
    missing = energy.PowercapMeter(tmp_path / "nope").status()
    assert not missing.available and "does not exist" in missing.reason
    (tmp_path / "empty").mkdir()
    empty = energy.PowercapMeter(tmp_path / "empty").status()
    assert not empty.available and "no intel-rapl zones" in empty.reason


def test_zone_without_counter_is_skipped(tmp_path: Path) -> None:
    root = build_powercap(tmp_path, server(1))
    (root / "intel-rapl:0:0" / "energy_uj").unlink()
    meter = energy.PowercapMeter(root)
    assert [z.name for z in meter.topology.zones] == ["package-0"]


layouts = st.fixed_dictionaries({
    "sockets": st.integers(1, 12),
    "children": st.lists(st.sampled_from(["core", "uncore", "dram"]), unique=True),
    "psys": st.booleans(),
    "mmio": st.booleans(),
})


def _zones(layout: dict, starts: st.DataObject) -> list[ZoneSpec]:
    zones = []
    for s in range(layout["sockets"]):
        zones.append(ZoneSpec(f"intel-rapl:{s:x}", f"package-{s}"))
        for i, name in enumerate(layout["children"]):
            span = DRAM_RANGE_UJ if name == "dram" else PACKAGE_RANGE_UJ
            zones.append(ZoneSpec(f"intel-rapl:{s:x}:{i:x}", name, 0, span))
    if layout["psys"]:
        zones.append(ZoneSpec(f"intel-rapl:{layout['sockets']:x}", "psys"))
    if layout["mmio"]:
        zones.append(ZoneSpec("intel-rapl-mmio:0", "package-0"))
    return [ZoneSpec(z.id, z.name, starts.draw(st.integers(0, z.max_energy_range_uj - 1)),
                     z.max_energy_range_uj) for z in zones]


@settings(max_examples=40, deadline=None)
@given(layout=layouts, data=st.data())
def test_total_matches_an_independent_reference(layout: dict, data: st.DataObject) -> None:
    zones = _zones(layout, data)
    deltas = {z.id: data.draw(st.integers(0, z.max_energy_range_uj - 1)) for z in zones}
    # Reference: packages plus their dram; core/uncore are inside the package, psys contains
    # the packages, the MMIO zone duplicates package-0. Deltas may cross the wrap point once.
    expected = sum(d for zid, d in deltas.items()
                   if zid.startswith("intel-rapl:") and (
                       (zid.count(":") == 1 and not zid.endswith(f":{layout['sockets']:x}"))
                       or (zid.count(":") == 2 and layout["children"][int(zid.split(":")[2], 16)] == "dram")
                   )) / 1e6
    with tempfile.TemporaryDirectory() as tmp:
        root = build_powercap(tmp, zones)
        sample = measure_deltas(energy.PowercapMeter(root), root, deltas)
    assert sample.joules == pytest.approx(expected, rel=1e-12, abs=1e-9)
    for name in layout["children"]:
        expected_child = sum(d for zid, d in deltas.items() if zid.count(":") == 2
                             and layout["children"][int(zid.split(":")[2], 16)] == name) / 1e6
        assert sample.domains[name] == pytest.approx(expected_child, rel=1e-12, abs=1e-9)
    assert "intel-rapl-mmio:0" not in str(sample.domains)
