"""A study on disk: its definition (study.json, written once by create) and what participants
did (responses.sqlite: invitations, consent, rankings, clip views).

study.json keeps the clip id -> configuration key beside the scenarios, but only
`Study.public()` ever leaves the server, and that holds clip ids alone. A participant is an
invitation token (unguessable, from `study invite`); the exports and the analysis name
participants by their number instead, so a token never leaves the researcher's machine twice.
"""

from __future__ import annotations

import contextlib
import json
import re
import secrets
import sqlite3
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from simulator.files import write_json

STUDY_SCHEMA = 2
STUDY_FILE = "study.json"
RESPONSES_FILE = "responses.sqlite"
ATTENTION = "attention-check"  # the configuration of a study's broken clips
TOKEN = re.compile(r"[A-Za-z0-9_-]{16,64}")


class StudyError(ValueError):
    """A study folder, ranking or participant that cannot be used; the message says why."""


class NotInvited(StudyError):
    """A token that no invitation gave out."""


class AlreadyAnswered(StudyError):
    """A second answer to what a participant already answered (answers are final)."""


@dataclass(frozen=True)
class Study:
    """scenarios: scenario name -> its clip ids (one per configuration, plus the broken clip
    of an attention check, sorted by id); configs: clip id -> configuration (the key; never
    served); windows: scenario -> the length every clip of it shows (s); attention: scenario
    -> its broken clip; texts: what the page says (consent, instructions, experience
    question); settings: how it was made (the reproducibility record)."""

    scenarios: dict[str, tuple[str, ...]]
    configs: dict[str, str]
    settings: dict
    windows: dict[str, float] = field(default_factory=dict)
    attention: dict[str, str] = field(default_factory=dict)
    texts: dict[str, str | list[str] | None] = field(default_factory=dict)

    @classmethod
    def load(cls, folder: Path) -> Study:
        path = Path(folder) / STUDY_FILE
        try:
            doc = json.loads(path.read_text())
            schema = doc.get("schema")
        except (OSError, ValueError, AttributeError) as exc:
            raise StudyError(
                f"{path} is not a readable study (make one with `study create`): {exc}"
            ) from exc
        if schema != STUDY_SCHEMA:
            raise StudyError(
                f"{path} has study schema {schema}; this code reads {STUDY_SCHEMA} "
                "(make the study again with `study create`)"
            )
        try:
            scenarios = doc["scenarios"]
            return cls(
                scenarios={s["name"]: tuple(s["clips"]) for s in scenarios},
                configs=dict(doc["configs"]),
                settings=dict(doc["settings"]),
                windows={s["name"]: float(s["window_seconds"]) for s in scenarios},
                attention={
                    s["name"]: s["attention_clip"] for s in scenarios if s["attention_clip"]
                },
                texts=dict(doc["texts"]),
            )
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise StudyError(
                f"{path} is not a readable study (make one with `study create`): {exc}"
            ) from exc

    def save(self, folder: Path, extra: dict | None = None) -> None:
        """study.json; `extra` adds per-scenario records (contents, provenance)."""
        extra = extra or {}
        scenarios = [
            {
                "name": n,
                "clips": list(c),
                "window_seconds": self.windows[n],
                "attention_clip": self.attention.get(n),
                **extra.get(n, {}),
            }
            for n, c in self.scenarios.items()
        ]
        doc = {
            "schema": STUDY_SCHEMA,
            "settings": self.settings,
            "texts": self.texts,
            "scenarios": scenarios,
            "configs": self.configs,
        }
        write_json(Path(folder) / STUDY_FILE, doc)

    def public(self) -> dict[str, list[str]]:
        """What a participant's browser may know: scenario -> clip ids, no configurations."""
        return {name: list(clips) for name, clips in self.scenarios.items()}

    def check_ranking(self, scenario: str, ranking: list[str], what: str = "a ranking") -> None:
        """A ranking (or an on-screen order) must name every clip of its scenario once."""
        if scenario not in self.scenarios:
            raise StudyError(
                f"unknown scenario {scenario!r}; scenarios: {', '.join(self.scenarios)}"
            )
        clips = self.scenarios[scenario]
        if len(ranking) != len(set(ranking)) or set(ranking) != set(clips):
            raise StudyError(
                f"{what} of {scenario!r} must list each of its {len(clips)} clips "
                f"({', '.join(clips)}) exactly once; got {ranking}"
            )


def check_token(token: str) -> None:
    if not isinstance(token, str) or not TOKEN.fullmatch(token):
        raise NotInvited(
            "this page needs the invitation link you were given (its token is missing or malformed)"
        )


def load_responses(study_dir: Path) -> tuple[Study, list[dict]]:
    """A study and every response stored so far (what results and export read); StudyError
    while there are none."""
    study = Study.load(study_dir)
    path = Path(study_dir) / RESPONSES_FILE
    if not path.is_file():
        raise StudyError(f"no responses in {study_dir} yet ({RESPONSES_FILE} is missing)")
    return study, ResponseStore(path).all()


class ResponseStore:
    """Invitations, consent, rankings and clip views in SQLite. Rankings are final: one per
    participant and scenario, a second is refused (AlreadyAnswered). A connection per call
    keeps it safe to use from the web server's worker threads."""

    SCHEMA = (
        "CREATE TABLE IF NOT EXISTS participants ("
        " token TEXT PRIMARY KEY, number INTEGER UNIQUE NOT NULL, invited REAL NOT NULL,"
        " consented REAL, declined REAL, experience TEXT, completed REAL, completion_code TEXT)",
        "CREATE TABLE IF NOT EXISTS responses ("
        " token TEXT NOT NULL, scenario TEXT NOT NULL, ranking TEXT NOT NULL,"
        " shown TEXT NOT NULL, watch TEXT NOT NULL, submitted REAL NOT NULL,"
        " PRIMARY KEY (token, scenario))",
        "CREATE TABLE IF NOT EXISTS views ("
        " token TEXT NOT NULL, clip TEXT NOT NULL, first REAL NOT NULL, PRIMARY KEY (token, clip))",
    )

    def __init__(self, path: Path):
        self.path = Path(path)
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")  # readers do not block the page's writes
            for statement in self.SCHEMA:
                db.execute(statement)

    @contextlib.contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path, timeout=10.0)
        try:
            with db:  # commit, or roll back on an error
                yield db
        finally:
            db.close()

    # --- participants -----------------------------------------------------------------------
    def invite(self, count: int) -> list[str]:
        """`count` new invitation tokens (128 random bits each)."""
        tokens = [secrets.token_urlsafe(16) for _ in range(count)]
        with self._connect() as db:
            first = db.execute("SELECT COALESCE(MAX(number), 0) FROM participants").fetchone()[0]
            db.executemany(
                "INSERT INTO participants (token, number, invited) VALUES (?, ?, ?)",
                [(t, first + 1 + i, time.time()) for i, t in enumerate(tokens)],
            )
        return tokens

    def participant(self, token: str) -> dict:
        """The invitation's record; NotInvited for a token no invitation gave out."""
        check_token(token)
        with self._connect() as db:
            db.row_factory = sqlite3.Row
            row = db.execute("SELECT * FROM participants WHERE token = ?", (token,)).fetchone()
        if row is None:
            raise NotInvited("unknown invitation token: use the link you were given")
        return dict(row)

    def consent(self, token: str, agree: bool, experience: str | None) -> None:
        """Record the answer on the consent page (final: a second one is refused)."""
        who = self.participant(token)
        if who["consented"] or who["declined"]:
            raise AlreadyAnswered("the consent page was already answered")
        column = "consented" if agree else "declined"
        with self._connect() as db:
            db.execute(
                f"UPDATE participants SET {column} = ?, experience = ? WHERE token = ?",
                (time.time(), experience, token),
            )

    def complete(self, token: str) -> str:
        """Mark the participant done; their completion code (made once)."""
        who = self.participant(token)
        if who["completion_code"]:
            return who["completion_code"]
        code = secrets.token_hex(4).upper()
        with self._connect() as db:
            db.execute(
                "UPDATE participants SET completed = ?, completion_code = ? WHERE token = ?",
                (time.time(), code, token),
            )
        return code

    def participants(self) -> list[dict]:
        with self._connect() as db:
            db.row_factory = sqlite3.Row
            return [dict(r) for r in db.execute("SELECT * FROM participants ORDER BY number")]

    # --- views and rankings -----------------------------------------------------------------
    def viewed(self, token: str, clip: str) -> None:
        """The first time this participant loaded this clip (later loads keep it)."""
        with self._connect() as db:
            db.execute("INSERT OR IGNORE INTO views VALUES (?, ?, ?)", (token, clip, time.time()))

    def first_views(self, token: str) -> dict[str, float]:
        with self._connect() as db:
            rows = db.execute("SELECT clip, first FROM views WHERE token = ?", (token,))
            return dict(rows.fetchall())

    def add(
        self, token: str, scenario: str, ranking: list[str], shown: list[str], watch: dict
    ) -> None:
        try:
            with self._connect() as db:
                db.execute(
                    "INSERT INTO responses VALUES (?, ?, ?, ?, ?, ?)",
                    (token, scenario, json.dumps(ranking), json.dumps(shown), json.dumps(watch),
                     time.time()),
                )  # fmt: skip
        except sqlite3.IntegrityError as exc:
            raise AlreadyAnswered(
                f"scenario {scenario!r} is already ranked; answers cannot be changed"
            ) from exc

    def done(self, token: str) -> list[str]:
        """The scenarios this participant has ranked."""
        with self._connect() as db:
            rows = db.execute("SELECT scenario FROM responses WHERE token = ?", (token,))
            return [r[0] for r in rows]

    def all(self) -> list[dict]:
        """Every ranking in submission order, participants named by number."""
        with self._connect() as db:
            rows = db.execute(
                "SELECT p.number, r.scenario, r.ranking, r.shown, r.watch, r.submitted,"
                " p.experience FROM responses r JOIN participants p USING (token)"
                " ORDER BY r.submitted, r.rowid"
            )
            return [
                {"participant": n, "scenario": s, "ranking": json.loads(r),
                 "shown": json.loads(sh), "watch": json.loads(w), "submitted": t,
                 "experience": e}
                for n, s, r, sh, w, t, e in rows
            ]  # fmt: skip
