"""Where the view's text labels go so that none covers another. Labels are sized in scene
units (they zoom with the map), so a layout found once holds at every zoom: each label is a
box of its text's estimated width, tried above its anchor, then below, right, left, and
then stacked further up until it touches no box placed before it."""

from __future__ import annotations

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
    anchor is NaN (a player not shown) keeps a NaN centre and takes no room."""
    boxes = [row for row in (np.empty((0, 4)) if taken is None else taken)]
    centres = np.full((len(texts), 2), np.nan)
    for k, (anchor, text) in enumerate(zip(anchors, texts, strict=True)):
        if not np.isfinite(anchor).all():
            continue
        size = box_size(text, height)
        for centre in _candidates(np.asarray(anchor, float), size, height):
            box = np.concatenate([centre - size / 2, centre + size / 2])
            if not _hits(box, boxes):
                break
        centres[k] = centre
        boxes.append(box)
    return centres, np.array(boxes).reshape(-1, 4)


def _candidates(anchor: np.ndarray, size: np.ndarray, height: float):
    gap = height * 0.6  # off the figure the label belongs to
    yield anchor + [0.0, gap + size[1] / 2]
    yield anchor - [0.0, gap + size[1] / 2]
    yield anchor + [gap + size[0] / 2, 0.0]
    yield anchor - [gap + size[0] / 2, 0.0]
    step = 0
    while True:  # the boxes placed so far are finite, so a free row above exists
        step += 1
        yield anchor + [0.0, gap + size[1] / 2 + step * size[1]]


def _hits(box: np.ndarray, boxes: list[np.ndarray]) -> bool:
    if not boxes:
        return False
    b = np.asarray(boxes)
    return bool(
        ((b[:, 0] < box[2]) & (box[0] < b[:, 2]) & (b[:, 1] < box[3]) & (box[1] < b[:, 3])).any()
    )
