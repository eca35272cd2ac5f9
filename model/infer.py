"""Single-thread deployment: the model exported to ONNX Runtime, run on alive players only.

Dead players' tokens are masked as keys, so they cannot change anyone else's output; dropping
them before the query is therefore exact and makes a 4 v 3 query cheaper than 5 v 5.
"""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from .features import every_t_dead
from .movement import N_CLASSES, softmax
from .net import HORIZONS_MS, MovementModel


class _AliveOnly(nn.Module):
    """The exported graph: tokens of living players only, all attending to each other. The
    encoder is written out for this case (the same weights and arithmetic as
    nn.TransformerEncoderLayer, post-norm with ReLU): no mask, and with one head no head
    reshapes, which saves the graph a tenth of its time in transposes and reshapes."""

    def __init__(self, model: MovementModel):
        super().__init__()
        self.model = model

    def forward(self, tokens: torch.Tensor) -> torch.Tensor:
        m, c = self.model, self.model.config
        x = m.embed(tokens[0])[:, None, :] + m.times[None]  # (P, 3, W)
        x = x.reshape(-1, c.width)
        for layer in m.encoder.layers:
            x = layer.norm1(x + self._attend(layer.self_attn, x))
            x = layer.norm2(x + layer.linear2(torch.relu(layer.linear1(x))))
        logits = m.head(x).reshape(1, -1, len(HORIZONS_MS), N_CLASSES)
        return m.with_prior(logits, tokens, torch.ones(tokens.shape[:2], dtype=torch.bool))

    def _attend(self, attn: nn.MultiheadAttention, x: torch.Tensor) -> torch.Tensor:
        c = self.model.config
        q, k, v = nn.functional.linear(x, attn.in_proj_weight, attn.in_proj_bias).chunk(3, -1)
        if c.no_attention:  # each token attends to itself only: softmax of one score is 1
            return attn.out_proj(v)
        d = c.width // c.heads
        if c.heads > 1:
            q, k, v = (t.reshape(-1, c.heads, d).transpose(0, 1) for t in (q, k, v))
        w = torch.softmax(q @ k.transpose(-1, -2) / math.sqrt(d), dim=-1)
        out = w @ v
        if c.heads > 1:
            out = out.transpose(0, 1).reshape(-1, c.width)
        return attn.out_proj(out)


def export_onnx(model: MovementModel, path: Path | None = None) -> bytes:
    """ONNX bytes (also written to path if given) of one graph for any number of living
    players (a dynamic axis: every shape in the written-out encoder follows the input)."""
    width = model.config.input_width
    data = _export(
        _AliveOnly(model.eval()),
        {"tokens": torch.zeros(1, 10, width)},
        {"tokens": {1: "players"}, "logits": {1: "players"}},
    )
    if path is not None:
        Path(path).write_bytes(data)
    return data


class _Masked(nn.Module):
    """The full model with only tokens and alive as inputs (temperature is applied after)."""

    def __init__(self, model: MovementModel):
        super().__init__()
        self.model = model

    def forward(self, tokens: torch.Tensor, alive: torch.Tensor) -> torch.Tensor:
        return self.model(tokens, alive)


def export_onnx_batched(model: MovementModel) -> bytes:
    """ONNX bytes of the full model (dead players masked) with a dynamic batch of games."""
    width, games = model.config.input_width, {0: "games"}
    return _export(
        _Masked(model.eval()),
        {"tokens": torch.zeros(2, 10, width), "alive": torch.ones(2, 10, dtype=torch.bool)},
        {"tokens": games, "alive": games, "logits": games},
    )


def _export(module: nn.Module, inputs: dict[str, torch.Tensor], dynamic_axes: dict) -> bytes:
    buffer = io.BytesIO()
    with warnings.catch_warnings():  # the tracer's notes on shape checks it fixes as constants
        warnings.simplefilter("ignore", torch.jit.TracerWarning)
        torch.onnx.export(
            module,
            tuple(inputs.values()),
            buffer,
            input_names=list(inputs),
            output_names=["logits"],
            dynamic_axes=dynamic_axes,
            dynamo=False,
            opset_version=17,
        )
    return buffer.getvalue()


class FastPolicyModel:
    """ONNX Runtime on one thread; query(tokens (10, F), alive (10,)) → probabilities
    (10, 3, N_CLASSES), zeros for dead players. The session is made on construction, so the first
    query in a game costs no export."""

    def __init__(
        self,
        model: MovementModel,
        temperature: float = 1.0,
        endgame_temperature: float | None = None,
    ):
        self.model = model.eval()
        self.temperature = temperature
        self.endgame_temperature = endgame_temperature  # None: `temperature` there too
        self.session = self._new_session(export_onnx(self.model))
        self._batched = None  # the masked many-games graph, made on first use

    @staticmethod
    def _new_session(graph: bytes):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        return ort.InferenceSession(graph, options, providers=["CPUExecutionProvider"])

    def logits(self, tokens: np.ndarray) -> np.ndarray:
        """(1, k, F) living players' tokens → (1, k, 3, N_CLASSES) logits."""
        return self.session.run(None, {"tokens": np.ascontiguousarray(tokens, np.float32)})[0]

    def query_many(self, tokens: np.ndarray, alive: np.ndarray) -> np.ndarray:
        """Several games at once: tokens (G, 10, F), alive (G, 10) → (G, 10, 3, N_CLASSES),
        zeros for dead players. One call of the full model with dead players masked as keys
        (exact: no token attends across games or to the dead), for workers that run games in
        lockstep."""
        if self._batched is None:
            self._batched = self._new_session(export_onnx_batched(self.model))
        feed = {"tokens": np.ascontiguousarray(tokens, np.float32), "alive": alive.astype(bool)}
        divisor = self._temperatures(alive)[:, None, None, None]
        probs = softmax(self._batched.run(None, feed)[0] / divisor)
        return np.where(alive[..., None, None], probs, 0.0)

    def _temperatures(self, alive: np.ndarray) -> np.ndarray:
        """(G, 10) alive → (G,) each game's sampling temperature: endgame_temperature where
        every T is dead."""
        out = np.full(len(alive), self.temperature, dtype=np.float32)
        if self.endgame_temperature is not None:
            out[every_t_dead(alive)] = self.endgame_temperature
        return out

    def query(self, tokens: np.ndarray, alive: np.ndarray) -> np.ndarray:
        out = np.zeros((len(alive), 3, N_CLASSES), dtype=np.float32)
        live = np.flatnonzero(alive)
        if len(live):
            divisor = self._temperatures(alive[None])[0]
            out[live] = softmax(self.logits(tokens[None, live])[0] / divisor)
        return out


def model_flops(config, players: int) -> int:
    """Multiply-add FLOPs (×2) of one query: embedding, encoder layers and head."""
    d, ff, f = config.width, config.feed_forward, config.input_width
    tokens = 3 * players
    embed = 2 * players * (f * d + 2 * d * d)
    attention = 2 * tokens * 4 * d * d + 2 * 2 * tokens * tokens * d
    feed_forward = 2 * 2 * tokens * d * ff
    head = 2 * tokens * d * N_CLASSES
    return embed + config.layers * (attention + feed_forward) + head
