"""IRMT-Net in PyTorch (Section V): network, losses, gradient heatmap, training, evaluation.

Importing this package imports torch; :mod:`predictor` itself stays torch-free.

- :mod:`predictor.net.model` — :class:`NetConfig`, :class:`IRMTNet` (backbone, three branches).
- :mod:`predictor.net.losses` — eqs. 3, 6, 7.
- :mod:`predictor.net.heatmap` — eq. 4, both variants of Table II.
- :mod:`predictor.net.data` — the torch ``Dataset`` over an ``irmt.dataset/1`` folder.
- :mod:`predictor.net.config` — the training configuration file.
- :mod:`predictor.net.checkpoint` — checkpoints that resume, and loading a trained model.
- :mod:`predictor.net.losslog` — the loss log and curves of a run.
- :mod:`predictor.net.train` — the training loop, DDP.
- :mod:`predictor.net.evaluate` — Tables II, III and V on a split.
- :mod:`predictor.net.infer` — image + command -> :class:`~predictor.prediction.Prediction`.
"""

from __future__ import annotations

from predictor.net.checkpoint import load_model
from predictor.net.config import RunConfig, TrainConfig, load_config
from predictor.net.heatmap import VARIANTS, gradient_heatmap
from predictor.net.losses import LossWeights, margin_loss, total_loss, trajectory_loss
from predictor.net.model import ConfigError, IRMTNet, NetConfig, NetError
from predictor.net.train import train

__all__ = [
    "VARIANTS",
    "ConfigError",
    "IRMTNet",
    "LossWeights",
    "NetConfig",
    "NetError",
    "RunConfig",
    "TrainConfig",
    "gradient_heatmap",
    "load_config",
    "load_model",
    "margin_loss",
    "total_loss",
    "train",
    "trajectory_loss",
]
