"""The scripted demonstrator: a stochastic, seeded movement source for generating diverse
training demonstrations when no human data is available.

Offense players sample a route (the RuleMove routes plus flanks) by a softmax over route
length, start after a random delay and sometimes wait at a waypoint for a teammate to get
closer to the bomb. Defense players sample a hold spot near the site, preferring areas that
the offense's possible areas cannot see (cover). On seeing an enemy, or hearing one fire
nearby, a player samples a reaction: retreat, hold or push. Near possible enemies players
may walk, or crouch over the last stretch to their goal. All randomness comes from the
seeded generator and DemonstratorConfig, so data can be made more or less diverse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model.bait import DECISION, PUSH_SPACING, baiting, pushing
from model.movement import (
    CROUCH,
    N_CLASSES,
    RUN,
    STAND_STILL,
    WALK,
    decode,
    direction_bin,
    encode,
    softmax,
)
from simulator.map import Map

from .coordinator import planar_distances
from .routing import PathFollower, move_toward, was_moving, waypoint_areas
from .rulemove import OFFENSE_ROUTES
from .source import MovementSource
from .view import TeamView

FLANKS = {
    "A": (
        ("CTSpawn", "ShortStairs", "ExtendedA", "BombsiteA"),
        ("LongDoors", "Side", "LongA", "BombsiteA"),
    ),
    "B": (
        ("MidDoors", "BDoors", "BombsiteB"),
        ("LowerTunnel", "TunnelStairs", "UpperTunnel", "BombsiteB"),
    ),
}
HOLD_RANGE = 900.0  # walking distance from the bomb of candidate hold spots
HEAR_RANGE = 1200.0
NEAR_ENEMY = 700.0
CROUCH_RANGE = 200.0
REACTIONS = ("retreat", "hold", "push")
HOLD_DECISIONS = 2  # a shadow T standing still this many decisions holds where it stands,
HOLD_AWAY = 100.0  # once it is this many units (ground plane) from where it started
HEADING_DECAY = 0.875  # per decision: a shadow's heading tally remembers about a second,
HEADING_TRAVEL = 100.0  # judged once the player covered this many units (decayed) in it:
OFF_PLAN, ON_PLAN = 0.5, 0.8  # the share of them that brought it closer to a goal


@dataclass(frozen=True)
class DemonstratorConfig:
    route_temperature: float = 1.0  # softmax temperature over route length (× 500 units)
    flank_probability: float = 0.3  # offense: consider the flank routes too
    start_delay_max: float = 2.0  # s
    wait_probability: float = 0.3  # at each waypoint: wait for a teammate to get ahead
    wait_time_max: float = 3.0  # s
    cover_weight: float = 1.0  # defense: how strongly hold spots avoid enemy possible areas
    reaction_weights: tuple[float, float, float] = (0.3, 0.4, 0.3)  # retreat, hold, push
    reaction_time: float = 1.5  # s a sampled reaction lasts
    walk_near_enemy: float = 0.5  # chance to walk while enemies may be near
    crouch_near_goal: float = 0.3  # chance to crouch-walk the last 200 units near enemies
    direction_noise: float = 0.1  # probability mass moved to the two neighbouring directions
    bait: bool = False  # CTs follow the stalled-leader bait rule (model.bait); off: as bundled
    push_spacing: float = PUSH_SPACING  # a CT this close ahead of a teammate does not wait (0: off)

    def __post_init__(self):
        for name in (
            "flank_probability",
            "wait_probability",
            "walk_near_enemy",
            "crouch_near_goal",
            "direction_noise",
        ):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"DemonstratorConfig.{name} must lie in 0..1")
        if self.push_spacing < 0:
            raise ValueError("DemonstratorConfig.push_spacing must be >= 0 (0 turns it off)")
        if self.route_temperature <= 0 or min(self.reaction_weights) < 0:
            raise ValueError("DemonstratorConfig: route_temperature > 0, reaction weights >= 0")


class Demonstrator(MovementSource):
    def __init__(
        self, world: Map, rng: np.random.Generator, config: DemonstratorConfig | None = None
    ):
        super().__init__(world, rng)
        self.config = config or DemonstratorConfig()
        self.reset()

    def reset(self) -> None:
        self.state: dict[str, dict] = {}
        self.followers: dict[str, PathFollower] = {}

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        out = {}
        for name in view.players:
            if name not in self.state:
                self._start(view, name)
            out[name] = self._distribution(self._move(view, name))
        return out

    # --- plans ------------------------------------------------------------------------------
    def _start(self, view: TeamView, name: str) -> None:
        cfg, rng = self.config, self.rng
        state = {
            "started": view.now,
            "delay_until": view.now + rng.uniform(0, cfg.start_delay_max),
            "waypoint": 0,
            "arrived": -np.inf,  # when it reached its latest waypoint
            "wait_until": 0.0,
            "reaction": None,
            "reaction_until": 0.0,
            "walk": rng.random() < cfg.walk_near_enemy,
            "crouch": rng.random() < cfg.crouch_near_goal,
        }
        if view.team == "CT":
            state["route"] = self._sample_route(view, name)
        else:
            state["spot"] = self._sample_spot(view, name)
        self.state[name] = state
        self.followers[name] = PathFollower(self.world)

    def _sample_route(self, view: TeamView, name: str) -> tuple:
        routes = list(OFFENSE_ROUTES[view.obs.bombsite])
        if self.rng.random() < self._flank_probability(view, name):
            routes += FLANKS[view.obs.bombsite]
        return routes[self._softmax_choice(self._route_logits(view, name, routes))]

    def _flank_probability(self, view: TeamView, name: str) -> float:
        """A pusher takes a main route: a flank leads away from the bomb first, and the
        teammate behind would pass it."""
        return 0.0 if self._pushes(view, view.slot(name)) else self.config.flank_probability

    def _route_logits(self, view: TeamView, name: str, routes) -> np.ndarray:
        """The route choice's logits: shorter walks to a route's first waypoint are likelier."""
        world, area = self.world, view.obs.area[view.slot(name)]
        cost = np.array([world.geodesic[area, waypoint_areas(world, r[0])].min() for r in routes])
        cost = np.where(np.isfinite(cost), cost, 1e6)
        return -cost / (500.0 * self.config.route_temperature)

    def _sample_spot(self, view: TeamView, name: str) -> np.ndarray:
        cand, score = self._spot_scores(view)
        return self.world.centres[cand[self._softmax_choice(score)]]

    def _spot_scores(self, view: TeamView) -> tuple[np.ndarray, np.ndarray]:
        """(hold areas, the spot choice's logits): cover from the enemy's possible areas,
        with noise."""
        world, obs = self.world, view.obs
        cand = np.flatnonzero(self._hold_areas(obs))
        threat = view.coordinator.possible_anywhere()
        exposure = (
            world.pvs[np.ix_(cand, np.flatnonzero(threat))].mean(axis=1)
            if threat.any()
            else np.zeros(len(cand))
        )
        score = -self.config.cover_weight * 10.0 * exposure + self.rng.normal(0, 0.5, len(cand))
        return cand, score

    def _hold_areas(self, obs) -> np.ndarray:
        """(areas,) bool: where a T may hold: within HOLD_RANGE walking of the bomb and seeing
        it, off the stuck areas (the bomb's own area always)."""
        world = self.world
        bomb = int(world.nearest_area(obs.bomb_position + [0, 0, 1])[0])
        near = (world.geodesic[:, bomb] <= HOLD_RANGE) & world.pvs[bomb] & ~world.stuck
        near[bomb] = True
        return near

    def _softmax_choice(self, logits: np.ndarray) -> int:
        return int(self.rng.choice(len(logits), p=softmax(logits)))

    # --- per decision -----------------------------------------------------------------------
    def _move(self, view: TeamView, name: str) -> int:
        obs, slot, st = view.obs, view.slot(name), self.state[name]
        pos = obs.position[slot]
        if self._pushes(view, slot):  # its timers would let the teammate behind catch up
            st["delay_until"] = min(st["delay_until"], view.now)
            st["wait_until"] = min(st["wait_until"], view.now)
        if not obs.alive[slot] or view.now < st["delay_until"]:
            return STAND_STILL
        threat = self._threat(view, slot)
        if threat is not None and view.now >= st["reaction_until"]:
            weights = np.asarray(self.config.reaction_weights, dtype=float)
            st["reaction"] = REACTIONS[self._softmax_choice(np.log(weights + 1e-12))]
            st["reaction_until"] = view.now + self.config.reaction_time
        stature = self._stature(view, name, pos)
        st["reacting"] = (
            st["reaction"] is not None and view.now < st["reaction_until"] and threat is not None
        )
        if st["reacting"]:
            away = pos - threat if st["reaction"] == "retreat" else threat - pos
            if st["reaction"] == "hold":
                return STAND_STILL
            return encode(direction_bin(away[0], away[1]), stature)
        if view.now < st["wait_until"] or self._baits(view, slot):
            return STAND_STILL
        point = self._next_point(view, name)
        return move_toward(pos, point, view.speed(name), was_moving(view, name), stature)

    def _pushes(self, view: TeamView, slot: int) -> bool:
        """A CT with a teammate close behind it (model.bait.pushing)."""
        if not self.config.push_spacing or view.team != "CT":
            return False
        obs = view.obs
        alive = obs.alive & obs.present
        at = pushing(obs.position, obs.bomb_position, alive, obs.is_t, self.config.push_spacing)
        return bool(at[slot])

    def _baits(self, view: TeamView, slot: int) -> bool:
        """A CT standing behind its stalled leader (model.bait)."""
        if not self.config.bait or view.team != "CT":
            return False
        obs = view.obs
        ahead = obs.bomb_position - obs.position
        ahead /= np.maximum(np.linalg.norm(ahead, axis=1, keepdims=True), 1.0)
        closed = np.sum(obs.velocity * ahead, axis=1) * DECISION  # at this pace over 125 ms
        alive = obs.alive & obs.present
        return bool(baiting(obs.position, obs.bomb_position, closed, alive, obs.is_t)[slot])

    def _next_point(self, view: TeamView, name: str):
        obs, slot, st = view.obs, view.slot(name), self.state[name]
        if view.team == "T":
            follower = self.followers[name]
            follower.set_goal(st["spot"])
            return follower.next_point(obs.position[slot], obs.area[slot], was_moving(view, name))
        last = len(st["route"]) - 1
        areas = waypoint_areas(self.world, st["route"][st["waypoint"]])
        if st["waypoint"] < last and obs.area[slot] in areas:
            self._reach_waypoint(view, name)
        point = self._route_point(view, name)
        if point is None and st["waypoint"] < last:
            # at the waypoint's spot without entering its place (the spot can lie over a gap
            # between areas or on a ledge above): standing there would wait for ever
            self._reach_waypoint(view, name)
            point = self._route_point(view, name)
        return point

    def _reach_waypoint(self, view: TeamView, name: str) -> None:
        st = self.state[name]
        st["waypoint"] += 1
        st["arrived"] = view.now
        if self.rng.random() < self.config.wait_probability:
            st["wait_until"] = view.now + self.rng.uniform(0, self.config.wait_time_max)

    def _route_point(self, view: TeamView, name: str):
        """Where to head for the current waypoint: the nearest of its areas' centres, or the
        bomb for the last; None when there."""
        obs, slot, st, world = view.obs, view.slot(name), self.state[name], self.world
        follower = self.followers[name]
        if st["waypoint"] == len(st["route"]) - 1:
            follower.set_goal(obs.bomb_position)
        else:
            areas = waypoint_areas(world, st["route"][st["waypoint"]])
            follower.set_goal(
                world.centres[areas[np.argmin(world.geodesic[obs.area[slot], areas])]]
            )
        return follower.next_point(obs.position[slot], obs.area[slot], was_moving(view, name))

    def _stature(self, view: TeamView, name: str, pos: np.ndarray) -> int:
        """Near possible enemies: crouch over the last stretch to the goal, or walk."""
        st = self.state[name]
        if not self._enemy_near(view, pos):
            return RUN
        if st["crouch"] and self._near_goal(name, pos):
            return CROUCH
        return WALK if st["walk"] else RUN

    def _near_goal(self, name: str, pos: np.ndarray) -> bool:
        """Within CROUCH_RANGE of the follower's goal: the stretch a crouch draw applies to."""
        goal = self.followers[name].goal
        return goal is not None and np.linalg.norm(goal - pos) < CROUCH_RANGE

    def _threat(self, view: TeamView, slot: int):
        """Position of a visible enemy, else of an enemy shot heard within range, else None."""
        obs = view.obs
        visible = [e for e in view.coordinator.enemies if view.seen[slot, e] and obs.alive[e]]
        if visible:
            return obs.position[visible[0]]
        for where, _time in view.heard:
            if np.linalg.norm(where - obs.position[slot]) <= HEAR_RANGE:
                return where
        return None

    def _enemy_near(self, view: TeamView, pos: np.ndarray) -> bool:
        xy = view.possible_xy
        if not len(xy):
            return False
        return bool(planar_distances(xy, pos[None, :2]).min() <= NEAR_ENEMY)

    def _distribution(self, cls: int) -> np.ndarray:
        dist = np.zeros(N_CLASSES)
        move = decode(cls)
        noise = self.config.direction_noise if move.moving else 0.0
        dist[cls] = 1.0 - noise
        if noise:
            for step in (-1, 1):
                dist[encode((move.direction + step) % 16, move.stature, move.jump)] += noise / 2
        return dist


class ShadowDemonstrator(Demonstrator):
    """The demonstrator labelling another source's play (DAgger): queried on the views of
    rounds it does not drive, it says what it would do there. Its CT plans follow the player:
    walking into a waypoint of another route (the bombsite itself aside) switches the plan to
    that route from there on, as if it had chosen that route, instead of steering back to the
    route it sampled at the start (where a player starts counts as entering nothing); its T
    plans take the spot where the player holds; its timers (start delay, waits at waypoints)
    and reactions follow the player's stops and goes; and a player heading for another
    route or spot than the shadow drew is taken to follow that one."""

    def _move(self, view: TeamView, name: str) -> int:
        if view.team == "CT":
            self._follow_route(view, name)
        else:
            self._follow_spot(view, name)
        self._follow_heading(view, name)
        self._follow_stops(view, name)
        self._follow_stature(view, name)
        st = self.state[name]
        st["asked"], st["said"] = view.now, super()._move(view, name)
        return st["said"]

    def _follow_stops(self, view: TeamView, name: str) -> None:
        """Make the hidden timers agree with what the player did since the last decision.
        With timers of its own the shadow told a moving player to stop and a standing one to
        go at random: in DAgger rounds a CT that stood was labelled "stand still" next 40% of
        the time (the demonstrator's own rounds: 86%), which taught the model to dither. So
        where the player did not do what the shadow said: one that moved has ended its start
        delay and any wait; one that stood is in the start delay or a wait still possible
        then, its end drawn again from that time on (so the next label says "go" at the rate
        the demonstrator sets off). A reaction becomes "hold", a push or a retreat the same
        way."""
        st, cfg = self.state[name], self.config
        if "said" not in st:
            return
        before, move = st["asked"], decode(view.moves.get(name, STAND_STILL))
        if self._follow_reaction(view, name, move) or move.moving == decode(st["said"]).moving:
            return
        if move.moving:
            st["set_off"] = True
            st["delay_until"] = min(st["delay_until"], before)
            st["wait_until"] = min(st["wait_until"], before)
            return
        delay_end = st["started"] + cfg.start_delay_max
        wait_end = st["arrived"] + cfg.wait_time_max
        if not st.get("set_off") and before < delay_end:
            st["delay_until"] = self.rng.uniform(before, delay_end)
        elif view.team == "CT" and before < wait_end:
            st["wait_until"] = self.rng.uniform(before, wait_end)

    def _follow_stature(self, view: TeamView, name: str) -> None:
        """Take the stature a moving player shows where the demonstrator's applies (an enemy
        may be near) as the one the shadow drew: walking sets its walk draw, running clears
        it, and within CROUCH_RANGE of the goal crouching sets the crouch draw, walking or
        running clears it. With draws of its own the shadow told a walking player to run
        and a running one to walk: its moving labels had the moving player's stature 65% of
        the time, the demonstrator's own 98% (session 46), which taught the model to switch."""
        move = decode(view.moves.get(name, STAND_STILL))
        pos = view.obs.position[view.slot(name)]
        if not move.moving or not self._enemy_near(view, pos):
            return
        st = self.state[name]
        if self._near_goal(name, pos):
            st["crouch"] = move.stature == CROUCH
        if move.stature != CROUCH:
            st["walk"] = move.stature == WALK

    def _follow_reaction(self, view: TeamView, name: str, move) -> bool:
        """Where the last decision was a reaction: standing was holding, moving toward the
        threat pushing, away retreating. True when it was."""
        st, slot = self.state[name], view.slot(name)
        threat = self._threat(view, slot) if st.get("reacting") else None
        if threat is None:
            return False
        if not move.moving:
            st["reaction"] = "hold"
        else:
            heading = np.array([np.cos(move.angle), np.sin(move.angle)])
            toward = np.dot(threat[:2] - view.obs.position[slot, :2], heading)
            st["reaction"] = "push" if toward > 0 else "retreat"
        return True

    def _follow_spot(self, view: TeamView, name: str) -> None:
        """A T that has stood still for HOLD_DECISIONS decisions where a hold spot could be,
        HOLD_AWAY from where it started, holds there: that becomes the spot (the
        demonstrator's spot is hidden as its route). Standing where it started shows no
        spot: the demonstrator stands there too while it waits out its start delay, and
        taking such stands as holds made each DAgger round keep more Ts on the bomb."""
        st, obs, slot = self.state[name], view.obs, view.slot(name)
        pos = obs.position[slot]
        origin = st.setdefault("origin", pos.copy())
        still = view.moves.get(name, STAND_STILL) == STAND_STILL and view.speed(name) < 10.0
        st["still"] = st.get("still", 0) + 1 if still else 0
        away = np.hypot(*(pos - origin)[:2]) >= HOLD_AWAY
        if st["still"] >= HOLD_DECISIONS and away and self._hold_areas(obs)[obs.area[slot]]:
            st["spot"], st["held"] = pos.copy(), True

    def _follow_heading(self, view: TeamView, name: str) -> None:
        """Make the hidden goal (a CT's route, a T's spot) one the player is heading for.
        The shadow draws its own, so a student that set off toward another was labelled
        toward the shadow's until it walked into a waypoint of its own route or held (in
        15 DAgger rounds, 19% of the moving labels of CTs bound for a first waypoint
        pointed over 90° from the player's velocity; with this, 15%). When over the last
        second the player closed under OFF_PLAN of the distance it covered on the shadow's
        goal and ON_PLAN or more on others, the goal becomes one of those, drawn as the
        demonstrator draws: the teacher's choice given where its player went. Reactions, a
        CT on its last leg and a T that held somewhere keep their goal."""
        st, obs, slot = self.state[name], view.obs, view.slot(name)
        pos = obs.position[slot].copy()
        last, st["last_position"] = st.get("last_position"), pos
        goals, current = self._goal_areas(view, name)
        if last is None or st.get("reacting") or current is None:
            st["travel"], st["closed"] = 0.0, np.zeros(len(goals))
            return
        before, now = self._goal_distances(last, goals), self._goal_distances(pos, goals)
        reach = np.isfinite(before) & np.isfinite(now)  # a goal out of reach closes nothing
        closed = np.subtract(before, now, out=np.zeros(len(goals)), where=reach)
        st["closed"] = HEADING_DECAY * st["closed"] + closed
        st["travel"] = HEADING_DECAY * st["travel"] + np.hypot(*(pos - last)[:2])
        share = st["closed"] / max(st["travel"], HEADING_TRAVEL)
        on = np.flatnonzero(share >= ON_PLAN)
        if share[current] >= OFF_PLAN or not on.size:
            return
        if view.team == "CT":
            routes = self._routes(view)
            p = st["route_prior"][on] + 1e-12  # a route out of reach from the start has 0
            st["route"], st["waypoint"] = routes[on[self.rng.choice(len(on), p=p / p.sum())]], 0
        else:
            _, score = self._spot_scores(view)
            st["spot"] = self.world.centres[goals[on[self._softmax_choice(score[on - 1])]][0]]
        st["travel"], st["closed"] = 0.0, np.zeros(len(goals))

    def _goal_areas(self, view: TeamView, name: str) -> tuple[list[np.ndarray], int | None]:
        """(the goals the player may be heading for, as area arrays; the index of the
        shadow's, None where it keeps its goal). A CT's: each route's next waypoint (on its
        own route the current one, on the others the first); a T's: its spot, then every
        hold area."""
        st, world = self.state[name], self.world
        if view.team == "T":
            spot = world.nearest_area(st["spot"] + [0.0, 0.0, 1.0])
            cand = np.flatnonzero(self._hold_areas(view.obs))
            return [spot, *cand[:, None]], None if st.get("held") else 0
        routes = self._routes(view)
        if "route_prior" not in st:  # from where it started, as the demonstrator drew
            st["route_prior"] = self._route_prior(view, name, routes)
        current = routes.index(st["route"])
        steps = [0] * len(routes)
        steps[current] = st["waypoint"]
        nexts = [waypoint_areas(world, r[k]) for r, k in zip(routes, steps, strict=True)]
        last_leg = st["waypoint"] == len(st["route"]) - 1
        return nexts, None if last_leg else current

    def _goal_distances(self, point: np.ndarray, goals: list[np.ndarray]) -> np.ndarray:
        """(len(goals),) walking distance from point to the nearest area of each goal."""
        flat = np.concatenate(goals)
        starts = np.cumsum([0] + [len(g) for g in goals[:-1]])
        return np.minimum.reduceat(self.world.walking_distances(point, flat), starts)

    def _route_prior(self, view: TeamView, name: str, routes) -> np.ndarray:
        """(len(routes),) the probability the demonstrator's _sample_route gives each of the
        main routes, then the flanks."""
        main = len(OFFENSE_ROUTES[view.obs.bombsite])
        flank = self._flank_probability(view, name)
        prior = flank * softmax(self._route_logits(view, name, routes))
        prior[:main] += (1 - flank) * softmax(self._route_logits(view, name, routes[:main]))
        return prior

    @staticmethod
    def _routes(view: TeamView) -> tuple:
        return (*OFFENSE_ROUTES[view.obs.bombsite], *FLANKS[view.obs.bombsite])

    def _follow_route(self, view: TeamView, name: str) -> None:
        st, world = self.state[name], self.world
        area = view.obs.area[view.slot(name)]
        routes = self._routes(view)
        inside = {
            (r, k)
            for r, route in enumerate(routes)
            for k, spec in enumerate(route[:-1])
            if area in waypoint_areas(world, spec)
        }
        entered = inside - st.get("inside", inside)
        st["inside"] = inside
        route, k = st["route"], st["waypoint"]
        if not entered or area in waypoint_areas(world, route[k]):
            return
        r, k = min(entered, key=lambda rk: (routes[rk[0]] != route, rk))
        st["route"], st["waypoint"] = routes[r], k
