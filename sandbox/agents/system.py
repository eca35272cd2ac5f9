"""The agent system: every player's behaviour tree, the team coordinators, and the movement
sources, driving a Simulator one tick at a time."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from model.movement import N_CLASSES, STAND_STILL, class_at
from simulator.api import Command, Observation
from simulator.constants import DECISION_TICKS, SLOT_NAMES, TICK_RATE
from simulator.map import Map

from .coordinator import TeamCoordinator, TeamState
from .demonstrator import Demonstrator
from .frozen_copy import FrozenCopy
from .gamebot import GameBot
from .human import HumanMove
from .idle import Idle
from .perception import enemy_sight
from .player import PlayerContext, build_tree, new_blackboard
from .rulemove import RuleMove
from .source import MovementSource, SourceFactory
from .view import TeamView


def _learned(world: Map, rng: np.random.Generator, **options):
    from .learned import LearnedMove  # loads torch and the checkpoint only when used

    return LearnedMove(world, rng, **options)


SOURCES: dict[str, SourceFactory] = {
    "mlmove": _learned,
    "rulemove": RuleMove,
    "gamebot": GameBot,
    "demonstrator": Demonstrator,
    "human": HumanMove,
    "idle": Idle,
}
LIVE_ONLY = frozenset({"human"})  # sources that need a person at the keys while a round plays
HEARD_FOR = 1.0  # s an enemy shot stays "heard"


class AgentError(ValueError):
    """Unknown movement source or player name; the message lists what is allowed."""


def check_source(name: str) -> str:
    """The name, if a movement source is registered under it."""
    if name not in SOURCES:
        raise AgentError(f"unknown movement source {name!r}; allowed: {', '.join(SOURCES)}")
    return name


def playable_sources() -> list[str]:
    """The registered sources that play a round on their own (evaluation, studies, benches)."""
    return [name for name in SOURCES if name not in LIVE_ONLY]


def register_source(name: str, factory: SourceFactory) -> None:
    """Make a movement source available by name (the learned model registers itself)."""
    SOURCES[name] = factory


class AgentSystem:
    """sources: player name -> movement source name (default "rulemove" for every player).
    Each (team, source) pair gets one MovementSource instance, so a team can mix sources.
    source_options: keyword arguments for a source's constructor, keyed by source name or by
    "TEAM:source" (e.g. {"T:demonstrator": {"config": DemonstratorConfig(...)}}).
    think_every: run perception and the trees every k ticks (1 = every tick, the default);
    data generation uses 4 (agents at 32 Hz) for speed."""

    def __init__(
        self,
        world: Map,
        sources: Mapping[str, str] | None = None,
        seed: int = 0,
        default_source: str = "rulemove",
        source_options: Mapping[str, dict] | None = None,
        think_every: int = 1,
    ):
        if think_every not in (1, 2, 4, 8, 16):
            raise AgentError(
                f"think_every must divide the 16-tick decision: 1, 2, 4, 8 or 16; got {think_every}"
            )
        self.think_every = think_every
        self.world = world
        self.sources = dict(sources or {})
        self.default_source = default_source
        self.source_options = dict(source_options or {})
        for name in [*self.sources.values(), default_source]:
            check_source(name)
        self.seed = seed

    # --- lifecycle --------------------------------------------------------------------------
    def reset(self, obs: Observation) -> None:
        unknown = set(self.sources) - set(obs.names)
        if unknown:
            raise AgentError(
                f"unknown player(s) {sorted(unknown)}; players are "
                f"{', '.join(n for n, ok in zip(obs.names, obs.present, strict=True) if ok)}"
            )
        rng = np.random.default_rng(self.seed)
        self.rng = rng
        self.coordinators = {t: TeamCoordinator(self.world, t, obs) for t in ("CT", "T")}
        self.instances: dict[tuple[str, str], MovementSource] = {}
        self.assignment: dict[str, tuple[str, str]] = {}
        for s, name in enumerate(obs.names):
            if obs.present[s]:
                source = self.sources.get(name, self.default_source)
                key = (obs.team[s], source)
                if key not in self.instances:
                    self.instances[key] = self._make_source(key, rng)
                self.assignment[name] = key
        self.blackboards = {
            n: new_blackboard(obs, obs.slot(n), self.think_every) for n in self.assignment
        }
        self.trees = {n: build_tree() for n in self.assignment}
        self.heard: dict[str, list[tuple[np.ndarray, float]]] = {"CT": [], "T": []}
        self.frozen: set[str] = set()
        self._last_decision = -DECISION_TICKS

    def _make_source(self, key: tuple[str, str], rng: np.random.Generator) -> MovementSource:
        """A new instance, or the other team's one for sources that serve both teams with one
        query (the learned model) when both teams give the same options."""
        team, source = key
        options = self._options(key)
        other = ("T" if team == "CT" else "CT", source)
        shared = self.instances.get(other)
        if shared is not None and shared.shared_across_teams and options == self._options(other):
            return shared
        return SOURCES[source](self.world, rng.spawn(1)[0], **options)

    def _options(self, key: tuple[str, str]) -> dict:
        team, source = key
        return self.source_options.get(f"{team}:{source}", self.source_options.get(source, {}))

    def set_source(self, name: str, source: str, obs: Observation) -> None:
        """Move one player by another source from now on, mid-round: the other players and
        the teams' memories carry on; this player's own state starts afresh (its aim from where
        it looks now). Source instances are kept, so a model's history of the round is too."""
        check_source(source)
        self._blackboard(name)
        key = (self.assignment[name][0], source)
        if key not in self.instances:
            self.instances[key] = self._make_source(key, self.rng)
        self.assignment[name], self.sources[name] = key, source
        self.reset_player(name, obs)

    def replace_source(self, source: str, instance: MovementSource) -> None:
        """Move every player on `source` with this instance instead (after reset; e.g. a
        wrapper that also records, as DAgger's)."""
        keys = [key for key in self.instances if key[1] == source]
        if not keys:
            raise AgentError(f"no player moves by {source!r}")
        for key in keys:
            self.instances[key] = instance

    def distinct_instances(self) -> list[MovementSource]:
        """Each MovementSource instance once (a shared one serves two keys)."""
        return list({id(s): s for s in self.instances.values()}.values())

    def decides_at(self, tick: int) -> bool:
        """Whether act() at this tick queries the movement sources (every 125 ms)."""
        return self.thinks_at(tick) and tick - self._last_decision >= DECISION_TICKS

    def thinks_at(self, tick: int) -> bool:
        """Whether act() does anything at this tick (callers may skip observing otherwise)."""
        return tick % self.think_every == 0

    def set_human_command(self, name: str, command: Command) -> None:
        source = self.instances.get(self.assignment.get(name, ("", "")))
        if not isinstance(source, HumanMove):
            raise AgentError(f"{name!r} is not a human player")
        source.set_command(name, command)

    # --- per tick ---------------------------------------------------------------------------
    def act(self, obs: Observation) -> dict[str, Command]:
        """Commands for every living player this tick (humans: their latest command). With
        think_every = k > 1 the agents think on every k-th tick only and return no commands in
        between, so the simulator repeats their last ones (its rule for missing commands)."""
        if not self.thinks_at(obs.tick):
            return {}
        now = obs.tick / TICK_RATE
        for source in self.distinct_instances():
            source.observe(obs)
        seen = enemy_sight(self.world, obs)
        anyone_seen = bool(seen.any())  # most ticks nobody sees an enemy: skip the per-player work
        self._listen(obs, now)
        if anyone_seen:
            for c in self.coordinators.values():
                c.hear(obs, seen, now)
        if self.decides_at(obs.tick):
            self._decide(obs, seen, now)
        commands = {}
        for name, key in self.assignment.items():
            slot = obs.slot(name)
            if not obs.alive[slot] or name in self.frozen:
                continue
            team, source = key[0], self.instances[key]
            if source.drives_keys:
                command = source.command(name)
                if command is not None:
                    commands[name] = command
                continue
            visible = np.flatnonzero(seen[slot]).tolist() if anyone_seen else []  # living enemies
            ctx = PlayerContext(
                slot, obs, visible, now, self.blackboards[name], self.coordinators[team], self.world
            )
            self.trees[name].tick(ctx)
            commands[name] = self.blackboards[name]["command"]
        return commands

    def _listen(self, obs: Observation, now: float) -> None:
        for team in self.heard:
            self.heard[team] = [(p, t) for p, t in self.heard[team] if now - t <= HEARD_FOR]
        for e in obs.events:
            if e.kind == "shoot":
                s = obs.slot(e.source)
                listener = "T" if obs.team[s] == "CT" else "CT"
                self.heard[listener].append((obs.position[s].copy(), now))

    def _decide(self, obs: Observation, seen: np.ndarray, now: float) -> None:
        self._last_decision = obs.tick
        for c in self.coordinators.values():
            c.update(obs, seen, now)
        moves = {n: bb["move"] for n, bb in self.blackboards.items()}
        for (team, source), instance in self.instances.items():
            players = [
                n
                for n, key in self.assignment.items()
                if key == (team, source) and obs.alive[obs.slot(n)] and n not in self.frozen
            ]
            if not players:
                continue
            view = TeamView(
                self.world,
                team,
                obs,
                self.coordinators[team],
                players,
                now,
                seen,
                list(self.heard[team]),
                moves,
            )
            for name, dist in instance.query(view).items():
                bb = self.blackboards[name]
                bb["move"], bb["fresh_move"] = self._sample(dist), True

    def _sample(self, dist: np.ndarray) -> int:
        p = np.asarray(dist, dtype=np.float64)
        if p.shape != (N_CLASSES,):
            return STAND_STILL
        cumulative = np.cumsum(p)
        total = float(cumulative[-1])  # nan or inf when any entry is
        if not (math.isfinite(total) and total > 0) or p.min() < 0:
            return STAND_STILL
        return class_at(cumulative, self.rng.random())

    # --- branching --------------------------------------------------------------------------
    def snapshot(self) -> FrozenCopy:
        """Everything the agents remember and intend, to go back to (a session's rewind):
        thaw() gives a live AgentSystem. The map, the models and the map's walking edges are
        shared, as nothing the agents do changes them."""
        models = [getattr(i, "model", None) for i in self.instances.values()]
        edges = [c.edges for c in self.coordinators.values()]
        return FrozenCopy(self, [self.world, *edges, *(m for m in models if m is not None)])

    def reseed(self, seed: int) -> None:
        """New random draws from here on (sampling, and each source's own generator)."""
        self.rng = np.random.default_rng(seed)
        for k, instance in enumerate(self.instances.values()):
            if isinstance(getattr(instance, "rng", None), np.random.Generator):
                instance.rng = np.random.default_rng([seed, k])

    # --- inspection -------------------------------------------------------------------------
    def inspect(self, name: str) -> dict:
        """A copy of one player's blackboard (memory, target, movement class, command)."""
        bb = self._blackboard(name).inspect()
        bb["source"] = self.assignment[name][1]
        return bb

    def movement_class(self, name: str) -> int:
        """The movement class a player is carrying out (the latest decision)."""
        return int(self._blackboard(name).get("move", STAND_STILL))

    def aim_point(self, name: str) -> tuple | None:
        """Where a player's aim is heading (world point), None when it has no target."""
        target = self._blackboard(name).get("target")
        return None if target is None or target[2] is None else tuple(target[2])

    def movement_distribution(self, name: str) -> np.ndarray | None:
        """(3, N_CLASSES) the learned model's last distribution for a player (t, +125, +250 ms), or
        None when the player's movement does not come from a model."""
        self._blackboard(name)
        dist = self.instances[self.assignment[name]].model_distribution(SLOT_NAMES.index(name))
        return None if dist is None else dist.copy()

    def acted_distribution(self, name: str) -> np.ndarray | None:
        """(N_CLASSES,) the horizon of movement_distribution that the player's moves are drawn
        from (t; t + 125 ms for motion models), None as for movement_distribution."""
        dist = self.movement_distribution(name)
        return None if dist is None else dist[self.instances[self.assignment[name]].acting_horizon]

    def team_state(self, team: str) -> TeamState:
        if team not in self.coordinators:
            raise AgentError(f"unknown team {team!r}; teams are CT and T")
        return self.coordinators[team].state()

    def set_memory(self, name: str, enemy: str, position, seen_at: float) -> None:
        """Make a player remember seeing an enemy at a position at time seen_at (seconds)."""
        bb = self._blackboard(name)
        if enemy not in self.assignment:
            raise AgentError(f"unknown enemy {enemy!r}; players are {', '.join(self.assignment)}")
        bb["memory"][SLOT_NAMES.index(enemy)] = (np.asarray(position, float), float(seen_at))

    def set_possible(self, team: str, enemy: str, places: list[str]) -> None:
        """Make a team believe an enemy is somewhere in the given places (now)."""
        coordinator = self.coordinators.get(team)
        if coordinator is None or enemy not in self.assignment:
            raise AgentError(f"unknown team {team!r} or enemy {enemy!r}")
        e = SLOT_NAMES.index(enemy)
        coordinator.possible[e] = False
        for place in places:
            coordinator.possible[e, self.world.areas_of_place(place)] = True
        coordinator.arrival[e] = 0.0

    def _blackboard(self, name: str):
        if name not in self.blackboards:
            raise AgentError(f"unknown player {name!r}; players are {', '.join(self.blackboards)}")
        return self.blackboards[name]

    def reset_player(self, name: str, obs: Observation) -> None:
        """Forget a player's internal state (memory, targets, aim) and its tree's progress."""
        self.blackboards[name] = new_blackboard(obs, obs.slot(name), self.think_every)
        self.trees[name].reset()
