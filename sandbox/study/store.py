"""A study on disk: its definition (study.json, written once by create) and the participants'
rankings (responses.sqlite, appended to by the page).

study.json keeps the clip id -> configuration key beside the scenarios, but only
`Study.public()` ever leaves the server, and that holds clip ids alone.
"""

from __future__ import annotations

import contextlib
import json
import re
import sqlite3
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from simulator.files import write_json

STUDY_SCHEMA = 1
STUDY_FILE = "study.json"
RESPONSES_FILE = "responses.sqlite"
PARTICIPANT = re.compile(r"[A-Za-z0-9_.-]{1,64}")


class StudyError(ValueError):
    """A study folder, ranking or participant id that cannot be used; the message says why."""


@dataclass(frozen=True)
class Study:
    """scenarios: scenario name -> its clip ids (one per configuration, sorted by id);
    configs: clip id -> configuration (the key; never served); settings: how it was made."""

    scenarios: dict[str, tuple[str, ...]]
    configs: dict[str, str]
    settings: dict

    @classmethod
    def load(cls, folder: Path) -> Study:
        path = Path(folder) / STUDY_FILE
        try:
            doc = json.loads(path.read_text())
            schema = doc.get("schema")
            study = cls(
                scenarios={s["name"]: tuple(s["clips"]) for s in doc["scenarios"]},
                configs=dict(doc["configs"]),
                settings=dict(doc["settings"]),
            )
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise StudyError(
                f"{path} is not a readable study (make one with `study create`): {exc}"
            ) from exc
        if schema != STUDY_SCHEMA:
            raise StudyError(f"{path} has study schema {schema}; this code reads {STUDY_SCHEMA}")
        return study

    def save(self, folder: Path) -> None:
        doc = {
            "schema": STUDY_SCHEMA,
            "settings": self.settings,
            "scenarios": [{"name": n, "clips": list(c)} for n, c in self.scenarios.items()],
            "configs": self.configs,
        }
        write_json(Path(folder) / STUDY_FILE, doc)

    def public(self) -> dict[str, list[str]]:
        """What a participant's browser may know: scenario -> clip ids, no configurations."""
        return {name: list(clips) for name, clips in self.scenarios.items()}

    def check_ranking(self, scenario: str, ranking: list[str]) -> None:
        """A ranking must name every clip of its scenario exactly once."""
        if scenario not in self.scenarios:
            raise StudyError(
                f"unknown scenario {scenario!r}; scenarios: {', '.join(self.scenarios)}"
            )
        clips = self.scenarios[scenario]
        if len(ranking) != len(set(ranking)) or set(ranking) != set(clips):
            raise StudyError(
                f"a ranking of {scenario!r} must list each of its {len(clips)} clips "
                f"({', '.join(clips)}) exactly once; got {ranking}"
            )


def check_participant(participant: str) -> None:
    if not PARTICIPANT.fullmatch(participant):
        raise StudyError(
            f"participant id {participant!r} must be 1-64 letters, digits, '_', '.' or '-'"
        )


class ResponseStore:
    """Rankings in SQLite, one row per (participant, scenario): a resubmission replaces the
    earlier ranking, so nobody counts twice for a scenario. A connection per call keeps it safe
    to use from the web server's worker threads."""

    def __init__(self, path: Path):
        self.path = Path(path)
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")  # readers do not block the page's writes
            db.execute(
                "CREATE TABLE IF NOT EXISTS responses ("
                " participant TEXT NOT NULL, scenario TEXT NOT NULL, ranking TEXT NOT NULL,"
                " submitted REAL NOT NULL, PRIMARY KEY (participant, scenario))"
            )

    @contextlib.contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=10.0)
        try:
            with db:  # commit, or roll back on an error
                yield db
        finally:
            db.close()

    def add(self, participant: str, scenario: str, ranking: list[str]) -> None:
        with self._connect() as db:
            db.execute(
                "INSERT OR REPLACE INTO responses VALUES (?, ?, ?, ?)",
                (participant, scenario, json.dumps(ranking), time.time()),
            )

    def done(self, participant: str) -> list[str]:
        """The scenarios this participant has ranked."""
        with self._connect() as db:
            rows = db.execute(
                "SELECT scenario FROM responses WHERE participant = ?", (participant,)
            )
            return [r[0] for r in rows]

    def all(self) -> list[dict]:
        """Every ranking in submission order (TrueSkill's updates depend on the order)."""
        with self._connect() as db:
            rows = db.execute(
                "SELECT participant, scenario, ranking FROM responses ORDER BY submitted, rowid"
            )
            return [{"participant": p, "scenario": s, "ranking": json.loads(r)} for p, s, r in rows]
