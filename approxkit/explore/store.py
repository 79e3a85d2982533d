"""The SQLite study store: studies, versions, per-case outcomes and measurements, verdicts.

Each evaluation (one version on one split) is written in one transaction when it completes,
so an interrupted study keeps everything it finished and a rerun resumes from there. A file
that is not SQLite, or SQLite without this store's marker, raises `StoreError`.
"""

from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from approxkit.explore.errors import StoreError
from approxkit.explore.records import (
    CaseOutcome,
    Evaluation,
    MeterInfo,
    TimingSample,
    VerdictRecord,
)

FORMAT = "approxkit-results"
SCHEMA_VERSION = 1
DEFAULT_PATH = Path(".approxkit") / "results.sqlite"

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE studies (
    id INTEGER PRIMARY KEY, key TEXT NOT NULL UNIQUE, workload TEXT NOT NULL,
    strategy TEXT NOT NULL, settings TEXT NOT NULL, space TEXT NOT NULL, machine TEXT NOT NULL,
    meter TEXT NOT NULL, seed INTEGER NOT NULL, created TEXT NOT NULL, finished TEXT);
CREATE TABLE versions (
    id INTEGER PRIMARY KEY, study_id INTEGER NOT NULL REFERENCES studies(id),
    config TEXT NOT NULL, ordinal INTEGER NOT NULL, UNIQUE (study_id, config));
CREATE TABLE verdicts (
    version_id INTEGER NOT NULL REFERENCES versions(id), constraint_index INTEGER NOT NULL,
    name TEXT NOT NULL, accepted INTEGER NOT NULL, evidence TEXT NOT NULL,
    PRIMARY KEY (version_id, constraint_index));
CREATE TABLE evaluations (
    id INTEGER PRIMARY KEY, version_id INTEGER NOT NULL REFERENCES versions(id),
    split TEXT NOT NULL, meter TEXT NOT NULL, source TEXT NOT NULL, estimated INTEGER,
    created TEXT NOT NULL, UNIQUE (version_id, split));
CREATE TABLE outcomes (
    evaluation_id INTEGER NOT NULL REFERENCES evaluations(id), case_index INTEGER NOT NULL,
    error REAL, degraded INTEGER NOT NULL, failed INTEGER NOT NULL, fallbacks INTEGER NOT NULL,
    message TEXT NOT NULL, PRIMARY KEY (evaluation_id, case_index));
CREATE TABLE measurements (
    evaluation_id INTEGER NOT NULL REFERENCES evaluations(id), case_index INTEGER NOT NULL,
    repeat INTEGER NOT NULL, role TEXT NOT NULL CHECK (role IN ('exact', 'approx')),
    seconds REAL NOT NULL, cpu_seconds REAL, joules REAL, calls INTEGER NOT NULL,
    PRIMARY KEY (evaluation_id, case_index, repeat, role));
"""


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclass(frozen=True)
class StudyRow:
    """A stored study's header, as written when it started."""

    id: int
    key: str
    workload: str
    strategy: str
    settings: dict[str, Any]
    space: dict[str, Any]
    machine: dict[str, Any]
    meter: dict[str, Any]
    seed: int
    created: str
    finished: str | None


class Store:
    """One results file. ``Store(path, create=False)`` refuses to make a new file and opens an
    existing one read-only (``report`` never writes the file it was asked to read)."""

    def __init__(self, path: str | Path = DEFAULT_PATH, *, create: bool = True) -> None:
        self.path = Path(path)
        self._read_only = not create
        if not self.path.exists():
            if not create:
                raise StoreError(f"results store {str(self.path)!r} does not exist")
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"results store {str(self.path)!r} cannot be created: "
                                 f"{exc.strerror}; pass another --db PATH") from None
        elif self.path.is_dir():
            raise StoreError(f"results store {str(self.path)!r} is a directory, not a file")
        try:
            self._db = (sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro", uri=True)
                        if self._read_only else sqlite3.connect(self.path))
            self._check_or_init()
        except sqlite3.DatabaseError as exc:
            raise StoreError(
                f"{str(self.path)!r} is not a usable approxkit results store ({exc}); "
                "move it away or pass another --db PATH"
            ) from None

    def _check_or_init(self) -> None:
        db = self._db
        db.execute("PRAGMA foreign_keys = ON")
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not tables:
            if self._read_only:
                raise StoreError(f"results store {str(self.path)!r} holds no study yet")
            with db:
                db.executescript(_SCHEMA)
                db.executemany(
                    "INSERT INTO meta (key, value) VALUES (?, ?)",
                    [("format", FORMAT), ("schema_version", str(SCHEMA_VERSION))],
                )
            return
        meta = dict(db.execute("SELECT key, value FROM meta")) if "meta" in tables else {}
        if meta.get("format") != FORMAT:
            raise StoreError(
                f"{str(self.path)!r} is an SQLite file but not an approxkit results store "
                f"(tables: {', '.join(sorted(tables))}); pass another --db PATH"
            )
        if meta.get("schema_version") != str(SCHEMA_VERSION):
            raise StoreError(
                f"results store {str(self.path)!r} has schema version {meta.get('schema_version')!r}; "
                f"this approxkit reads version {SCHEMA_VERSION}"
            )
        problem = db.execute("PRAGMA quick_check").fetchone()[0]
        if problem != "ok":  # one line: SQLite's report without its "*** in database main ***"
            found = "; ".join(line for line in problem.splitlines() if not line.startswith("***"))
            raise StoreError(f"results store {str(self.path)!r} is corrupt: {found}")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- studies ---------------------------------------------------------------------------

    def open_study(self, key: str, header: dict[str, Any]) -> int:
        """The id of the study ``key``, created from ``header`` when it is new."""
        row = self._db.execute("SELECT id FROM studies WHERE key = ?", (key,)).fetchone()
        if row is not None:
            return int(row[0])
        with self._db:
            cur = self._db.execute(
                "INSERT INTO studies (key, workload, strategy, settings, space, machine, meter, "
                "seed, created) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, header["workload"], header["strategy"], _dump(header["settings"]),
                 _dump(header["space"]), _dump(header["machine"]), _dump(header["meter"]),
                 int(header["seed"]), now()),
            )
        return int(cur.lastrowid or 0)

    def finish_study(self, study_id: int) -> None:
        with self._db:
            self._db.execute("UPDATE studies SET finished = ? WHERE id = ?", (now(), study_id))

    def studies(self) -> list[StudyRow]:
        rows = self._db.execute(
            "SELECT id, key, workload, strategy, settings, space, machine, meter, seed, created, "
            "finished FROM studies ORDER BY id"
        ).fetchall()
        return [
            StudyRow(r[0], r[1], r[2], r[3], json.loads(r[4]), json.loads(r[5]), json.loads(r[6]),
                     json.loads(r[7]), r[8], r[9], r[10])
            for r in rows
        ]

    def study(self, study_id: int | None = None) -> StudyRow:
        """The study ``study_id`` (default: the most recent one)."""
        rows = self.studies()
        if not rows:
            raise StoreError(f"results store {str(self.path)!r} holds no study yet")
        if study_id is None:
            return rows[-1]
        for row in rows:
            if row.id == study_id:
                return row
        raise StoreError(
            f"results store {str(self.path)!r} has no study {study_id}; "
            f"allowed: {', '.join(str(r.id) for r in rows)}"
        )

    # --- versions and evaluations ----------------------------------------------------------

    def save(
        self, study_id: int, config_key: str, evaluation: Evaluation,
        verdicts: tuple[VerdictRecord, ...] | None,
    ) -> None:
        """Store one evaluation (and the version's verdicts when given) atomically."""
        db = self._db
        with db:
            row = db.execute(
                "SELECT id FROM versions WHERE study_id = ? AND config = ?", (study_id, config_key)
            ).fetchone()
            if row is None:
                ordinal = db.execute(
                    "SELECT COUNT(*) FROM versions WHERE study_id = ?", (study_id,)
                ).fetchone()[0]
                cur = db.execute(
                    "INSERT INTO versions (study_id, config, ordinal) VALUES (?, ?, ?)",
                    (study_id, config_key, ordinal),
                )
                version_id = int(cur.lastrowid or 0)
            else:
                version_id = int(row[0])
            if verdicts is not None:
                db.executemany(
                    "INSERT OR REPLACE INTO verdicts VALUES (?, ?, ?, ?, ?)",
                    [(version_id, i, v.name, int(v.accepted), _dump(v.evidence))
                     for i, v in enumerate(verdicts)],
                )
            m = evaluation.meter
            cur = db.execute(
                "INSERT INTO evaluations (version_id, split, meter, source, estimated, created) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                (version_id, evaluation.split, m.name, m.source,
                 None if m.estimated is None else int(m.estimated), now()),
            )
            eid = cur.lastrowid
            db.executemany(
                "INSERT INTO outcomes VALUES (?, ?, ?, ?, ?, ?, ?)",
                [(eid, o.index, o.error, int(o.degraded), int(o.failed), o.fallbacks, o.message)
                 for o in evaluation.outcomes],
            )
            db.executemany(
                "INSERT INTO measurements VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [(eid, s.case, s.repeat, s.role, s.seconds, s.cpu_seconds, s.joules, s.calls)
                 for s in evaluation.samples],
            )

    def versions(self, study_id: int) -> list[tuple[str, tuple[VerdictRecord, ...], dict[str, Evaluation]]]:
        """Every stored version of a study in the order first measured:
        (config key, verdicts, split -> evaluation)."""
        db = self._db
        out = []
        for vid, config in db.execute(
            "SELECT id, config FROM versions WHERE study_id = ? ORDER BY ordinal", (study_id,)
        ).fetchall():
            verdicts = tuple(
                VerdictRecord(name, bool(accepted), json.loads(evidence))
                for name, accepted, evidence in db.execute(
                    "SELECT name, accepted, evidence FROM verdicts WHERE version_id = ? "
                    "ORDER BY constraint_index", (vid,))
            )
            evaluations = {}
            for eid, split, meter, source, estimated in db.execute(
                "SELECT id, split, meter, source, estimated FROM evaluations WHERE version_id = ?",
                (vid,),
            ).fetchall():
                outcomes = tuple(
                    CaseOutcome(i, e, bool(d), bool(f), fb, msg)
                    for i, e, d, f, fb, msg in db.execute(
                        "SELECT case_index, error, degraded, failed, fallbacks, message "
                        "FROM outcomes WHERE evaluation_id = ? ORDER BY case_index", (eid,))
                )
                samples = tuple(
                    TimingSample(*r) for r in db.execute(
                        "SELECT case_index, repeat, role, seconds, cpu_seconds, joules, calls "
                        "FROM measurements WHERE evaluation_id = ? ORDER BY repeat, case_index, role",
                        (eid,))
                )
                info = MeterInfo(meter, source, None if estimated is None else bool(estimated))
                evaluations[split] = Evaluation(split, outcomes, samples, info)
            out.append((config, verdicts, evaluations))
        return out


def _dump(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=str)
