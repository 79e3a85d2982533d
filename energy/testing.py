"""Powercap sysfs trees for tests and benchmarks, laid out as the Linux kernel lays them out.

The kernel keeps the zones nested under ``devices/virtual/powercap/<control type>/`` and
exposes each as a flat symlink in ``class/powercap/``; `build_powercap` writes both and returns
the ``class/powercap`` directory to pass as ``PowercapMeter(root=...)``. The layouts below follow
real machines: a laptop, a desktop, one- and two-socket servers, a multi-die package, AMD.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

#: max_energy_range_uj of a typical Intel package zone (2^32 counts of 61.035 µJ).
PACKAGE_RANGE_UJ = 262143328850
#: ... and of a DRAM zone on servers with a 15.3 µJ DRAM energy unit.
DRAM_RANGE_UJ = 65712999613


@dataclass(frozen=True)
class ZoneSpec:
    """One zone to write: its id (``intel-rapl:0:1``), name, counter and counter range."""

    id: str
    name: str
    energy_uj: int = 0
    max_energy_range_uj: int = PACKAGE_RANGE_UJ

    @property
    def control(self) -> str:
        return self.id.split(":", 1)[0]


def _zone_dir(devices: Path, zone_id: str) -> Path:
    """intel-rapl:0:1 -> devices/intel-rapl/intel-rapl:0/intel-rapl:0:1."""
    parts = zone_id.split(":")
    path = devices / parts[0]
    for depth in range(2, len(parts) + 1):
        path = path / ":".join(parts[:depth])
    return path


def build_powercap(base: str | os.PathLike[str], zones: Iterable[ZoneSpec]) -> Path:
    """Write `zones` under `base` as sysfs does; returns ``base/class/powercap``."""
    base = Path(base)
    devices = base / "devices" / "virtual" / "powercap"
    root = base / "class" / "powercap"
    root.mkdir(parents=True, exist_ok=True)
    for zone in zones:
        control = devices / zone.control
        if not control.is_dir():
            control.mkdir(parents=True)
            (control / "enabled").write_text("1\n")
            (control / "uevent").write_text("")
            (root / zone.control).symlink_to(os.path.relpath(control, root))
        path = _zone_dir(devices, zone.id)
        path.mkdir(parents=True, exist_ok=True)
        files = {
            "name": zone.name,
            "energy_uj": str(zone.energy_uj),
            "max_energy_range_uj": str(zone.max_energy_range_uj),
            "enabled": "1",
            "constraint_0_name": "long_term",
            "constraint_0_power_limit_uw": "15000000",
            "constraint_0_time_window_us": "27983872",
            "constraint_0_max_power_uw": "15000000",
            "constraint_1_name": "short_term",
            "constraint_1_power_limit_uw": "25000000",
            "constraint_1_time_window_us": "2440",
            "uevent": "",
        }
        for filename, text in files.items():
            (path / filename).write_text(text + "\n" if text else "")
        (path / "power").mkdir(exist_ok=True)
        (path / "subsystem").symlink_to(os.path.relpath(root, path))
        (root / zone.id).symlink_to(os.path.relpath(path, root))
    return root


def set_energy(root: str | os.PathLike[str], zone_id: str, energy_uj: int) -> None:
    """Overwrite a zone's energy_uj in place (as the kernel's counter would move)."""
    with open(Path(root) / zone_id / "energy_uj", "r+") as f:
        f.truncate(0)
        f.write(f"{energy_uj}\n")


def add_energy(root: str | os.PathLike[str], zone_id: str, delta_uj: int) -> None:
    """Advance a zone's energy_uj by `delta_uj`, wrapping at its max_energy_range_uj."""
    path = Path(root) / zone_id
    span = int((path / "max_energy_range_uj").read_text())
    value = int((path / "energy_uj").read_text())
    set_energy(root, zone_id, (value + delta_uj) % span)


def laptop() -> list[ZoneSpec]:
    """An Intel laptop: package with core/uncore, psys, and an MMIO duplicate of the package."""
    return [
        ZoneSpec("intel-rapl:0", "package-0", 1_000_000),
        ZoneSpec("intel-rapl:0:0", "core", 400_000),
        ZoneSpec("intel-rapl:0:1", "uncore", 100_000),
        ZoneSpec("intel-rapl:1", "psys", 3_000_000),
        ZoneSpec("intel-rapl-mmio:0", "package-0", 1_000_000),
    ]


def server(sockets: int = 1, *, dram: bool = True, core: bool = False) -> list[ZoneSpec]:
    """An Intel server: one package zone per socket (hex ids), each with core and/or dram."""
    zones = []
    for socket in range(sockets):
        top = f"intel-rapl:{socket:x}"
        zones.append(ZoneSpec(top, f"package-{socket}", 10_000_000 * (socket + 1)))
        children = (["core"] if core else []) + (["dram"] if dram else [])
        for i, name in enumerate(children):
            span = DRAM_RANGE_UJ if name == "dram" else PACKAGE_RANGE_UJ
            zones.append(ZoneSpec(f"{top}:{i:x}", name, 5_000_000 * (socket + 1) + i, span))
    return zones


def multi_die(dies: int = 2) -> list[ZoneSpec]:
    """A package made of several dies, each its own top-level zone (``package-0-die-N``)."""
    zones = []
    for die in range(dies):
        zones.append(ZoneSpec(f"intel-rapl:{die:x}", f"package-0-die-{die}", 2_000_000 * die))
        zones.append(ZoneSpec(f"intel-rapl:{die:x}:0", "dram", 1_000_000 * die, DRAM_RANGE_UJ))
    return zones


def amd(sockets: int = 1) -> list[ZoneSpec]:
    """AMD Zen on Linux >= 5.11: the same intel-rapl zones, package and core only."""
    zones = []
    for socket in range(sockets):
        zones.append(ZoneSpec(f"intel-rapl:{socket:x}", f"package-{socket}", 7_000_000))
        zones.append(ZoneSpec(f"intel-rapl:{socket:x}:0", "core", 3_000_000))
    return zones
