"""A PettingZoo ParallelEnv over the retakes simulator: one step is one agent decision."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import _layout as L
from .api import Command, Observation
from .constants import DECISION_TICKS, ROUND_TIME
from .scenario import RetakesConfig, Scenario
from .sim import Simulator

_PLAYER_FEATURES = 18
_GLOBAL_FEATURES = 6
OBS_SIZE = L.PLAYER_SLOTS + _GLOBAL_FEATURES + L.PLAYER_SLOTS * _PLAYER_FEATURES
# action: forward, side, walk, crouch, jump, fire, reload, use (> 0.5 presses), yaw/pitch deltas
_ACTION_LOW = np.array([-1, -1, 0, 0, 0, 0, 0, 0, -15, -15], dtype=np.float32)
_ACTION_HIGH = np.array([1, 1, 1, 1, 1, 1, 1, 1, 15, 15], dtype=np.float32)
_BUTTON_NAMES = ("walk", "crouch", "jump", "fire", "reload", "use")


class RetakesParallelEnv(ParallelEnv):
    """Agents are the player slots CT0-CT4 and T0-T4 (`possible_agents`); `agents` holds the
    live players of the round and shrinks as they die. Each step holds the actions for
    `ticks_per_step` ticks (default 16 = 125 ms). Rewards: +1 / -1 to the living players of the
    winning / losing team when the round ends, else 0. Observations are a flat float32 vector:
    the agent's own slot one-hot, map state, then every slot's state."""

    metadata = {"name": "mlmove_retakes_v0", "render_modes": []}

    def __init__(
        self,
        start: Scenario | RetakesConfig | None = None,
        ticks_per_step: int = DECISION_TICKS,
        sim: Simulator | None = None,
    ):
        self.start = start or RetakesConfig()
        self.ticks_per_step = ticks_per_step
        self.sim = sim or Simulator(strict=True, record=False)
        self.possible_agents = list(L.SLOT_NAMES)
        self.agents: list[str] = []
        self._obs_space = spaces.Box(-np.inf, np.inf, shape=(OBS_SIZE,), dtype=np.float32)
        self._act_space = spaces.Box(_ACTION_LOW, _ACTION_HIGH, dtype=np.float32)

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        obs = self.sim.reset(self.start, seed=seed)
        self.agents = [n for n, ok in zip(obs.names, obs.alive, strict=True) if ok]
        return self._observations(obs), {a: {} for a in self.agents}

    def step(self, actions: dict[str, np.ndarray]):
        live = {a: v for a, v in actions.items() if a in self.agents and self.sim.is_alive(a)}
        self.sim.step({a: _command(v) for a, v in live.items()})
        self.sim.run(self.ticks_per_step - 1)
        obs = self.sim.observe()
        over = obs.result is not None
        rewards = {a: 0.0 for a in self.agents}
        terminations = {}
        for a in self.agents:
            slot = obs.slot(a)
            terminations[a] = over or not obs.alive[slot]
            if over and obs.alive[slot]:
                rewards[a] = 1.0 if obs.team[slot] == obs.result.winner else -1.0
        observations = self._observations(obs)
        truncations = {a: False for a in self.agents}
        infos = {a: {"tick": obs.tick} for a in self.agents}
        self.agents = [a for a in self.agents if not terminations[a]]
        return observations, rewards, terminations, truncations, infos

    def _observations(self, obs: Observation) -> dict[str, np.ndarray]:
        shared = np.concatenate([_globals(obs), _players(obs).ravel()])
        out = {}
        for a in self.agents:
            own = np.zeros(L.PLAYER_SLOTS, dtype=np.float32)
            own[obs.slot(a)] = 1.0
            out[a] = np.concatenate([own, shared]).astype(np.float32)
        return out


def _command(action) -> Command:
    a = np.clip(np.asarray(action, dtype=np.float64), _ACTION_LOW, _ACTION_HIGH)
    buttons = {name: bool(v > 0.5) for name, v in zip(_BUTTON_NAMES, a[2:8], strict=True)}
    return Command(
        forward=float(a[0]),
        side=float(a[1]),
        yaw_delta=float(a[8]),
        pitch_delta=float(a[9]),
        **buttons,
    )


def _globals(obs: Observation) -> np.ndarray:
    site = [obs.bombsite == "A", obs.bombsite == "B"]
    return np.array(
        [*site, *(obs.bomb_position / 4000.0), obs.seconds_to_explosion / ROUND_TIME],
        dtype=np.float32,
    )


def _players(obs: Observation) -> np.ndarray:
    yaw = np.radians(obs.yaw)
    cols = [
        obs.present,
        obs.alive,
        np.array([t == "T" for t in obs.team]),
        *(obs.position.T / 4000.0),
        *(obs.velocity.T / 300.0),
        np.cos(yaw),
        np.sin(yaw),
        obs.pitch / 90.0,
        obs.health / 100.0,
        obs.armor / 100.0,
        obs.ammo / 30.0,
        obs.airborne,
        obs.crouching,
        obs.defusing,
    ]
    return np.stack([np.asarray(c, dtype=np.float32) for c in cols], axis=1)
