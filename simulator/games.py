"""A batch of games as packed arrays, filled from scenarios and stepped by the compiled kernel."""

from __future__ import annotations

import numpy as np

from simulator.map import Map

from . import _layout as L
from .api import Command
from .constants import TICK_RATE
from .kernel import step_games
from .scenario import Scenario, check_on_mesh
from .weapons import DEFAULT_WEAPON, WEAPON_NAMES, WEAPON_TABLE, WEAPONS

EVENTS_PER_GAME_TICK = 3 * L.PLAYER_SLOTS  # at most a shot, a hit and a kill per player


class Games:
    """B games stepped together; index [b] everywhere is game b. Randomness comes only from
    the explicit generator (two uniforms per player per tick, for spread)."""

    def __init__(self, world: Map, n_games: int, rng: np.random.Generator):
        self.world = world
        self.rng = rng
        self.pf = np.zeros((n_games, L.PLAYER_SLOTS, L.NPF))
        self.pi = np.zeros((n_games, L.PLAYER_SLOTS, L.NPI), dtype=np.int64)
        self.gf = np.zeros((n_games, L.NGF))
        self.gi = np.zeros((n_games, L.NGI), dtype=np.int64)
        self.cf = np.zeros((n_games, L.PLAYER_SLOTS, L.NCF))
        self.cb = np.zeros((n_games, L.PLAYER_SLOTS), dtype=np.int64)
        self._events = np.zeros((n_games * EVENTS_PER_GAME_TICK, L.NEV))
        self._loc = world.area_index.kernel_args()
        self._sight = world.sight_grid.kernel_args()

    @property
    def n_games(self) -> int:
        return self.pf.shape[0]

    def load(self, b: int, scenario: Scenario) -> None:
        """Reset game b to a scenario (validated against the mesh before anything changes)."""
        snapped = check_on_mesh(self.world, scenario)
        pf, pi = np.zeros_like(self.pf[b]), np.zeros_like(self.pi[b])
        counts = {"CT": 0, "T": 0}
        for spec, pos in zip(scenario.players, snapped[:-1], strict=True):
            slot = (0 if spec.team == "CT" else 5) + counts[spec.team]
            counts[spec.team] += 1
            weapon = spec.weapon or DEFAULT_WEAPON[spec.team]
            kit = spec.defuse_kit if spec.defuse_kit is not None else spec.team == "CT"
            pf[slot, [L.X, L.Y, L.Z]] = pos
            pf[slot, L.YAW], pf[slot, L.PITCH] = spec.yaw % 360.0, spec.pitch
            pf[slot, L.HEALTH], pf[slot, L.ARMOR] = spec.health, spec.armor
            pf[slot, L.DUCK] = 1.0 if spec.crouching else 0.0
            pi[slot, [L.PRESENT, L.ALIVE, L.ON_GROUND]] = 1
            pi[slot, L.TEAM] = L.TEAM_NAMES.index(spec.team)
            pi[slot, L.HELMET], pi[slot, L.KIT] = int(spec.helmet), int(kit)
            pi[slot, L.WEAPON] = WEAPON_NAMES.index(weapon)
            pi[slot, L.AMMO] = WEAPONS[weapon].magazine
        pi[:, L.AREA] = np.where(pi[:, L.PRESENT] == 1, self.world.area_at(pf[:, :3]), -1)
        self.pf[b], self.pi[b] = pf, pi
        self.gf[b] = snapped[-1]
        self.gi[b] = 0
        self.gi[b, L.SITE] = L.SITE_NAMES.index(scenario.bombsite)
        self.gi[b, L.EXPLODE_TICK] = round(scenario.time_left * TICK_RATE)
        self.cf[b], self.cb[b] = 0.0, 0

    def step(self) -> np.ndarray:
        """One tick of every unfinished game; returns the event rows it produced."""
        rand = self.rng.random((self.n_games, L.PLAYER_SLOTS, 2))
        n = step_games(
            self.pf,
            self.pi,
            self.gf,
            self.gi,
            self.cf,
            self.cb,
            rand,
            self._events,
            WEAPON_TABLE,
            self._loc,
            self._sight,
        )
        return self._events[:n].copy()

    def set_command(self, game, slot, command: Command) -> None:
        """The command the players at [game, slot] (indices or slices) hold from now on."""
        self.cf[game, slot] = (
            command.forward,
            command.side,
            command.yaw_delta,
            command.pitch_delta,
        )
        self.cb[game, slot] = command.buttons

    @property
    def running(self) -> np.ndarray:
        """(B,) bool: the games not yet over."""
        return self.gi[:, L.OVER] == 0

    @property
    def alive(self) -> np.ndarray:
        """(B, 10) bool."""
        return self.pi[:, :, L.ALIVE] == 1

    def arrays(self) -> tuple[np.ndarray, ...]:
        return self.pf, self.pi, self.gf, self.gi, self.cf, self.cb

    def copy_arrays(self) -> tuple[np.ndarray, ...]:
        return tuple(a.copy() for a in self.arrays())

    def set_arrays(self, arrays: tuple[np.ndarray, ...]) -> None:
        for dst, src in zip(self.arrays(), arrays, strict=True):
            dst[...] = src
