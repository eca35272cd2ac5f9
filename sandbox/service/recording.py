"""Recording a clip: viser's scene recording, frame by frame as the view is drawn, and on stop
the round's trace, stored together in the clip store."""

from __future__ import annotations

from dataclasses import dataclass

from simulator.constants import TICK_RATE

from .clips import ClipStore
from .errors import SessionError


@dataclass
class Recording:
    serializer: object
    started_tick: int
    started_wall: float
    last_frame: float
    max_seconds: float


class Recorder:
    """At most one clip at a time; the caller holds the session's lock."""

    def __init__(self, clips: ClipStore | None):
        self.clips = clips
        self.current: Recording | None = None

    @property
    def active(self) -> bool:
        return self.current is not None

    def start(self, new_serializer, tick: int, now: float, max_seconds: float) -> None:
        if self.current is not None:
            raise SessionError("already recording; stop the current clip first")
        if self.clips is None:
            raise SessionError("this session has no clip store")
        self.clips.check_room()
        self.current = Recording(new_serializer(), tick, now, now, max_seconds)

    def frame(self, now: float) -> bool:
        """Mark a drawn frame (now: when it was gathered, which for the first frame may be
        just before the recording started); whether the clip has reached its length limit."""
        rec = self.current
        rec.serializer.insert_sleep(max(now - rec.last_frame, 0.0))
        rec.last_frame = max(now, rec.last_frame)
        return now - rec.started_wall > rec.max_seconds

    def stop(self, tick: int, trace, meta: dict) -> dict:
        """Store the clip with trace() and meta (what the session adds); its metadata."""
        rec = self.current
        if rec is None:
            raise SessionError("not recording")
        self.current = None
        meta = {
            **meta,
            "start_tick": rec.started_tick,
            "end_tick": tick,
            "seconds": (tick - rec.started_tick) / TICK_RATE,
        }
        return self.clips.save(rec.serializer.serialize(), trace(), meta)
