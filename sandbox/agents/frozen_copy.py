"""Frozen copies of the agent system, to go back to (a session's rewind).

A copy is the system pickled, with the objects nothing the agents do changes (the map, the
models, the map's walking edges) kept by reference instead of copied. Taking one runs on the
game loop every half second: pickling ten MLMove agents takes ~2 ms where copy.deepcopy took
~6 ms, and the coordinators' edge tables were 290 of the 394 KB copied."""

from __future__ import annotations

import io
import pickle


class _Pickler(pickle.Pickler):
    def __init__(self, file, shared: dict[int, object]):
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.shared = shared

    def persistent_id(self, obj):
        return id(obj) if id(obj) in self.shared else None


class _Unpickler(pickle.Unpickler):
    def __init__(self, file, shared: dict[int, object]):
        super().__init__(file)
        self.shared = shared

    def persistent_load(self, pid):
        return self.shared[pid]


class FrozenCopy:
    """obj as it is now; thaw() makes a new live copy each time, sharing `shared`."""

    def __init__(self, obj, shared: list):
        self._shared = {id(o): o for o in shared}  # holds them, so their ids stay theirs
        buf = io.BytesIO()
        _Pickler(buf, self._shared).dump(obj)
        self._blob = buf.getvalue()

    def thaw(self):
        return _Unpickler(io.BytesIO(self._blob), self._shared).load()
