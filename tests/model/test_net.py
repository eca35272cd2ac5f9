"""Properties of the movement model (SPEC §5)."""

import pytest
import torch

from model.config import ModelConfig
from model.features import N_FEATURES
from model.movement import N_CLASSES
from model.net import MovementModel, masked_cross_entropy

torch.manual_seed(0)


def small(**kw):
    return MovementModel(ModelConfig(layers=2, width=64, feed_forward=128, **kw)).eval()


def batch(b=3):
    tokens = torch.randn(b, 10, N_FEATURES)
    alive = torch.ones(b, 10, dtype=torch.bool)
    alive[:, 4] = False
    alive[:, 8:] = False
    return tokens, alive


def test_outputs_are_distributions_per_player_and_horizon():
    model = small()
    tokens, alive = batch()
    probs = torch.softmax(model(tokens, alive), dim=-1)
    assert probs.shape == (3, 10, 3, N_CLASSES)
    assert torch.allclose(probs.sum(-1), torch.ones(3, 10, 3), atol=1e-5)
    cooler = torch.softmax(model(tokens, alive, temperature=0.5), dim=-1)
    assert (cooler.max(-1).values >= probs.max(-1).values - 1e-6).all()  # sharper


def test_permuting_players_within_a_team_permutes_the_outputs():
    model = small()
    tokens, alive = batch()
    perm = torch.tensor([2, 0, 1, 3, 4, 6, 5, 7, 8, 9])  # swap CT0-2 and T0/T1
    with torch.no_grad():
        out = model(tokens, alive)
        swapped = model(tokens[:, perm], alive[:, perm])
    assert torch.allclose(swapped, out[:, perm], atol=1e-5)


def test_dead_players_do_not_change_living_players_outputs():
    model = small()
    tokens, alive = batch()
    changed = tokens.clone()
    changed[:, [4, 8, 9]] = torch.randn(3, 3, N_FEATURES) * 10
    with torch.no_grad():
        a, b = model(tokens, alive), model(changed, alive)
    assert torch.allclose(a[alive], b[alive], atol=1e-5)


def test_no_attention_ablation_isolates_players():
    model = small(no_attention=True)
    tokens, alive = batch()
    changed = tokens.clone()
    changed[:, 1] += 5.0
    with torch.no_grad():
        a, b = model(tokens, alive), model(changed, alive)
    keep = [0, 2, 3, 5, 6, 7]
    assert torch.allclose(a[:, keep], b[:, keep], atol=1e-5)
    assert not torch.allclose(a[:, 1], b[:, 1])


def test_history_doubles_the_input_and_sizes_follow_the_config():
    model = small(history=True)
    tokens, alive = batch()
    assert model(torch.cat([tokens, tokens], -1), alive).shape == (3, 10, 3, N_CLASSES)
    default = MovementModel()
    params = sum(p.numel() for p in default.parameters())
    assert 5.0e6 < params < 5.8e6  # the dissertation's 5.4 M
    with pytest.raises(ValueError, match="divisible by heads"):
        ModelConfig(width=100, heads=3)


def test_masked_loss_ignores_missing_labels():
    logits = torch.zeros(2, 10, 3, N_CLASSES)
    labels = torch.full((2, 10, 3), -1)
    labels[0, 0] = torch.tensor([1, 2, 3])
    loss = masked_cross_entropy(logits, labels)
    assert loss.item() == pytest.approx(torch.log(torch.tensor(float(N_CLASSES))).item(), rel=1e-5)


def test_weighted_loss_counts_each_sample_by_its_weight():
    logits = torch.randn(3, 10, 3, N_CLASSES)
    labels = torch.randint(0, N_CLASSES, (3, 10, 3))
    labels[2, 4:] = -1  # a sample with fewer labelled players
    per_sample = [masked_cross_entropy(logits[i : i + 1], labels[i : i + 1]) for i in range(3)]
    counts = (labels >= 0).flatten(1).sum(1).float()
    weights = torch.tensor([1.0, 3.0, 2.0])
    weighted = sum(w * c * s for w, c, s in zip(weights, counts, per_sample, strict=True))
    want = weighted / (weights @ counts)
    assert masked_cross_entropy(logits, labels, weights).item() == pytest.approx(want.item())
    plain = masked_cross_entropy(logits, labels, torch.ones(3))
    assert plain.item() == pytest.approx(masked_cross_entropy(logits, labels).item(), rel=1e-6)


def test_the_route_prior_favours_the_routes_direction_for_its_own_side_and_phase():
    from model.movement import N_DIRECTIONS, encode
    from model.net import RoutePrior

    prior = RoutePrior()
    assert torch.all(prior.linear.weight == 0)  # it starts out adding nothing
    # outputs: (horizon, class); inputs: (group T / CT while a T lives / CT after, direction)
    weight = prior.linear.weight.detach().view(3, N_CLASSES, len(prior.groups), N_DIRECTIONS)
    for d in range(N_DIRECTIONS):
        weight[:, encode(d), 2, d] = 5.0  # after the last T: each direction votes for its run
    angle = torch.tensor(2 * torch.pi * 3 / N_DIRECTIONS + 0.05)  # near direction 3, off centre
    route = torch.stack([torch.cos(angle), torch.sin(angle)]).expand(1, 10, 2)
    is_t = torch.arange(10)[None] >= 5  # players 5-9 are Ts
    alive = torch.ones(1, 10, dtype=torch.bool)
    with torch.no_grad():
        assert torch.all(prior(route, is_t, alive) == 0)  # a T lives: not the CTs' endgame
        alive[0, 5:] = False
        bonus = prior(route, is_t, alive).view(10, 3, N_CLASSES)
        assert torch.all(prior(torch.zeros(1, 10, 2), is_t, alive) == 0)  # no route, no bonus
    ct = bonus[0, 0]
    assert ct.argmax() == encode(3) and ct[encode(3)] > ct[encode(4)] > 0
    assert ct[encode(2)] == 0 and ct[encode(5)] == 0  # tuned: nothing past the neighbour bin
    assert torch.all(bonus[5:] == 0)  # the Ts' group has no weights here


def test_the_defusing_split_gives_the_ct_endgame_two_bonuses():
    """With ct_defusing, a CT after the last T takes the ct_defusing group's bonus while a
    living CT defuses and the ct_endgame group's otherwise; a dead defuser counts for
    nothing."""
    from model.config import PRIOR_GROUPS
    from model.movement import N_DIRECTIONS, STAND_STILL, encode
    from model.net import RoutePrior

    prior = RoutePrior(PRIOR_GROUPS)
    weight = prior.linear.weight.detach().view(3, N_CLASSES, len(PRIOR_GROUPS), N_DIRECTIONS)
    weight[:, encode(3), PRIOR_GROUPS.index("ct_endgame"), 3] = 5.0  # no one defuses: run
    weight[:, STAND_STILL, PRIOR_GROUPS.index("ct_defusing"), 3] = 2.0  # beside one: stand
    angle = torch.tensor(2 * torch.pi * 3 / N_DIRECTIONS)
    route = torch.stack([torch.cos(angle), torch.sin(angle)]).expand(1, 10, 2)
    is_t = torch.arange(10)[None] >= 5
    alive = torch.arange(10)[None] < 5  # every T dead
    defusing = torch.zeros(1, 10, dtype=torch.bool)
    with torch.no_grad():
        alone = prior(route, is_t, alive, defusing).view(10, 3, N_CLASSES)
        defusing[0, 1] = True
        beside = prior(route, is_t, alive, defusing).view(10, 3, N_CLASSES)
        alive[0, 1] = False
        dead = prior(route, is_t, alive, defusing).view(10, 3, N_CLASSES)
    assert alone[0, 0, encode(3)] == pytest.approx(5.0) and alone[0, 0, STAND_STILL] == 0
    assert beside[0, 0, STAND_STILL] == pytest.approx(2.0) and beside[0, 0, encode(3)] == 0
    assert torch.equal(dead[0], alone[0])
