"""Clips: recording a session, and the stored clips' files."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import FileResponse

from .. import schemas as S
from ..clips import ClipError
from ..deps import Clips, SessionOf
from ..responses import ClipMeta, SessionState

router = APIRouter(tags=["clips"])


@router.post("/api/sessions/{session_id}/recording", status_code=201)
def start_recording(s: SessionOf, body: S.StartRecording) -> SessionState:
    s.start_recording(body.max_seconds)
    return s.state()


@router.delete("/api/sessions/{session_id}/recording")
def stop_recording(s: SessionOf) -> ClipMeta:
    return s.stop_recording()


@router.get("/api/sessions/{session_id}/clips")
def list_clips(s: SessionOf, clips: Clips) -> list[ClipMeta]:
    return clips.list(s.id)


@router.get("/api/clips")
def clips_by_id(
    clips: Clips, ids: str = Query("", max_length=4096, description="comma-separated clip ids")
) -> list[ClipMeta]:
    """The stored clips among the ids you hold (they outlive sessions and restarts)."""
    return clips.list(ids={i for i in ids.split(",") if i})


@router.get("/api/clips/{clip_id}/{file}")
def download_clip(clip_id: str, file: str, clips: Clips) -> FileResponse:
    try:
        disposition = "inline" if file.endswith((".html", ".json")) else "attachment"
        return FileResponse(
            clips.path(clip_id, file), filename=file, content_disposition_type=disposition
        )
    except ClipError as exc:
        raise HTTPException(404, str(exc)) from exc


@router.delete("/api/clips/{clip_id}", status_code=204)
def delete_clip(clip_id: str, clips: Clips) -> None:
    try:
        clips.delete(clip_id)
    except ClipError as exc:
        raise HTTPException(404, str(exc)) from exc
