"""The x-ray view of one session in viser: the radar image with the nav mesh's outlines,
players as a batched, draggable, clickable mesh of team-coloured figures that point where
they face, labels laid out so none covers another, the bomb, kill markers and the agents'
internal state as overlays. What is drawn (selected player, whose knowledge, which enemies,
place labels, a following camera) comes with each frame as ViewSettings; the session's
status and the legend live on the page, not in the viewer.

Scene units are world units × SCALE (about metres), z up, camera straight down, north up.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import viser

from model.movement import decode
from simulator.api import Observation
from simulator.constants import MAX_PLAYERS_PER_TEAM, SLOT_NAMES, TICK_RATE
from simulator.map import Map

from . import labels
from .camera import zoom_about
from .radar import radar_bounds, radar_layers
from .settings import ViewSettings
from .shapes import (
    FIGURE_FACES,
    FIGURE_VERTICES,
    box_diagonals,
    cross,
    ray_segments,
    yaw_quaternions,
)

SCALE = 0.01
# a narrow, high camera: close to the radar's straight-down projection, so figures at
# different floor heights stay over their spot of the picture
CAMERA_FOV = np.radians(20.0)
CAMERA_HEIGHT = 160.0  # scene units above z = 0: the whole map in view
VISIBLE_HEIGHT = 2.0 * CAMERA_HEIGHT * np.tan(CAMERA_FOV / 2) / SCALE  # world units, first view
AMBIENT = 1.0  # the ambient light's intensity (three.js units)
PLAYER_SIZE = np.array([110.0, 110.0, 72.0])  # wider than the 32-unit hull, to be seen from above
TEAM_COLOURS = {"CT": (70, 130, 255), "T": (240, 150, 40)}
DEAD = (110, 110, 110)
# one saturated colour per enemy slot of a team (none is a team's colour or a colour of the
# selected player's overlays)
ENEMY_COLOURS = ((255, 50, 50), (150, 255, 0), (0, 225, 235), (255, 60, 230), (150, 100, 255))
SELECTED = (255, 255, 255)  # the selected player's danger box
ARROWS = (110, 255, 170)  # its likeliest moves (model players)
AIM = (255, 230, 0)
KILL = (190, 190, 190)
BOMB = (255, 30, 30)
FADE_AFTER = 20.0  # s unseen after which an enemy's lines are drawn at their dimmest
DIMMEST = 0.3  # of the full colour
FADE_STEPS = 8  # fading in steps, so most frames send no new lines
LINE_GAIN = 0.55  # of a line's linear colour: keeps bright hues out of the tone mapper's washing
LABEL_HEIGHT = 0.6  # scene units: player labels (they zoom with the map)
HIDDEN = np.array([0.0, 0.0, -1e4])  # where absent players' instances wait


def local_server() -> viser.ViserServer:
    """A viser server on a free loopback port, without its address banner."""
    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(host="127.0.0.1", port=0, verbose=False)


@dataclass
class Frame:
    """What one scene update shows (gathered by the session thread, drawn by update)."""

    obs: Observation
    view: ViewSettings
    # team -> enemy slot -> its possible areas, and when the team last saw it (s)
    possible: dict[str, dict[int, np.ndarray]] = field(default_factory=dict)
    seen_at: dict[str, dict[int, float]] = field(default_factory=dict)
    danger: dict[str, int] = field(default_factory=dict)  # player -> danger area (-1 none)
    aim: dict[str, tuple | None] = field(default_factory=dict)  # player -> aim point or None
    movement: dict[str, np.ndarray | None] = field(default_factory=dict)  # player -> (N_CLASSES,)
    sources: dict[str, str] = field(default_factory=dict)  # player -> movement source
    kills: list[np.ndarray] = field(default_factory=list)  # world positions of kills


class SessionScene:
    """Builds the static map once, then update(frame) redraws what moves."""

    def __init__(
        self,
        server: viser.ViserServer,
        world: Map,
        on_drop: Callable[[str, np.ndarray], None],
        on_select: Callable[[str], None] = lambda _name: None,
    ):
        self.server, self.world = server, world
        self.on_drop, self.on_select = on_drop, on_select
        server.scene.set_up_direction("+z")
        server.gui.configure_theme(dark_mode=True, show_share_button=False)
        server.gui.main_panel.minimize()  # nothing in it: the page holds the controls
        # no environment map and no shadows: software WebGL spent 15-25 s preparing the map
        # before the first lit frame, and shadows cost every frame; an even ambient light
        # stands in for the map's, so colours stay as bright as they were
        server.scene.configure_environment_map(None)
        server.scene.configure_default_lights(cast_shadow=False)
        server.scene.add_light_ambient("/lights/ambient", intensity=AMBIENT)
        centre = view_centre(world) * SCALE
        server.initial_camera.fov = CAMERA_FOV
        server.initial_camera.position = (centre[0], centre[1] - 0.01, CAMERA_HEIGHT)
        server.initial_camera.look_at = (centre[0], centre[1], 0.0)
        server.initial_camera.up = (0.0, 1.0, 0.0)
        self._add_radar()
        self._add_players()
        # what the viewer shows now, so a frame only touches what changed: viser's own
        # unchanged-value checks cost more than the drawing when run on every handle
        self._label_at = np.tile(HIDDEN, (len(SLOT_NAMES), 1))
        self._possible_shown: tuple = ()

    # --- static ---------------------------------------------------------------------------
    def _add_radar(self) -> None:
        """The radar image players know, with the nav mesh's outlines and the place names
        drawn in (radar.py), at the height of the lowest floor."""
        picture, names, boxes = radar_layers(self.world)
        self.place_boxes = boxes * SCALE
        x0, y0, x1, y1 = radar_bounds(self.world)
        side = x1 - x0
        centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, self.world.centres[:, 2].min() - 20.0])
        common = dict(render_width=side * SCALE, render_height=side * SCALE)
        # viser shows an image's first row at -y; the pictures' first row is north (+y)
        self.server.scene.add_image(
            "/map/radar", np.flipud(picture), format="jpeg", jpeg_quality=85,
            position=centre * SCALE, cast_shadow=False, receive_shadow=False, **common,
        )  # fmt: skip
        self.names_z = (centre[2] + 2.0) * SCALE  # player labels too: seen alike from above
        self.place_names = self.server.scene.add_image(
            "/map/places", np.flipud(names), format="png",
            position=(*centre[:2] * SCALE, self.names_z), cast_shadow=False,
            receive_shadow=False, **common,
        )  # fmt: skip

    def _add_players(self) -> None:
        n = len(SLOT_NAMES)
        self.players = self.server.scene.add_batched_meshes_simple(
            "/players/bodies",
            FIGURE_VERTICES,
            FIGURE_FACES,
            batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
            batched_positions=np.tile(HIDDEN, (n, 1)),
            batched_scales=np.tile(PLAYER_SIZE * SCALE, (n, 1)),
            batched_colors=np.tile(DEAD, (n, 1)),
            lod="off",
            material="toon3",  # flat bands of the team colour: lit from above, not washed out
        )
        self.players.on_drag(self._dragged)
        self.players.on_click(self._clicked)
        self.rays = ColouredSegments(self.server.scene, "/players/rays", thickness=0.05)
        self.labels = [
            self.server.scene.add_label(
                f"/players/labels/{name}",
                name,
                position=HIDDEN,
                font_size_mode="scene",
                font_scene_height=LABEL_HEIGHT,
                anchor="center-center",
            )
            for name in SLOT_NAMES
        ]
        self.bomb = self.server.scene.add_box(
            "/bomb", color=BOMB, dimensions=(0.3, 0.3, 0.15), position=HIDDEN
        )
        empty = np.zeros((1, 2, 3))
        self.kills = self.server.scene.add_line_segments(
            "/kills", empty, KILL, thickness=0.12, visible=False
        )
        self.possible = ColouredSegments(self.server.scene, "/overlay/possible", thickness=0.07)
        self.danger = self.server.scene.add_line_segments(
            "/overlay/danger", empty, SELECTED, thickness=0.1, visible=False
        )
        self.aim = self.server.scene.add_line_segments(
            "/overlay/aim", empty, AIM, thickness=0.05, visible=False
        )
        self.movement = self.server.scene.add_arrows(
            "/overlay/movement",
            empty,
            ARROWS,
            shaft_radius=0.09,
            head_radius=0.25,
            head_length=0.4,
            visible=False,
        )

    def _dragged(self, event) -> None:
        if event.phase != "end" or event.instance_index is None:
            return
        name = SLOT_NAMES[event.instance_index]
        self.on_drop(name, np.asarray(event.end_position) / SCALE - [0.0, 0.0, PLAYER_SIZE[2] / 2])

    def _clicked(self, event) -> None:
        if event.instance_index is not None:
            self.on_select(SLOT_NAMES[event.instance_index])

    # --- per frame ------------------------------------------------------------------------
    def update(self, frame: Frame) -> None:
        obs, view = frame.obs, frame.view
        with self.server.atomic():
            self._draw_players(obs, view, frame.sources)
            self._draw_overlays(frame)
            self.kills.visible = bool(frame.kills)
            if frame.kills:
                self.kills.points = np.concatenate([cross(k * SCALE, 0.5) for k in frame.kills])
            self.bomb.position = obs.bomb_position * SCALE + [0, 0, 0.08]
            if view.place_labels != self.place_names.visible:
                self.place_names.visible = view.place_labels
            if view.follow:
                self._follow(obs, view.selected)

    def _draw_players(self, obs: Observation, view: ViewSettings, sources: dict) -> None:
        present, alive = obs.present, obs.alive & obs.present
        centre = obs.position + [0.0, 0.0, PLAYER_SIZE[2] / 2]
        self.players.batched_positions = np.where(present[:, None], centre * SCALE, HIDDEN)
        self.players.batched_wxyzs = yaw_quaternions(obs.yaw)
        colours = np.array([TEAM_COLOURS.get(t, DEAD) for t in obs.team], dtype=np.uint8)
        colours = np.where(alive[:, None], colours, np.array(DEAD, np.uint8))
        self.players.batched_colors = colours
        self.rays.draw(ray_segments(obs, alive) * SCALE, np.repeat(colours[:, None, :], 2, axis=1))
        self._draw_labels(obs, view, sources)

    def _draw_labels(self, obs: Observation, view: ViewSettings, sources: dict) -> None:
        texts = [player_label(obs, s, sources, view.selected) for s in range(len(SLOT_NAMES))]
        anchors = np.where(obs.present[:, None], obs.position[:, :2] * SCALE, np.nan)
        order = sorted(range(len(texts)), key=lambda s: obs.names[s] != view.selected)
        taken = self.place_boxes if view.place_labels else None
        centres, _ = labels.layout(anchors[order], [texts[s] for s in order], LABEL_HEIGHT, taken)
        at = np.tile(HIDDEN, (len(texts), 1))
        for k, s in enumerate(order):
            if obs.present[s]:
                at[s] = [*centres[k], self.names_z]
        for s, label in enumerate(self.labels):
            if label.text != texts[s]:
                label.text = texts[s]
        for s in np.flatnonzero(np.abs(at - self._label_at).max(axis=1) > 1e-3):  # 0.1 units
            self.labels[s].position = self._label_at[s] = at[s]

    def _draw_overlays(self, frame: Frame) -> None:
        view = frame.view
        team = view.overlay_team
        shown = team != "none"  # study clips hide every overlay
        self._draw_possible(frame, team)
        name = view.selected
        slot = SLOT_NAMES.index(name)
        danger = frame.danger.get(name, -1)
        self.danger.visible = shown and danger >= 0
        if danger >= 0:
            self.danger.points = box_diagonals(self.world, np.array([danger]), outline=True) * SCALE
        aim = frame.aim.get(name)
        self.aim.visible = shown and aim is not None
        if aim is not None:
            eye = frame.obs.position[slot] + [0, 0, 64.0]
            self.aim.points = np.array([[eye, aim]]) * SCALE
        self._draw_movement(frame, slot, name, shown)

    def _draw_possible(self, frame: Frame, team: str) -> None:
        """The probability lines of each enemy's possible areas, in the enemy's colour, dimmer
        the longer it has gone unseen (they change every few ticks, so most frames send
        nothing)."""
        now = frame.obs.tick / TICK_RATE
        seen = frame.seen_at.get(team, {})
        possible = [
            (enemy, areas, fade_level(now - seen.get(enemy, 0.0)))
            for enemy, areas in sorted(frame.possible.get(team, {}).items())
            if frame.obs.names[enemy] not in frame.view.hidden_enemies
        ]
        shown = tuple((enemy, areas.tobytes(), level) for enemy, areas, level in possible)
        if shown == self._possible_shown:
            return
        self._possible_shown = shown
        lines, colours = [], []
        for enemy, areas, level in possible:
            segs = box_diagonals(self.world, areas) * SCALE
            lines.append(segs)
            colours.append(np.tile(line_colour(enemy_colour(enemy, level)), (len(segs), 2, 1)))
        if lines:
            self.possible.draw(np.concatenate(lines), np.concatenate(colours))
        self.possible.visible = bool(lines)

    def _draw_movement(self, frame: Frame, slot: int, name: str, shown: bool) -> None:
        """Arrows for the model's most likely commands, from the figure's edge, longer the
        likelier; none for players whose movement does not come from the model."""
        dist = frame.movement.get(name)
        moving = [] if dist is None else movement_arrows(frame.obs.position[slot], dist)
        self.movement.visible = shown and bool(frame.obs.alive[slot]) and len(moving) > 0
        if len(moving):
            self.movement.points = np.asarray(moving) * SCALE

    def zoom(self, x: float, y: float, factor: float) -> None:
        """Every viewer's camera zoomed about the point under (x, y) of its view."""
        for client in self.server.get_clients().values():
            cam = client.camera
            position, look_at = zoom_about(
                cam.position, cam.look_at, cam.fov, cam.aspect, x, y, factor
            )
            with client.atomic():
                client.camera.look_at = tuple(look_at)
                client.camera.position = tuple(position)

    def _follow(self, obs: Observation, name: str) -> None:
        """Every viewer's camera over the selected player, at the height it has."""
        slot = SLOT_NAMES.index(name)
        if not (obs.present[slot] and obs.alive[slot]):
            return
        x, y = obs.position[slot, :2] * SCALE
        for client in self.server.get_clients().values():
            height = float(client.camera.position[2])
            client.camera.look_at = (x, y, 0.0)
            client.camera.position = (x, y - 0.01, height)


class ColouredSegments:
    """Line segments, each pair of ends in its own colour, whose colours change. viser 1.1.1's
    client draws a node whose colours were updated after it reached the browser in plain grey
    (its points update fine), so new colours add the node anew under its name: what a viewer
    who joins later gets anyway. Nothing is drawn before the first draw()."""

    def __init__(self, scene: viser.SceneApi, name: str, thickness: float):
        self.scene, self.name, self.thickness = scene, name, thickness
        self.handle, self.colours, self._visible = None, None, True

    def draw(self, points: np.ndarray, colours: np.ndarray) -> None:
        if self.handle is not None and np.array_equal(colours, self.colours):
            self.handle.points = points
            return
        self.handle = self.scene.add_line_segments(
            self.name, points, colours, thickness=self.thickness, visible=self._visible
        )
        self.colours = colours

    @property
    def visible(self) -> bool:
        return self.handle is not None and self._visible

    @visible.setter
    def visible(self, shown: bool) -> None:
        if shown != self._visible and self.handle is not None:
            self.handle.visible = shown
        self._visible = shown


def view_centre(world: Map) -> np.ndarray:
    """The world point the viewer's camera first looks down on."""
    return world.centres.mean(axis=0)


def player_label(obs: Observation, slot: int, sources: dict, selected: str) -> str:
    """The selected player's label says its health and source; the others' name and health."""
    name = obs.names[slot]
    if not obs.alive[slot]:
        return f"{name} ✝"
    text = f"{name} {int(obs.health[slot])}"
    return f"{text} · {sources.get(name, '')}" if name == selected else text


def fade_level(unseen_for: float) -> int:
    """0 (just seen) .. FADE_STEPS (unseen for FADE_AFTER s or more)."""
    return int(np.clip(unseen_for / FADE_AFTER, 0.0, 1.0) * FADE_STEPS)


def enemy_colour(enemy: int, level: int) -> np.ndarray:
    """The colour of an enemy slot (T0 and CT0 share the first: one team's enemies are
    drawn at a time), dimmed by its fade level."""
    base = np.array(ENEMY_COLOURS[enemy % MAX_PLAYERS_PER_TEAM], dtype=float)
    return base * (1.0 - (1.0 - DIMMEST) * level / FADE_STEPS)


def line_colour(rgb) -> np.ndarray:
    """What to send viser for a line to look `rgb` (sRGB, 0-255). Its client reads vertex
    colours as linear and tone-maps the picture, which drew the enemies' palette pastel
    ((255, 50, 50) showed as (239, 146, 141), (0, 225, 235) as (142, 223, 223)); sent as
    linear values at LINE_GAIN they show saturated ((210, 1, 28), (49, 185, 190))."""
    c = np.asarray(rgb, dtype=float) / 255.0
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(linear * LINE_GAIN * 255.0).astype(np.uint8)


ARROW_FROM = PLAYER_SIZE[0] * 0.6  # world units from the figure's centre: outside it
ARROW_LENGTH = 600.0  # world units at probability 1 (plus 60: visible at the map's zoom)


def movement_arrows(position: np.ndarray, dist: np.ndarray, top: int = 5) -> list:
    """World segments for the most likely moving commands of a distribution, longer the
    likelier (standing still has no direction; its share shortens the others)."""
    segs = []
    for cls in np.argsort(dist)[::-1][:top]:
        move = decode(int(cls))
        if not move.moving or dist[cls] < 0.02:
            continue
        d = np.array([np.cos(move.angle), np.sin(move.angle), 0.0])
        start = position + [0.0, 0.0, PLAYER_SIZE[2] + 4.0] + d * ARROW_FROM
        segs.append([start, start + d * (60.0 + ARROW_LENGTH * float(dist[cls]))])
    return segs


def build_frame(obs: Observation, agents, sources: dict, kills: list, view: ViewSettings) -> Frame:
    """What the agents know and intend, gathered for one update of the scene."""
    teams = {t: agents.team_state(t) for t in ("CT", "T")}
    danger, aim, movement = {}, {}, {}
    for name in sources:
        slot = obs.slot(name)
        danger[name] = teams[obs.team[slot]].danger.get(slot, -1)
        aim[name] = agents.aim_point(name)
        movement[name] = agents.acted_distribution(name)
    return Frame(
        obs=obs,
        view=view,
        possible={t: s.possible for t, s in teams.items()},
        seen_at={t: {e: s.time for e, s in st.sightings.items()} for t, st in teams.items()},
        danger=danger,
        aim=aim,
        movement=movement,
        sources=dict(sources),
        kills=list(kills),
    )
