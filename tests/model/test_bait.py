"""The push rule and the stalled-leader bait rule (model.bait) on hand-placed CTs."""

import numpy as np

from model.bait import BAIT_SPACING, MIN_LEAD, STALLED_BELOW, baiting, decisions, pushing

BOMB = np.array([0.0, 2000.0, 0.0])


def _pair(lead: float, leader_closed: float, bait_from_bomb: float = 1500.0, apart_x=0.0):
    """Two CTs (slots 0 and 1) on a line to the bomb, the bait `lead` behind the leader,
    and eight empty slots."""
    pos = np.zeros((10, 3))
    pos[0] = BOMB - [apart_x, bait_from_bomb - lead, 0.0]  # leader
    pos[1] = BOMB - [0.0, bait_from_bomb, 0.0]  # bait
    alive = np.zeros(10, bool)
    alive[:2] = True
    closed = np.array([leader_closed, 20.0] + [0.0] * 8)
    return pos, closed, alive


def _baits(pos, closed, alive, is_t=None) -> np.ndarray:
    return baiting(pos, BOMB, closed, alive, np.zeros(10, bool) if is_t is None else is_t)


def test_the_ct_behind_a_stalled_leader_stands_and_the_leader_does_not():
    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0)
    assert _baits(pos, closed, alive)[:2].tolist() == [False, True]


def test_behind_a_leader_that_closes_the_bait_follows_unless_too_close():
    pos, closed, alive = _pair(lead=250.0, leader_closed=STALLED_BELOW + 10)
    assert not _baits(pos, closed, alive)[1]
    pos, closed, alive = _pair(lead=MIN_LEAD - 20, leader_closed=STALLED_BELOW + 10)
    assert _baits(pos, closed, alive)[1]


def test_no_bait_far_behind_far_apart_near_the_bomb_or_behind_a_dead_leader():
    pos, closed, alive = _pair(lead=BAIT_SPACING + 20, leader_closed=0.0)
    assert not _baits(pos, closed, alive).any()
    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0, apart_x=1200.0)
    assert not _baits(pos, closed, alive).any()
    pos, closed, alive = _pair(lead=100.0, leader_closed=0.0, bait_from_bomb=280.0)
    assert not _baits(pos, closed, alive).any()  # go and defuse
    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0)
    alive[0] = False
    assert not _baits(pos, closed, alive).any()


def test_the_rule_decides_for_the_cts_with_a_teammate_ahead_and_lets_the_rest_walk():
    """decisions splits the CTs with a teammate ahead into those that stand and those that
    follow; the leader, one far apart and one by the bomb are in neither."""
    pos, closed, alive = _pair(lead=250.0, leader_closed=STALLED_BELOW + 10)
    stands, follows = decisions(pos, BOMB, closed, alive, np.zeros(10, bool))
    assert stands[:2].tolist() == [False, False] and follows[:2].tolist() == [False, True]
    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0)
    stands, follows = decisions(pos, BOMB, closed, alive, np.zeros(10, bool))
    assert stands[:2].tolist() == [False, True] and not follows.any()
    for far in (dict(apart_x=1200.0), dict(bait_from_bomb=280.0, lead=100.0)):
        pos, closed, alive = _pair(**{"lead": 250.0, "leader_closed": 20.0, **far})
        assert not np.any(decisions(pos, BOMB, closed, alive, np.zeros(10, bool)))


def test_ts_neither_bait_nor_lead_and_batches_broadcast():
    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0)
    is_t = np.zeros(10, bool)
    is_t[0] = True  # the leader is a T: no teammate ahead
    assert not _baits(pos, closed, alive, is_t).any()
    batch = baiting(
        np.stack([pos, pos]),
        np.stack([BOMB, BOMB]),
        np.stack([closed, closed + 50]),
        np.stack([alive, alive]),
        np.zeros((2, 10), bool),
    )
    assert batch[:, 1].tolist() == [True, False]


def test_the_lead_input_is_the_nearest_teammate_ahead_and_what_it_closed():
    """features.lead_inputs reads the rule's two quantities back from the model's tokens."""
    from model import features as F

    pos, closed, alive = _pair(lead=250.0, leader_closed=0.0)
    pos[2] = BOMB - [0.0, 1500.0 - 120.0, 0.0]  # a second teammate ahead, nearer the bait
    alive[2] = True
    pos[5], pos[6] = pos[1] + [30.0, 0, 0], pos[0] + [30.0, 0, 0]  # two Ts beside them
    alive[5:7] = True
    is_t = np.zeros(10, bool)
    is_t[5:] = True
    raw = np.zeros((2, 10, F.N_RAW), np.float32)
    raw[..., :3], raw[..., 3], raw[..., 4], raw[..., -3:] = pos, alive, is_t, BOMB
    raw[0, 2, 1] -= 40.0  # 125 ms before, CT2 was 40 units further from the bomb
    now, before = F.expand(raw[1]), F.expand(raw[0])
    lead = F.lead_inputs(now, before)
    assert np.allclose(lead[1], [120.0 / BAIT_SPACING, 40.0 / F.MOTION_SCALE], atol=1e-3)
    assert np.allclose(lead[2], [130.0 / BAIT_SPACING, 0.0], atol=1e-3)  # CT0 leads CT2
    assert np.allclose(lead[0], [2.0, 0.0])  # nobody ahead of the front CT
    assert np.allclose(lead[5, 0], 250.0 / BAIT_SPACING, atol=1e-3)  # Ts lead Ts
    assert lead.shape == (10, F.LEAD_WIDTH)


def test_the_ct_with_a_teammate_close_behind_pushes_the_one_behind_does_not():
    pos, _, alive = _pair(lead=500.0, leader_closed=0.0)
    is_t = np.zeros(10, bool)
    assert pushing(pos, BOMB, alive, is_t, 600.0)[:2].tolist() == [True, False]
    assert not pushing(pos, BOMB, alive, is_t, 400.0).any()  # the teammate is farther behind
    pos, _, alive = _pair(lead=500.0, leader_closed=0.0, apart_x=1200.0)
    assert not pushing(pos, BOMB, alive, is_t, 600.0).any()  # too far apart to be followed
    pos, _, alive = _pair(lead=500.0, leader_closed=0.0)
    alive[1] = False
    assert not pushing(pos, BOMB, alive, is_t, 600.0).any()  # nobody alive behind
    pos, _, alive = _pair(lead=500.0, leader_closed=0.0)
    is_t[:2] = True
    assert not pushing(pos, BOMB, alive, is_t, 600.0).any()  # Ts do not push


def test_the_loader_marks_the_pushers_from_stored_columns():
    """The training mask (--push-weight) reads position, alive, team and bomb columns."""
    from model.data.store import _rule_masks

    pos, _, alive = _pair(lead=500.0, leader_closed=0.0)
    raw = np.zeros((1, 10, 19))
    raw[0, :, :3], raw[0, :, 3], raw[0, :, -3:] = pos, alive, BOMB
    itself = np.zeros(1, int)  # no sample 125 ms before
    assert _rule_masks(raw, itself)[2][0, :2].tolist() == [True, False]
    raw[0, :2, 4] = 1.0  # Ts
    assert not _rule_masks(raw, itself)[2].any()
