"""RAPL energy counters through the Linux powercap sysfs tree (Intel, and AMD on Linux >= 5.11).

Layout (the reader takes the root as a parameter, default ``/sys/class/powercap``)::

    intel-rapl:0        name=package-0 (or package-0-die-1, or psys)   energy_uj  max_energy_range_uj
    intel-rapl:0:0      name=core      (a part of the package)
    intel-rapl:0:1      name=uncore    (a part of the package)
    intel-rapl:0:2      name=dram      (listed under the package, but measured outside it)
    intel-rapl-mmio:0   name=package-0 (the same package through MMIO: a duplicate)

Zone ids are hexadecimal (``intel-rapl:a`` is the eleventh). The total adds the package zones
and their ``dram`` zones only: never a parent with its ``core``/``uncore`` children, never the
packages with ``psys`` (which contains them), never an MMIO duplicate of an MSR zone.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from energy.errors import CounterError, CounterWrapError, EnergyError
from energy.meter import Meter, Sample

DEFAULT_ROOT = "/sys/class/powercap"
#: No RAPL zone is believed to draw more; used to tell whether a window may span >1 wrap.
MAX_PLAUSIBLE_WATTS = 500.0
#: RAPL updates its counters about every millisecond: 100 ms windows resolve them to ~1 %.
RAPL_RESOLUTION_WINDOW_S = 0.1

Opener = Callable[[str, int], int]
"""Like the ``opener`` of `open`: ``opener(path, flags) -> file descriptor`` (default `os.open`)."""

_ZONE_ID = re.compile(r"(intel-rapl(?:-mmio)?):([0-9a-f]+(?::[0-9a-f]+)*)")
_CONTROL_TYPES = ("intel-rapl", "intel-rapl-mmio")

GRANT_READ_ACCESS = (
    "run as root, or grant read access: until reboot "
    "`sudo chmod a+r {root}/intel-rapl:*/energy_uj`; persistently with a udev rule in "
    "/etc/udev/rules.d/99-powercap.rules: "
    'ACTION=="add", SUBSYSTEM=="powercap", RUN+="/bin/chmod a+r /sys%p/energy_uj" '
    "(or chgrp a trusted group and chmod g+r: the counters are a side channel)"
)


@dataclass(frozen=True)
class Zone:
    """One powercap zone with an energy counter."""

    id: str  # "intel-rapl:0:1"
    control: str  # "intel-rapl" (MSR) or "intel-rapl-mmio"
    index: tuple[int, ...]  # the hex id parts: intel-rapl:a:1 -> (10, 1)
    name: str  # "package-0", "core", "dram", "psys", ...
    energy_path: str
    max_range_uj: int

    @property
    def parent_id(self) -> str | None:
        return self.id.rsplit(":", 1)[0] if len(self.index) > 1 else None


@dataclass(frozen=True)
class Topology:
    """The zones a powercap meter reads and how their readings combine."""

    zones: tuple[Zone, ...]
    keys: tuple[str, ...]  # the `Sample.domains` key of each zone
    total: tuple[int, ...]  # indexes of the zones whose sum is the total
    ignored: tuple[str, ...]  # "intel-rapl-mmio:0 duplicates package-0", ...

    @property
    def label(self) -> str:
        return "+".join(dict.fromkeys(self.keys[i] for i in self.total))


class ZoneError(EnergyError):
    """A zone file is missing, unreadable or malformed (the message names it)."""


def _read_text(path: str, opener: Opener) -> str:
    fd = opener(path, os.O_RDONLY)
    try:
        return os.read(fd, 4096).decode("ascii", "replace")
    finally:
        os.close(fd)


def _read_uj(path: str, opener: Opener) -> int:
    text = _read_text(path, opener)
    try:
        value = int(text)
    except ValueError:
        raise ZoneError(f"{path} holds {text.strip()[:40]!r}, not a whole number of µJ") from None
    if value < 0:
        raise ZoneError(f"{path} holds {value}, a negative energy count")
    return value


def _find_zone_dirs(directory: Path, found: dict[str, Path]) -> None:
    """Collect zone directories by id, from the flat class layout or the nested device tree."""
    try:
        entries = sorted(os.listdir(directory))
    except OSError:
        return
    for entry in entries:
        if _ZONE_ID.fullmatch(entry):
            if entry not in found:
                found[entry] = directory / entry
                _find_zone_dirs(directory / entry, found)
        elif entry in _CONTROL_TYPES:
            _find_zone_dirs(directory / entry, found)


def _load_zone(zone_id: str, path: Path, opener: Opener, root: str) -> Zone | None:
    """The zone, or None if it has no energy counter; `ZoneError` if it cannot be used."""
    match = _ZONE_ID.fullmatch(zone_id)
    assert match is not None
    energy_path = str(path / "energy_uj")
    try:
        name = _read_text(str(path / "name"), opener).strip()
        _read_uj(energy_path, opener)
        max_range = _read_uj(str(path / "max_energy_range_uj"), opener)
    except FileNotFoundError as exc:
        if exc.filename == energy_path:
            return None
        raise ZoneError(f"{zone_id}: {exc.filename} is missing") from None
    except PermissionError as exc:
        raise ZoneError(
            f"{exc.filename or energy_path} is readable only by root (Linux 5.10+ restricts "
            "RAPL counters, the fix for CVE-2020-8694); " + GRANT_READ_ACCESS.format(root=root)
        ) from None
    except OSError as exc:
        raise ZoneError(f"{zone_id}: cannot read {exc.filename}: {exc.strerror}") from None
    if max_range <= 0:
        raise ZoneError(f"{path / 'max_energy_range_uj'} is {max_range}; wrap-around needs > 0")
    index = tuple(int(part, 16) for part in match.group(2).split(":"))
    return Zone(zone_id, match.group(1), index, name, energy_path, max_range)


def discover(root: str | os.PathLike[str] = DEFAULT_ROOT, opener: Opener = os.open) -> Topology:
    """Read the zone tree under `root`; `ZoneError` says why it cannot be measured."""
    root = str(root)
    if not os.path.isdir(root):
        raise ZoneError(
            f"{root} does not exist: no Linux powercap (not Linux, or a VM/container that "
            "hides RAPL; on bare metal try `sudo modprobe intel_rapl_msr`)"
        )
    dirs: dict[str, Path] = {}
    _find_zone_dirs(Path(root), dirs)
    if not dirs:
        raise ZoneError(
            f"{root} has no intel-rapl zones (load intel_rapl_msr; AMD needs Linux >= 5.11)"
        )
    zones = [z for zid, p in dirs.items() if (z := _load_zone(zid, p, opener, root)) is not None]
    zones.sort(key=lambda z: (_CONTROL_TYPES.index(z.control), len(z.index), z.index))
    return _combine(zones, root)


def _combine(zones: list[Zone], root: str) -> Topology:
    """Drop MMIO duplicates, key the domains and choose the zones that add up to the total."""
    msr_top = {z.name for z in zones if z.control == "intel-rapl" and z.parent_id is None}
    ignored: list[str] = []
    dropped: set[str] = set()
    kept: list[Zone] = []
    for z in zones:
        duplicate = z.control == "intel-rapl-mmio" and z.parent_id is None and z.name in msr_top
        if duplicate or z.parent_id in dropped:
            dropped.add(z.id)
            ignored.append(f"{z.id} duplicates {z.name} of intel-rapl")
        else:
            kept.append(z)
    packages = {z.id for z in kept if z.parent_id is None and z.name.startswith("package")}
    total = [
        i
        for i, z in enumerate(kept)
        if z.id in packages or (z.name == "dram" and z.parent_id in packages)
    ]
    if not packages:
        total = [i for i, z in enumerate(kept) if z.parent_id is None and z.name == "psys"]
    if not total:
        names = ", ".join(f"{z.id}={z.name}" for z in kept) or "none with an energy counter"
        raise ZoneError(f"{root}: no package or psys zone to measure (found {names})")
    if packages:
        ignored += [f"{z.id} (psys) contains the packages: reported apart, not added"
                    for z in kept if z.name == "psys" and z.parent_id is None]
    keys = tuple(z.name for z in kept)
    return Topology(tuple(kept), keys, tuple(total), tuple(ignored))


class PowercapMeter(Meter):
    """Measured energy from RAPL counters in ``/sys/class/powercap`` (or `root`)."""

    name = "powercap"
    resolution_window_s = RAPL_RESOLUTION_WINDOW_S

    def __init__(
        self,
        root: str | os.PathLike[str] = DEFAULT_ROOT,
        *,
        opener: Opener = os.open,
        max_plausible_watts: float = MAX_PLAUSIBLE_WATTS,
    ) -> None:
        if not max_plausible_watts > 0:
            raise EnergyError(f"max_plausible_watts must be > 0, got {max_plausible_watts!r}")
        self.root = str(root)
        self._opener = opener
        self._max_watts = float(max_plausible_watts)
        self._topology: Topology | None = None
        # filled by _load() from the topology, kept flat for the per-window reads
        self._paths: list[str] = []
        self._ranges: list[int] = []
        self._wrap_s: list[float] = []
        self._source = ""

    @property
    def topology(self) -> Topology:
        """The zones read (discovered on first use); `ZoneError` if there are none usable."""
        return self._load()

    def _load(self) -> Topology:
        if self._topology is None:
            topo = discover(self.root, self._opener)
            self._topology = topo
            self._paths = [z.energy_path for z in topo.zones]
            self._ranges = [z.max_range_uj for z in topo.zones]
            self._wrap_s = [z.max_range_uj / 1e6 / self._max_watts for z in topo.zones]
            self._source = f"measured: RAPL powercap {topo.label}"
        return self._topology

    def describe(self) -> str:
        topo = self.topology
        domains = ", ".join(dict.fromkeys(topo.keys))
        text = f"RAPL counters under {self.root}: {domains}; joules = {topo.label}"
        return "; ".join([text, *topo.ignored])

    def _repr_detail(self) -> str:
        return f"{self.root!r}, measured RAPL"

    def _unavailable_reason(self) -> str | None:
        try:
            self._load()
        except ZoneError as exc:
            return str(exc)
        return None

    def _begin(self) -> list[int]:
        return self._read_counters()

    def _read_counters(self) -> list[int]:
        opener = self._opener
        try:
            return [int(_read_text(path, opener)) for path in self._paths]
        except (OSError, ValueError) as exc:
            raise CounterError(f"reading RAPL counters under {self.root} failed: {exc}") from None

    def _end(self, sample: Sample, start: list[int]) -> None:
        end = self._read_counters()
        topo = self.topology
        seconds = sample.seconds
        joules = [0.0] * len(start)
        domains: dict[str, float] = {}
        for i, (a, b, span) in enumerate(zip(start, end, self._ranges, strict=True)):
            if seconds >= self._wrap_s[i]:
                raise CounterWrapError(
                    f"{topo.zones[i].id} ({topo.keys[i]}): the {seconds:.3f} s window may span "
                    f"more than one wrap of its energy counter (max_energy_range_uj = {span} µJ "
                    f"wraps every {self._wrap_s[i]:.3f} s or more at {self._max_watts:g} W); "
                    "the reading is ambiguous, so measure shorter windows"
                )
            delta = b - a if b >= a else b + span - a  # one wrap: the window is short enough
            joules[i] = delta / 1e6
            key = topo.keys[i]
            domains[key] = domains.get(key, 0.0) + joules[i]
        sample.joules = sum(joules[i] for i in topo.total)
        sample.domains = domains
        sample.source = self._source
        sample.estimated = False
