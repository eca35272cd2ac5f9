"""The MLMove movement model (SPEC.md §5): player tokens → per-player movement distributions
for t, t + 125 ms and t + 250 ms.

tokens (B, 10, F) → 3-layer LeakyReLU embedding to `width` → each player's embedding
replicated over the 3 horizons plus a sinusoidal encoding of their timestamps (30 tokens) →
transformer encoder with dead players masked as keys (every token still attends to itself) →
N_CLASSES logits per token (model.movement), plus with route_prior the RoutePrior's bonuses.
No per-player position embedding, so the model is equivariant to reordering players.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from model.config import PRIOR_GROUPS, ModelConfig
from model.features import IDX_TEAM
from model.movement import HEADINGS, N_CLASSES, N_DIRECTIONS, encode
from model.route import ROUTE_WIDTH

HORIZONS_MS = (0.0, 125.0, 250.0)


def time_encoding(width: int) -> torch.Tensor:
    """(3, width) sinusoidal encoding of the horizons' timestamps in seconds."""
    t = torch.tensor(HORIZONS_MS) / 1000.0
    i = torch.arange(width // 2, dtype=torch.float32)
    freq = torch.exp(-math.log(1000.0) * 2 * i / width) * 2 * math.pi
    angles = t[:, None] * freq[None, :] * 10.0
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1)


class MovementModel(nn.Module):
    def __init__(self, config: ModelConfig | None = None):
        super().__init__()
        self.config = config or ModelConfig()
        c = self.config
        self.embed = nn.Sequential(
            nn.Linear(c.input_width, c.width),
            nn.LeakyReLU(),
            nn.Linear(c.width, c.width),
            nn.LeakyReLU(),
            nn.Linear(c.width, c.width),
        )
        self.register_buffer("times", time_encoding(c.width), persistent=False)
        layer = nn.TransformerEncoderLayer(
            c.width, c.heads, c.feed_forward, dropout=c.dropout, batch_first=True
        )
        self.encoder = nn.TransformerEncoder(layer, c.layers, enable_nested_tensor=False)
        self.head = nn.Linear(c.width, N_CLASSES)
        self.route_prior = RoutePrior(c.prior_groups) if c.route_prior else None
        # the defuse flag's input column, which splits the prior's endgame group
        self.defusing_column = c.flag_column("defusing") if c.prior_defusing else None

    def forward(
        self, tokens: torch.Tensor, alive: torch.Tensor, temperature: float = 1.0
    ) -> torch.Tensor:
        """tokens (B, P, F or 2F with history), alive (B, P) bool → logits (B, P, 3, N_CLASSES)."""
        b, p, _ = tokens.shape
        h = len(HORIZONS_MS)
        x = self.embed(tokens)[:, :, None, :] + self.times[None, None]  # (B, P, 3, W)
        x = x.reshape(b, p * h, -1)
        x = self.encoder(x, mask=self._attention_mask(alive, h))
        return (
            self.with_prior(self.head(x).reshape(b, p, h, N_CLASSES), tokens, alive) / temperature
        )

    def with_prior(self, logits: torch.Tensor, tokens: torch.Tensor, alive: torch.Tensor):
        """logits (B, P, 3, N_CLASSES) plus the route prior's bonuses where there is one."""
        if self.route_prior is None:
            return logits
        is_t = tokens[..., IDX_TEAM] > 0.5
        defusing = None
        if self.defusing_column is not None:
            defusing = tokens[..., self.defusing_column] > 0.5
        bonus = self.route_prior(tokens[..., -ROUTE_WIDTH:], is_t, alive, defusing)
        return logits + bonus.reshape(logits.shape)

    def _attention_mask(self, alive: torch.Tensor, h: int) -> torch.Tensor:
        """(B × heads, L, L) True where attention is blocked: keys of dead players (or every
        other token under no_attention), never a token's own key."""
        b, p = alive.shape
        n = p * h
        key_dead = ~alive.repeat_interleave(h, dim=1)  # (B, L)
        blocked = key_dead[:, None, :].expand(b, n, n)
        if self.config.no_attention:
            blocked = torch.ones_like(blocked)
        idx = torch.arange(n, device=alive.device)
        eye = idx[:, None] == idx[None, :]
        blocked = blocked & ~eye  # out of place, so the graph exports to ONNX
        return blocked.repeat_interleave(self.config.heads, dim=0)


class RoutePrior(nn.Module):
    """Logit bonuses read straight off the way to the bomb (model.route; ModelConfig.route_prior).
    The demonstrator's moving labels head in the route's direction bin 53-77% of the time, but
    the transformer's answers spread over the neighbouring bins: a linear read of a unit
    vector is broadly tuned, and near the bomb its top-1 was 0.17 where the route bin alone
    gets 0.77 (MODEL_CARD, session 42). So the route's direction is tuned to the 16 movement
    directions (1 on a direction, 0 from the neighbouring one on), in groups (T; CT while a T
    lives; CT after the last T), and mapped linearly to each horizon's logits, from zero.
    With ct_defusing the last group splits on whether a living CT defuses: beside a defuser
    the demonstrator's CTs stand half the time, otherwise they walk onto the bomb (MODEL_CARD,
    session 48), and one bonus for both is too weak for the second."""

    def __init__(self, groups: tuple[str, ...] = PRIOR_GROUPS[:-1]):
        super().__init__()
        headings = HEADINGS[[encode(d) for d in range(N_DIRECTIONS)]]
        self.register_buffer("headings", torch.tensor(headings, dtype=torch.float32), False)
        self.neighbour = math.cos(2 * math.pi / N_DIRECTIONS)
        self.groups = groups
        outputs = len(HORIZONS_MS) * N_CLASSES
        self.linear = nn.Linear(len(groups) * N_DIRECTIONS, outputs, bias=False)
        nn.init.zeros_(self.linear.weight)

    def forward(
        self,
        route: torch.Tensor,
        is_t: torch.Tensor,
        alive: torch.Tensor,
        defusing: torch.Tensor | None = None,
    ):
        """route (B, P, 2), is_t and alive (B, P) bool, with a ct_defusing group defusing
        (B, P) bool → (B, P, 3 × N_CLASSES)."""
        tuned = torch.relu(route @ self.headings.T - self.neighbour) / (1 - self.neighbour)
        t = is_t.float()
        t_alive = (alive.float() * t).amax(dim=1, keepdim=True)
        endgame = (1 - t) * (1 - t_alive)
        groups = [t, (1 - t) * t_alive, endgame]
        if defusing is not None:  # the endgame group splits on whether a living CT defuses
            someone = (defusing.float() * alive.float() * (1 - t)).amax(dim=1, keepdim=True)
            groups[2:] = [endgame * (1 - someone), endgame * someone]
        weights = torch.stack(groups, dim=-1)
        return self.linear((weights[..., :, None] * tuned[..., None, :]).flatten(-2))

    def learn_only(self, names: tuple[str, ...]) -> None:
        """Let training move only these groups' weights (PRIOR_GROUPS): the others' gradient
        is zero, so Adam leaves them as they are (at zero when the prior was just added)."""
        keep = torch.tensor([g in names for g in self.groups]).repeat_interleave(N_DIRECTIONS)
        self.linear.weight.register_hook(lambda grad: grad * keep.to(grad))


def masked_cross_entropy(
    logits: torch.Tensor, labels: torch.Tensor, weights: torch.Tensor | None = None
) -> torch.Tensor:
    """Mean cross-entropy over labelled (player, horizon) entries; labels -1 are ignored.
    weights (B,) or (B, players): each sample's (player's) entries count that many times in
    the mean."""
    logits, flat_labels = logits.reshape(-1, N_CLASSES), labels.reshape(-1)
    if weights is None:
        return nn.functional.cross_entropy(logits, flat_labels, ignore_index=-1)
    flat = nn.functional.cross_entropy(logits, flat_labels, ignore_index=-1, reduction="none")
    weights = weights.reshape(*weights.shape, *[1] * (labels.dim() - weights.dim()))
    per_entry = (labels >= 0) * weights
    return (flat * per_entry.reshape(-1)).sum() / per_entry.sum().clamp_min(1e-12)
