"""A checkpoint of an untrained model, for tests that need a model of some configuration."""

from pathlib import Path

import torch

from model.config import ModelConfig
from model.net import MovementModel
from model.train import save_checkpoint


def random_checkpoint(path: Path, config: ModelConfig) -> Path:
    """Save an untrained model of this configuration at path; return path."""
    model = MovementModel(config)
    save_checkpoint(path, model, torch.optim.Adam(model.parameters()), [])
    return path
