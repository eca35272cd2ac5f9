"""The x-ray view of one session in viser: the map as one batched mesh of translucent nav-area
boxes coloured by place, players as a batched, draggable mesh with view rays and labels, the
bomb, a HUD, kill markers and the agents' internal state as toggleable overlays.

Scene units are world units × SCALE (about metres), z up, camera straight down, north up.
"""

from __future__ import annotations

import colorsys
import contextlib
import io
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import viser

from model.movement import decode
from simulator.api import Observation
from simulator.constants import SLOT_NAMES
from simulator.map import Map

from .shapes import BOX_FACES, BOX_VERTICES, box_diagonals, cross, ray_segments

SCALE = 0.01
PLAYER_SIZE = np.array([56.0, 56.0, 72.0])  # wider than the 32-unit hull, to be seen from above
TEAM_COLOURS = {"CT": (70, 130, 255), "T": (240, 150, 40)}
DEAD = (110, 110, 110)
ENEMY_COLOURS = ((230, 60, 60), (60, 200, 90), (200, 80, 220), (240, 220, 50), (60, 210, 220))
HIDDEN = np.array([0.0, 0.0, -1e4])  # where absent players' instances wait


def local_server() -> viser.ViserServer:
    """A viser server on a free loopback port, without its address banner."""
    with contextlib.redirect_stdout(io.StringIO()):
        return viser.ViserServer(host="127.0.0.1", port=0, verbose=False)


@dataclass
class Frame:
    """What one scene update shows (gathered by the session thread, drawn by update)."""

    obs: Observation
    possible: dict[str, dict[int, np.ndarray]]  # team -> enemy slot -> area indices
    danger: dict[str, int]  # player -> danger area index (-1 none)
    aim: dict[str, tuple | None]  # player -> aim point (world) or None
    movement: dict[str, np.ndarray | None]  # player -> (N_CLASSES,) model distribution at t
    sources: dict[str, str]  # player -> movement source
    kills: list[np.ndarray] = field(default_factory=list)  # world positions of kills
    status: str = ""


class SessionScene:
    """Builds the static map once, then update(frame) redraws what moves."""

    def __init__(
        self, server: viser.ViserServer, world: Map, on_drop: Callable[[str, np.ndarray], None]
    ):
        self.server, self.world, self.on_drop = server, world, on_drop
        server.scene.set_up_direction("+z")
        server.gui.configure_theme(dark_mode=True)
        centre = world.centres.mean(axis=0) * SCALE
        server.initial_camera.position = (centre[0], centre[1] - 0.01, 36.0)
        server.initial_camera.look_at = (centre[0], centre[1], 0.0)
        server.initial_camera.up = (0.0, 1.0, 0.0)
        self._add_map()
        self._add_gui()
        self._add_players()
        # what the viewer shows now, so a frame only touches what changed: viser's own
        # unchanged-value checks cost more than the drawing when run on every handle
        self._label_at = np.tile(HIDDEN, (len(SLOT_NAMES), 1))
        self._possible_shown: tuple = ()

    # --- static ---------------------------------------------------------------------------
    def _add_map(self) -> None:
        w = self.world
        size = np.column_stack([w.nav.box_max - w.nav.box_min, np.full(w.n_areas, 4.0)])
        colours = place_colours(w.nav.place, len(w.places))
        self.server.scene.add_batched_meshes_simple(
            "/map/areas",
            BOX_VERTICES,
            BOX_FACES,
            batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (w.n_areas, 1)),
            batched_positions=(w.centres - [0.0, 0.0, 2.0]) * SCALE,
            batched_scales=size * SCALE,
            batched_colors=colours,
            opacity=0.6,
            lod="off",
            cast_shadow=False,
            receive_shadow=False,
        )
        for site in ("A", "B"):
            at = w.plant_position(site) * SCALE
            self.server.scene.add_label(
                f"/map/site_{site}", f"site {site}", position=at + [0, 0, 1.0]
            )
            self.server.scene.add_line_segments(
                f"/map/site_{site}_mark", cross(at, 0.6), (255, 40, 40), thickness=0.08
            )
        self.place_labels = []
        for p, name in enumerate(w.places):
            areas = np.flatnonzero(w.nav.place == p)
            if len(areas):
                at = w.centres[areas].mean(axis=0) * SCALE + [0, 0, 0.5]
                self.place_labels.append(
                    self.server.scene.add_label(
                        f"/map/places/{name}", name, position=at, font_screen_scale=0.7
                    )
                )

    def _add_gui(self) -> None:
        gui = self.server.gui
        self.hud = gui.add_markdown("**MLMove sandbox**")
        self.show_places = gui.add_checkbox("Place labels", initial_value=True)
        self.show_places.on_update(lambda _: self._toggle_places())
        self.overlay_team = gui.add_dropdown(
            "Overlays for team", ("CT", "T", "none"), initial_value="CT"
        )
        self.selected = gui.add_dropdown("Selected player", SLOT_NAMES, initial_value="CT0")

    def _toggle_places(self) -> None:
        for label in self.place_labels:
            label.visible = self.show_places.value

    def _add_players(self) -> None:
        n = len(SLOT_NAMES)
        self.players = self.server.scene.add_batched_meshes_simple(
            "/players/bodies",
            BOX_VERTICES,
            BOX_FACES,
            batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
            batched_positions=np.tile(HIDDEN, (n, 1)),
            batched_scales=np.tile(PLAYER_SIZE * SCALE, (n, 1)),
            batched_colors=np.tile(DEAD, (n, 1)),
            lod="off",
        )
        self.players.on_drag(self._dragged)
        self.rays = self.server.scene.add_line_segments(
            "/players/rays", np.zeros((n, 2, 3)), (255, 255, 255), thickness=0.05
        )
        self.labels = [
            self.server.scene.add_label(f"/players/labels/{name}", name, position=HIDDEN)
            for name in SLOT_NAMES
        ]
        self.bomb = self.server.scene.add_box(
            "/bomb", color=(255, 30, 30), dimensions=(0.25, 0.25, 0.15), position=HIDDEN
        )
        empty = np.zeros((1, 2, 3))
        self.kills = self.server.scene.add_line_segments(
            "/kills", empty, (255, 0, 0), thickness=0.1
        )
        self.possible = self.server.scene.add_line_segments(
            "/overlay/possible", empty, (255, 0, 0), thickness=0.03
        )
        self.danger = self.server.scene.add_line_segments(
            "/overlay/danger", empty, (255, 60, 60), thickness=0.06
        )
        self.aim = self.server.scene.add_line_segments(
            "/overlay/aim", empty, (255, 255, 0), thickness=0.04
        )
        self.movement = self.server.scene.add_arrows(
            "/overlay/movement", empty, (120, 255, 120), shaft_radius=0.04, visible=False
        )

    def _dragged(self, event) -> None:
        if event.phase != "end" or event.instance_index is None:
            return
        name = SLOT_NAMES[event.instance_index]
        self.on_drop(name, np.asarray(event.end_position) / SCALE - [0.0, 0.0, PLAYER_SIZE[2] / 2])

    # --- per frame ------------------------------------------------------------------------
    def update(self, frame: Frame) -> None:
        obs = frame.obs
        with self.server.atomic():
            self._draw_players(obs)
            self._draw_overlays(frame)
            if frame.kills:
                self.kills.points = np.concatenate([cross(k * SCALE, 0.3) for k in frame.kills])
            self.bomb.position = obs.bomb_position * SCALE + [0, 0, 0.08]
            self.hud.content = frame.status

    def _draw_players(self, obs: Observation) -> None:
        present, alive = obs.present, obs.alive & obs.present
        centre = obs.position + [0.0, 0.0, PLAYER_SIZE[2] / 2]
        self.players.batched_positions = np.where(present[:, None], centre * SCALE, HIDDEN)
        colours = np.array([TEAM_COLOURS.get(t, DEAD) for t in obs.team], dtype=np.uint8)
        self.players.batched_colors = np.where(alive[:, None], colours, np.array(DEAD, np.uint8))
        self.rays.points = ray_segments(obs, alive) * SCALE
        for s, label in enumerate(self.labels):
            text = f"{obs.names[s]} {int(obs.health[s])}" if alive[s] else f"{obs.names[s]} ✝"
            if label.text != text:
                label.text = text
        at = np.where(present[:, None], (obs.position + [0, 0, 90.0]) * SCALE, HIDDEN)
        for s in np.flatnonzero(np.abs(at - self._label_at).max(axis=1) > 1e-3):  # 0.1 units
            self.labels[s].position = self._label_at[s] = at[s]

    def _draw_overlays(self, frame: Frame) -> None:
        team = self.overlay_team.value
        self._draw_possible(sorted(frame.possible.get(team, {}).items()))
        name = self.selected.value
        slot = SLOT_NAMES.index(name)
        danger = frame.danger.get(name, -1)
        self.danger.visible = danger >= 0 and team != "none"
        if danger >= 0:
            self.danger.points = box_diagonals(self.world, np.array([danger]), outline=True) * SCALE
        aim = frame.aim.get(name)
        self.aim.visible = aim is not None and team != "none"
        if aim is not None:
            eye = frame.obs.position[slot] + [0, 0, 64.0]
            self.aim.points = np.array([[eye, aim]]) * SCALE
        self._draw_movement(frame, slot, name)

    def _draw_possible(self, possible: list[tuple[int, np.ndarray]]) -> None:
        """The probability lines of each enemy's possible areas (they change every few
        ticks, so most frames send nothing)."""
        shown = tuple((enemy, areas.tobytes()) for enemy, areas in possible)
        if shown == self._possible_shown:
            return
        self._possible_shown = shown
        lines, colours = [], []
        for k, (_enemy, areas) in enumerate(possible):
            segs = box_diagonals(self.world, areas) * SCALE
            lines.append(segs)
            colours.append(np.tile(ENEMY_COLOURS[k % len(ENEMY_COLOURS)], (len(segs), 2, 1)))
        self.possible.visible = bool(lines)
        if lines:
            self.possible.points = np.concatenate(lines)
            self.possible.colors = np.concatenate(colours).astype(np.uint8)

    def _draw_movement(self, frame: Frame, slot: int, name: str) -> None:
        """Arrows for the model's most likely commands, length by probability; hidden for
        players whose movement does not come from the model."""
        dist = frame.movement.get(name)
        shown = self.overlay_team.value != "none"  # study clips hide every overlay
        self.movement.visible = shown and dist is not None and bool(frame.obs.alive[slot])
        if dist is None:
            return
        top = np.argsort(dist)[::-1][:5]
        start = (frame.obs.position[slot] + [0, 0, 8.0]) * SCALE
        segs = []
        for cls in top:
            move = decode(int(cls))
            length = 1.5 * float(dist[cls])
            d = (
                np.array([np.cos(move.angle), np.sin(move.angle), 0.0])
                if move.moving
                else np.zeros(3)
            )
            segs.append([start, start + d * length + [0, 0, 0 if move.moving else length]])
        self.movement.points = np.array(segs)


def build_frame(obs: Observation, agents, sources: dict, kills: list, status: str) -> Frame:
    """What the agents know and intend, gathered for one update of the scene."""
    teams = {t: agents.team_state(t) for t in ("CT", "T")}
    danger, aim, movement = {}, {}, {}
    for name in sources:
        slot = obs.slot(name)
        danger[name] = teams[obs.team[slot]].danger.get(slot, -1)
        aim[name] = agents.aim_point(name)
        dist = agents.movement_distribution(name)
        movement[name] = None if dist is None else dist[0]
    return Frame(
        obs=obs,
        possible={t: s.possible for t, s in teams.items()},
        danger=danger,
        aim=aim,
        movement=movement,
        sources=dict(sources),
        kills=list(kills),
        status=status,
    )


def place_colours(place: np.ndarray, n_places: int) -> np.ndarray:
    """(n, 3) uint8: a distinct hue per place (golden-ratio steps), grey for unnamed areas."""
    hues = (np.arange(max(n_places, 1)) * 0.618034) % 1.0
    table = np.array([colorsys.hsv_to_rgb(h, 0.6, 0.75) for h in hues]) * 255
    out = np.where((place >= 0)[:, None], table[np.clip(place, 0, None)], 150.0)
    return out.astype(np.uint8)
