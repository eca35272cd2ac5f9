"""`study export`: the raw responses as CSV, one row per participant × scenario × clip, so any
statistics package can redo the analysis. Participants appear by number, never by token."""

from __future__ import annotations

import csv
import datetime
import io
from pathlib import Path

from simulator.files import atomic_write

from .store import Study, load_responses

COLUMNS = (
    "participant", "experience", "scenario", "clip", "configuration", "rank", "screen_position",
    "watch_seconds", "watched_to_end", "submitted_utc",
)  # fmt: skip


def rows(study: Study, responses: list[dict]) -> list[dict]:
    out = []
    for r in responses:
        when = datetime.datetime.fromtimestamp(r["submitted"], datetime.UTC)
        for rank, clip in enumerate(r["ranking"], start=1):
            watch = r["watch"].get(clip, {})
            out.append({
                "participant": r["participant"],
                "experience": r["experience"] or "",
                "scenario": r["scenario"],
                "clip": clip,
                "configuration": study.configs[clip],
                "rank": rank,
                "screen_position": r["shown"].index(clip) + 1,
                "watch_seconds": round(float(watch.get("seconds", 0.0)), 2),
                "watched_to_end": bool(watch.get("ended", False)),
                "submitted_utc": when.isoformat(timespec="seconds"),
            })  # fmt: skip
    return out


def export_responses(study_dir: Path, out: Path) -> int:
    """Write the CSV; the number of rows."""
    table = rows(*load_responses(study_dir))
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=COLUMNS)
    writer.writeheader()
    writer.writerows(table)
    atomic_write(Path(out), lambda f: f.write(text.getvalue().encode()))
    return len(table)
