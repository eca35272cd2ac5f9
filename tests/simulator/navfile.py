"""A reader for Source's binary .nav file (layout in SPEC.md §2), used to check our asset."""

from __future__ import annotations

import struct
from dataclasses import dataclass


@dataclass
class NavArea:
    id: int
    nw: tuple[float, float, float]
    se: tuple[float, float, float]
    neighbours: list[int]
    place: str


class _Reader:
    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def read(self, fmt: str):
        values = self.many(fmt)
        return values if len(values) > 1 else values[0]

    def many(self, fmt: str) -> tuple:
        values = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += struct.calcsize("<" + fmt)
        return values

    def skip(self, n: int) -> None:
        self.pos += n


def read_nav(data: bytes) -> tuple[list[str], list[NavArea]]:
    r = _Reader(data)
    magic, version, _sub, _bsp, _analyzed = r.read("IIIIB")
    assert magic == 0xFEEDFACE and version == 16, (hex(magic), version)
    places = []
    for _ in range(r.read("H")):
        name = r.data[r.pos + 2 : r.pos + 2 + r.read("H")]
        r.skip(len(name))
        places.append(name.rstrip(b"\0").decode())
    r.read("B")  # has unnamed areas
    areas = [_read_area(r, places) for _ in range(r.read("I"))]
    assert r.read("I") == 0, "ladder count after the last area"
    assert r.pos == len(data), (r.pos, len(data))
    return places, areas


def _read_area(r: _Reader, places: list[str]) -> NavArea:
    area_id, _flags = r.read("II")
    nw, se = r.read("fff"), r.read("fff")
    r.read("ff")  # north-east and south-west z
    neighbours = []
    for _ in range(4):
        neighbours += r.many(f"{r.read('I')}I")
    r.skip(17 * r.read("B"))  # hiding spots
    for _ in range(r.read("I")):  # encounter paths
        r.skip(10)
        r.skip(5 * r.read("B"))
    place = r.read("H")
    for _ in range(2):
        r.skip(4 * r.read("I"))  # ladders
    r.skip(8 + 16)  # earliest occupy times, light intensity
    r.skip(5 * r.read("I"))  # visible areas
    r.skip(4)  # inherit visibility from
    r.skip(14 * r.read("B"))  # CS:GO-specific
    return NavArea(area_id, nw, se, neighbours, places[place - 1] if place else "")
