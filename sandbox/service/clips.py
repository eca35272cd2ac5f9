"""Clips: a recorded stretch of a session, kept as a folder of files.

    CLIPS/<id>/trace.parquet   the round's trace (simulator format; feeds datasets and metrics)
    CLIPS/<id>/clip.viser      viser's scene recording (~30 Hz)
    CLIPS/<id>/clip.html       a standalone page that plays the recording offline
    CLIPS/<id>/meta.json       session, ticks, movement sources, scenario, sizes

The folder is written under a temporary name and renamed into place, so a clip is either
complete or absent.
"""

from __future__ import annotations

import base64
import json
import secrets
import shutil
from pathlib import Path

import viser

from .errors import SessionError

FILES = ("trace.parquet", "clip.viser", "clip.html", "meta.json")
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

    def list(self, session: str | None = None) -> list[dict]:
        metas = [json.loads(p.read_text()) for p in sorted(self.root.glob("*/meta.json"))]
        return [m for m in metas if session is None or m.get("session") == session]

    def path(self, clip_id: str, name: str) -> Path:
        if name not in FILES:
            raise ClipError(f"unknown clip file {name!r}; files are {', '.join(FILES)}")
        folder = self.root / clip_id
        if clip_id.startswith(".") or "/" in clip_id or not (folder / "meta.json").is_file():
            raise ClipError(f"no clip {clip_id!r}")
        return folder / name

    def meta(self, clip_id: str) -> dict:
        return json.loads(self.path(clip_id, "meta.json").read_text())

    def delete(self, clip_id: str) -> None:
        shutil.rmtree(self.path(clip_id, "meta.json").parent)
