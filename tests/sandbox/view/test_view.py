"""The view's parts without a browser: label layout, the radar pictures, probability-line
colours, the model's movement arrows, and a real SessionScene drawing a frame of MLMove
agents (what a viewer would receive)."""

import numpy as np
import pytest

from model.movement import N_CLASSES, STAND_STILL, encode
from sandbox.agents import AgentSystem
from sandbox.view import labels, radar
from sandbox.view.camera import LOWEST, zoom_about
from sandbox.view.scene import (
    ARROW_FROM,
    DIMMEST,
    ENEMY_COLOURS,
    LINE_GAIN,
    PLAYER_SIZE,
    SCALE,
    SessionScene,
    build_frame,
    enemy_colour,
    fade_level,
    line_colour,
    local_server,
    movement_arrows,
    player_label,
)
from sandbox.view.settings import NO_OVERLAYS, ViewSettings
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator


def overlaps(boxes: np.ndarray) -> list:
    return [
        (i, j)
        for i in range(len(boxes))
        for j in range(i + 1, len(boxes))
        if boxes[i, 0] < boxes[j, 2] and boxes[j, 0] < boxes[i, 2]
        and boxes[i, 1] < boxes[j, 3] and boxes[j, 1] < boxes[i, 3]
    ]  # fmt: skip


def test_labels_never_overlap_even_when_players_stand_on_each_other():
    rng = np.random.default_rng(0)
    taken = np.array([[-1.0, -1.0, 1.0, 1.0]])  # a place name in the middle of them
    anchors = rng.normal(0.0, 0.3, (10, 2))
    anchors[3] = np.nan  # a player who is not in the round
    texts = [f"CT{k} 100 · mlmove" if k == 0 else f"T{k} 100" for k in range(10)]
    centres, boxes = labels.layout(anchors, texts, 0.6, taken)
    assert np.isnan(centres[3]).all() and np.isfinite(np.delete(centres, 3, axis=0)).all()
    assert len(boxes) == 1 + 9 and overlaps(boxes) == []
    assert np.allclose(boxes[0], taken[0])  # what was taken stays where it was
    # a lone label sits just above its anchor
    centre, _ = labels.layout(np.array([[5.0, 5.0]]), ["CT0"], 0.6)
    assert centre[0, 0] == 5.0 and 5.0 < centre[0, 1] < 6.0


def test_radar_pictures_have_the_outlines_and_the_names(dust2):
    picture, names, boxes = radar.radar_layers(dust2)
    assert picture.shape == (radar.SIZE, radar.SIZE, 3) and names.shape == (
        radar.SIZE,
        radar.SIZE,
        4,
    )
    assert overlaps(boxes) == [] and len(boxes) >= 20
    # an area's corner pixel carries the outline colour blended in; the name layer is
    # transparent away from the names and opaque on them
    corner = radar._pixels(dust2, dust2.nav.box_min[:1])[0].astype(int)
    assert picture[corner[1], corner[0]].max() > 0
    alpha = names[..., 3]
    assert (alpha == 0).mean() > 0.8 and (alpha == 255).any()
    centre = radar._pixels(dust2, (boxes[0, :2] + boxes[0, 2:]) / 2).astype(int)
    assert alpha[centre[1], centre[0]] > 0


def test_probability_lines_fade_with_time_unseen_in_the_enemys_colour():
    assert fade_level(0.0) == 0 and fade_level(1e3) > fade_level(5.0) > 0
    fresh, old = enemy_colour(6, fade_level(0.0)), enemy_colour(6, fade_level(1e3))
    assert np.allclose(fresh, ENEMY_COLOURS[1]) and np.allclose(old, fresh * DIMMEST)
    assert not np.allclose(enemy_colour(5, 0), enemy_colour(6, 0))  # T0 and T1 differ
    # sent to viser as linear values, dimmed: the red stays red, dark channels go darker
    sent = line_colour(ENEMY_COLOURS[0]).astype(int)
    assert sent[0] == round(255 * LINE_GAIN) and sent[1] == sent[2] < 10
    assert line_colour((0, 0, 0)).tolist() == [0, 0, 0]


def test_movement_arrows_start_outside_the_figure_and_grow_with_probability():
    dist = np.zeros(N_CLASSES)
    dist[STAND_STILL], dist[encode(0)], dist[encode(4)] = 0.5, 0.3, 0.2  # still, east, north
    segs = np.asarray(movement_arrows(np.zeros(3), dist))
    assert segs.shape == (2, 2, 3)  # standing still has no arrow
    east, north = segs
    assert east[0, 0] == pytest.approx(ARROW_FROM) and east[0, 0] > PLAYER_SIZE[0] / 2
    assert np.allclose(north[1, :2] - north[0, :2], [0.0, north[1, 1] - north[0, 1]], atol=1e-9)
    assert np.linalg.norm(east[1] - east[0]) > np.linalg.norm(north[1] - north[0])
    assert east[0, 2] > PLAYER_SIZE[2]  # above the figure, seen from the top


def test_player_labels_say_more_for_the_selected_player(dust2):
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(offense=2, defense=1), seed=1)
    sources = {"CT0": "mlmove", "CT1": "rulemove", "T0": "mlmove"}
    assert player_label(obs, 0, sources, "CT0") == "CT0 100 · mlmove"
    assert player_label(obs, 1, sources, "CT0") == "CT1 100"


def test_a_scene_draws_the_model_arrows_of_a_selected_mlmove_player(dust2):
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(offense=2, defense=2, bombsite="A"), seed=4)
    agents = AgentSystem(dust2, default_source="mlmove", seed=4)
    agents.reset(obs)
    for _ in range(40):
        sim.step(agents.act(sim.observe()))
    for _ in range(1280):  # up to 10 s more, until it means to move (not while it waits)
        dist = agents.acted_distribution("CT0")
        if dist is not None and movement_arrows(sim.peek().position[0], dist):
            break
        sim.step(agents.act(sim.observe()))
    obs = sim.peek()
    sources = {n: "mlmove" for n, ok in zip(obs.names, obs.present, strict=True) if ok}
    server = local_server()
    try:
        scene = SessionScene(server, dust2, on_drop=lambda *_: None)
        frame = build_frame(obs, agents, sources, [], ViewSettings(selected="CT0"))
        assert frame.movement["CT0"] is not None
        scene.update(frame)
        assert scene.movement.visible and scene.movement.points.shape[1:] == (2, 3)
        start = scene.movement.points[:, 0, :2] / SCALE
        assert np.all(np.linalg.norm(start - obs.position[0, :2], axis=1) > PLAYER_SIZE[0] / 2)
        assert scene.possible.visible  # the CTs' idea of where the Ts are
        assert not scene.kills.visible  # no kill yet this round
        scene.update(build_frame(obs, agents, sources, [obs.position[5]], NO_OVERLAYS))
        assert not scene.movement.visible and not scene.possible.visible
        assert scene.kills.visible
        scene.update(build_frame(obs, agents, sources, [], ViewSettings(place_labels=False)))
        assert not scene.kills.visible and not scene.place_names.visible  # a new round's frame
        hidden = ViewSettings(hidden_enemies=frozenset({"T0", "T1"}))
        scene.update(build_frame(obs, agents, sources, [], hidden))
        assert not scene.possible.visible
    finally:
        server.stop()


def test_zooming_keeps_the_point_under_the_pointer():
    fov, aspect = np.radians(20.0), 1.5
    position, look_at = np.array([10.0, 19.99, 160.0]), np.array([10.0, 20.0, 0.0])

    def under(pos, look, x, y):
        half = (pos[2] - look[2]) * np.tan(fov / 2)
        return look[:2] + [x * half * aspect, y * half]

    for x, y, factor in ((0.0, 0.0, 0.5), (0.8, -0.6, 0.5), (-1.0, 1.0, 1.7)):
        pos, look = zoom_about(position, look_at, fov, aspect, x, y, factor)
        assert pos[2] - look[2] == pytest.approx(160.0 * factor)
        assert np.allclose(under(pos, look, x, y), under(position, look_at, x, y))
        assert pos[1] - look[1] == pytest.approx(-0.01)  # still straight down, north up
    pos, _ = zoom_about(position, look_at, fov, aspect, 0.0, 0.0, 1e-3)
    assert pos[2] == pytest.approx(LOWEST)  # no closer than this
