"""Clips: a recorded stretch of a session, kept as a folder of files.

    CLIPS/<id>/trace.parquet   the round's trace (simulator format; feeds datasets and metrics)
    CLIPS/<id>/clip.viser      viser's scene recording (~30 Hz)
    CLIPS/<id>/clip.html       a standalone page that plays the recording offline
    CLIPS/<id>/meta.json       ticks, movement sources, scenario, sizes, and a hash of the
                               recording session's id (the id itself opens the session)

The folder is written under a temporary name and renamed into place, so a clip is either
complete or absent; temporaries a killed process left behind are removed when the store opens.
A clip whose meta.json does not read is skipped (and logged), never fatal.
"""

from __future__ import annotations

import base64
import hashlib
import json
import logging
import re
import secrets
import shutil
from pathlib import Path

import viser

from .errors import SessionError

FILES = ("trace.parquet", "clip.viser", "clip.html", "meta.json")
CLIP_ID = re.compile(r"[A-Za-z0-9_-]{1,32}")  # what save() makes: token_urlsafe(12)
log = logging.getLogger(__name__)


def session_key(session_id: str) -> str:
    """What a clip keeps of its session: enough to list a session's clips, not to open it."""
    return hashlib.sha256(session_id.encode()).hexdigest()[:16]


VISER_CLIENT = Path(viser.__file__).parent / "client" / "build" / "index.html"


class ClipError(SessionError):
    """Unknown clip or file; the message names what exists."""


def standalone_html(recording: bytes, title: str = "MLMove clip") -> str:
    """viser's client page with the recording embedded: opens from disk, needs no server."""
    page = VISER_CLIENT.read_text()
    data = base64.b64encode(recording).decode("ascii")
    script = f'<title>{title}</title><script>window.__VISER_EMBED_DATA__ = "{data}";</script>'
    return page.replace("<head>", "<head>" + script, 1)


class ClipStore:
    def __init__(self, root: Path, max_clips: int = 100):
        self.root = Path(root)
        self.max_clips = max_clips
        self.root.mkdir(parents=True, exist_ok=True)
        for stale in self.root.glob(".*.tmp"):  # a save interrupted by a kill
            shutil.rmtree(stale, ignore_errors=True)

    def check_room(self) -> None:
        if len(self.list()) >= self.max_clips:
            raise ClipError(f"the clip store is full ({self.max_clips} clips); delete some first")

    def save(self, recording: bytes, trace, meta: dict) -> dict:
        self.check_room()
        clip_id = secrets.token_urlsafe(12)
        tmp = self.root / f".{clip_id}.tmp"
        tmp.mkdir()
        try:
            trace.save(tmp / "trace.parquet")
            (tmp / "clip.viser").write_bytes(recording)
            (tmp / "clip.html").write_text(standalone_html(recording, f"clip {clip_id}"))
            meta = {**meta, "id": clip_id, "bytes": sum(f.stat().st_size for f in tmp.iterdir())}
            (tmp / "meta.json").write_text(json.dumps(meta, indent=1))
            tmp.rename(self.root / clip_id)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return meta

    def list(self, session: str | None = None, ids: set[str] | None = None) -> list[dict]:
        """The readable clips, of one session (its id) or with the given ids, or all."""
        metas = []
        for path in sorted(self.root.glob("*/meta.json")):
            try:
                metas.append(json.loads(path.read_text()))
            except (OSError, ValueError) as exc:
                log.warning("skipping clip %s: unreadable meta.json (%s)", path.parent.name, exc)
        if session is not None:
            metas = [m for m in metas if m.get("session") == session_key(session)]
        return [m for m in metas if ids is None or m.get("id") in ids]

    def path(self, clip_id: str, name: str) -> Path:
        if name not in FILES:
            raise ClipError(f"unknown clip file; files are {', '.join(FILES)}")
        folder = self.root / clip_id
        if not CLIP_ID.fullmatch(clip_id) or not (folder / "meta.json").is_file():
            raise ClipError(f"no clip {clip_id[:40]!r}")
        return folder / name

    def meta(self, clip_id: str) -> dict:
        return json.loads(self.path(clip_id, "meta.json").read_text())

    def delete(self, clip_id: str) -> None:
        shutil.rmtree(self.path(clip_id, "meta.json").parent)
