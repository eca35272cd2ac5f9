"""Where the view's text labels go so that none covers another. Labels are sized in scene
units (they zoom with the map), so a layout found once holds at every zoom: each label is a
box of its text's estimated width, tried above its anchor, then below, right, left, and
then stacked further up until it touches no box placed before it."""

from __future__ import annotations

import math

import numpy as np

CHAR_WIDTH = 0.62  # of the text height: a generous average for the viewer's sans-serif
PAD = 0.25  # of the text height, around each box


def box_size(text: str, height: float) -> np.ndarray:
    return np.array([(len(text) * CHAR_WIDTH + 2 * PAD) * height, (1 + 2 * PAD) * height])


def layout(
    anchors: np.ndarray, texts: list[str], height: float, taken: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (k, 2) of the labels' boxes, in anchors' order (earlier ones win a spot), and
    every box taken as (m, 4) [x0, y0, x1, y1], the given taken boxes first. A label whose
    anchor is NaN (a player not shown) keeps a NaN centre and takes no room.

    Plain floats, not arrays: the view lays out ten labels 30 times a second among a few
    dozen boxes, sizes at which numpy's per-call overhead was most of the time."""
    boxes = [] if taken is None else [tuple(b) for b in np.asarray(taken, float).tolist()]
    centres = np.full((len(texts), 2), np.nan)
    points = np.asarray(anchors, float).tolist()
    for k, (anchor, text) in enumerate(zip(points, texts, strict=True)):
        if not all(map(math.isfinite, anchor)):
            continue
        w, h = box_size(text, height).tolist()
        for x, y in _candidates(anchor, w, h, height):
            box = (x - w / 2, y - h / 2, x + w / 2, y + h / 2)
            if not _hits(box, boxes):
                break
        centres[k] = x, y
        boxes.append(box)
    return centres, np.array(boxes, dtype=float).reshape(-1, 4)


def _candidates(anchor: list[float], w: float, h: float, height: float):
    x, y = anchor
    gap = height * 0.6  # off the figure the label belongs to
    yield x, y + (gap + h / 2)
    yield x, y - (gap + h / 2)
    yield x + (gap + w / 2), y
    yield x - (gap + w / 2), y
    step = 0
    while True:  # the boxes placed so far are finite, so a free row above exists
        step += 1
        yield x, y + (gap + h / 2 + step * h)


def _hits(box: tuple, boxes: list[tuple]) -> bool:
    x0, y0, x1, y1 = box
    return any(b0 < x1 and x0 < b2 and b1 < y1 and y0 < b3 for b0, b1, b2, b3 in boxes)
