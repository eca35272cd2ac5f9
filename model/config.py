"""The movement model's and its training's settings (torch-free, so the command line reads
its defaults from here without loading torch)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from model.features import LEAD_WIDTH, MOTION_WIDTH, N_FEATURES, STATE_FLAGS
from model.route import ROUTE_WIDTH


@dataclass(frozen=True)
class ModelConfig:
    layers: int = 4
    heads: int = 1
    width: int = 256
    feed_forward: int = 2048
    no_attention: bool = False  # NOATTN ablation: every token sees only itself
    history: bool = False  # HISTORY ablation: the previous sample's tokens as extra input
    motion: bool = False  # with history: each player's displacement over those 125 ms too
    stood: bool = False  # with history: how long each player has stood still (up to 5 s) too
    state_flags: bool = False  # with history: whether each player walks, crouches, defuses now
    lead: bool = False  # with history: the nearest teammate ahead's lead and closing (model.bait)
    route: bool = False  # with history: where the walk to the bomb heads next (model.route)
    route_prior: bool = False  # with route: logit bonuses read off it directly (net.RoutePrior)
    prior_defusing: bool = False  # the prior's CT endgame group split on a CT defusing (flags)
    features: int = N_FEATURES
    dropout: float = 0.0

    def __post_init__(self):
        if self.width % self.heads:
            raise ValueError(f"width {self.width} must be divisible by heads {self.heads}")
        if min(self.layers, self.heads, self.width, self.feed_forward) < 1:
            raise ValueError("layers, heads, width and feed_forward must be positive")
        if self.motion and not self.history:
            raise ValueError(
                "motion is the displacement since the history sample: it needs history"
            )
        if self.stood and not self.history:
            raise ValueError("stood counts the history samples stood still: it needs history")
        if self.state_flags and not self.history:
            raise ValueError("state_flags are an input of the history models: they need history")
        if self.lead and not self.history:
            raise ValueError("lead reads the leader's closing off the history pair: needs history")
        if self.route and not self.history:
            raise ValueError("route is an input of the history models: it needs history")
        if self.route_prior and not self.route:
            raise ValueError("route_prior reads the route input: it needs route")
        if self.prior_defusing and not (self.route_prior and self.state_flags):
            raise ValueError(
                "prior_defusing splits the route prior by the defuse flag: it needs "
                "route_prior and state_flags"
            )

    def input_columns(self) -> list[tuple[str, int]]:
        """What each number of a player token is: ("now" or "before", feature index), then
        ("motion", axis) with motion, ("stood", 0) with stood, ("flags", k) (the walk, crouch
        and defuse flags) with state_flags, ("lead", k) (the teammate ahead) with lead,
        ("route", k) (the way to the bomb) with route. Feature indices carry across schemas
        because new ones are appended."""
        blocks = ("now", "before") if self.history else ("now",)
        columns = [(b, i) for b in blocks for i in range(self.features)]
        columns += [("motion", i) for i in range(MOTION_WIDTH if self.motion else 0)]
        columns += [("stood", 0)] if self.stood else []
        columns += [("flags", k) for k in range(len(STATE_FLAGS) if self.state_flags else 0)]
        columns += [("lead", k) for k in range(LEAD_WIDTH if self.lead else 0)]
        return columns + [("route", k) for k in range(ROUTE_WIDTH if self.route else 0)]

    @property
    def input_width(self) -> int:
        """Numbers per player token (input_columns)."""
        return len(self.input_columns())

    def flag_column(self, name: str) -> int:
        """The input column of a state flag (STATE_FLAGS) in a state_flags model's token."""
        return self.input_columns().index(("flags", STATE_FLAGS.index(name)))

    @property
    def prior_groups(self) -> tuple[str, ...]:
        """The route prior's groups (PRIOR_GROUPS; ct_defusing only with prior_defusing)."""
        return PRIOR_GROUPS if self.prior_defusing else PRIOR_GROUPS[:-1]

    @property
    def acting_horizon(self) -> int:
        """The horizon (index into HORIZONS_MS) whose class a player executes. A label is the
        class of the velocity at its sample, which a motion model reads from its input at t;
        the command chosen at t shows in the velocity at t + 125 ms, so such models act on it."""
        return 1 if self.motion else 0

    def to_dict(self) -> dict:
        return asdict(self)


SCHEDULES = ("constant", "cosine")
NOISE_SCOPES = ("all", "encoding")
# the route prior's groups: T; CT while a T lives; CT after the last T (with prior_defusing:
# while no CT defuses); CT after the last T while a CT defuses (prior_defusing)
PRIOR_GROUPS = ("t", "ct", "ct_endgame", "ct_defusing")


@dataclass(frozen=True)
class TrainConfig:
    """SPEC §5's recipe by default (Adam at a constant 4e-5, batch 1024, 20 epochs).
    schedule "cosine": linear warm-up over warmup_steps, then a cosine decay to
    final_lr_fraction × learning_rate at the end of the last epoch."""

    learning_rate: float = 4e-5
    batch_size: int = 1024
    epochs: int = 20
    position_noise: float = 20.0
    # "all": everything read off positions is noised; "encoding": only the position encoding,
    # so the bomb's direction and distance, the lead and the route stay exact, as in play
    noise_scope: str = "all"
    endgame_weight: float = 1.0  # loss weight of samples with every T dead (the walk to defuse)
    bait_weight: float = 1.0  # loss weight of CTs the bait rule makes stand (model.bait)
    follow_weight: float = 1.0  # of CTs with a teammate ahead that the rule lets walk
    push_weight: float = 1.0  # of CTs with a teammate close behind (model.bait.pushing)
    seed: int = 0
    device: str = "auto"  # cuda when present, else cpu
    mixed_precision: bool = True  # train in fp16 (CUDA) / bf16 (CPUs with bf16 units)
    max_batches: int | None = None  # per epoch, for quick runs
    schedule: str = "constant"
    warmup_steps: int = 0
    final_lr_fraction: float = 0.05
    prior_rate_scale: float = 30.0  # the route prior's weights learn at this × the rate
    # train only the route prior of a warm-started model; every other weight stays as it was
    prior_only: bool = False
    # the route prior's groups that learn; the others keep their weights
    prior_groups: tuple[str, ...] = PRIOR_GROUPS

    def __post_init__(self):
        if self.schedule not in SCHEDULES:
            raise ValueError(f"schedule {self.schedule!r}; allowed: {', '.join(SCHEDULES)}")
        if self.noise_scope not in NOISE_SCOPES:
            raise ValueError(
                f"noise_scope {self.noise_scope!r}; allowed: {', '.join(NOISE_SCOPES)}"
            )
        if not (self.learning_rate > 0 and self.batch_size >= 1 and self.epochs >= 1):
            raise ValueError("learning_rate must be > 0, batch_size and epochs >= 1")
        if self.warmup_steps < 0 or not 0 <= self.final_lr_fraction <= 1:
            raise ValueError("warmup_steps must be >= 0 and final_lr_fraction in 0..1")
        if self.position_noise < 0:
            raise ValueError(f"position_noise must be >= 0 units, got {self.position_noise}")
        if not self.prior_groups or set(self.prior_groups) - set(PRIOR_GROUPS):
            raise ValueError(
                f"prior_groups {','.join(self.prior_groups)!r}; allowed: one or more of "
                f"{', '.join(PRIOR_GROUPS)}"
            )
        weights = ("endgame_weight", "bait_weight", "follow_weight", "push_weight")
        for name in (*weights, "prior_rate_scale"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")

    def rate(self, step: int, total_steps: int) -> float:
        """The learning rate of optimizer step `step` (0-based) of `total_steps`."""
        if self.schedule == "constant":
            return self.learning_rate
        if step < self.warmup_steps:
            return self.learning_rate * (step + 1) / self.warmup_steps
        span = max(total_steps - self.warmup_steps, 1)
        progress = min((step - self.warmup_steps) / span, 1.0)
        floor = self.final_lr_fraction
        return self.learning_rate * (floor + (1 - floor) * 0.5 * (1 + math.cos(math.pi * progress)))


# The recipes `mlmove model train --recipe` offers: the SPEC's, and the one measured best for a
# 2-hour run on 2 CPU cores (see the model card for the sweep).
RECIPES = {
    "spec": (ModelConfig(), TrainConfig()),
    "cpu": (
        ModelConfig(layers=1, feed_forward=256),
        TrainConfig(learning_rate=1e-3, schedule="cosine", warmup_steps=500, epochs=6),
    ),
}


def describe(recipe: str) -> str:
    """A recipe's main settings in words (the command line's help)."""
    m, t = RECIPES[recipe]
    warm = f" after {t.warmup_steps} warm-up steps" if t.warmup_steps else ""
    return (
        f"{m.layers} layer(s), feed-forward {m.feed_forward}, {t.schedule} rate "
        f"{t.learning_rate:g}{warm}, {t.epochs} epochs"
    )
