"""Floor planes: the inferred rise axis of sloped areas against the nav file's other corners."""

import struct

import numpy as np

from simulator.map._floors import FLAT
from tests.simulator import navfile


def _other_corners(data: bytes) -> np.ndarray:
    """(n, 2): the nav file's north-east and south-west floor heights, which awpy lacks."""
    corners = []
    original = navfile._read_area

    def spy(r, places):
        start = r.pos
        area = original(r, places)
        corners.append(struct.unpack_from("<ff", r.data, start + 8 + 24))
        return area

    navfile._read_area = spy
    try:
        navfile.read_nav(data)
    finally:
        navfile._read_area = original
    return np.array(corners)


def test_inferred_planes_beat_diagonal_interpolation(dust2, csknow):
    truth = _other_corners((csknow / "de_dust2.nav").read_bytes())
    plane = dust2.floor_plane
    ours = np.column_stack([plane[:, 0] + plane[:, 1], plane[:, 0] + plane[:, 2]])  # NE, SW
    nw, se = dust2.nav.corner_z.T
    diagonal = np.column_stack([(nw + se) / 2, (nw + se) / 2])
    sloped = np.abs(se - nw) >= FLAT
    ours_err = np.abs(ours - truth)[sloped].mean()
    diagonal_err = np.abs(diagonal - truth)[sloped].mean()
    assert ours_err < 3.0 and ours_err < 0.5 * diagonal_err, (ours_err, diagonal_err)
    # areas with equal NW and SE heights are taken as flat; the few that slope across the
    # other diagonal cannot be told from two corners
    assert np.abs(ours - truth)[~sloped].mean() < 1.0
