"""Training IRMT-Net: config file, loop (eq. 7, Adam), loss log, checkpoints that resume, DDP.

The config file (TOML or JSON) has three sections, each optional, every key with a default::

    [model]   # NetConfig: backbone, stage, image_size, frames, ... (the paper's by default)
    [loss]    # LossWeights: action, margin, object, trajectory (λ of eq. 7), margin_value
    [train]   # TrainConfig: seed, epochs, batch_size, lr, ...

The paper's configuration on one GPU (``benchmarks/train_memory.py`` measures each option)::

    [model]
    freeze_backbone = true      # or train_from_stage = 3
    dilated = true              # with image_size = 224: n = 28 (the Hotspots layout)
    image_size = 224
    [train]
    device = "auto"             # CUDA when present
    precision = "bf16"          # or "fp16" (grad scaler), "fp32"
    accumulate = 8              # batch_size 64 in 8 micro-batches of 8
    channels_last = true
    num_workers = 4             # decode the PNG / JPEG clips in 4 processes
    cache = false               # (the cache lives in each worker otherwise)

Table III's baseline is ``model.trajectory_head = "lstm"``; Table VI's ablations are
``model.video_branch = false``, ``loss.margin = 0`` and ``loss.object = 0``.

The resolved configuration (every setting, with the class counts taken from the data set) is
written to ``<out>/config.json``.  The output folder also receives ``checkpoint.pt`` (latest
state: model, optimizer, RNG, position in the epoch, loss history), ``loss_log.csv`` (one row a
step, rewritten with each checkpoint) and ``loss_curves.png`` (drawn when training ends).
Calling :func:`train` again on the same folder resumes from ``checkpoint.pt``; a resumed run
ends with the same weights as an uninterrupted one.

Launched by ``torchrun`` (``WORLD_SIZE`` > 1 in the environment), training runs under
``DistributedDataParallel`` with the gloo back end: the batch is split over the processes
(``batch_size`` is the global batch), rank 0 writes the outputs, and every rank ends with the
same weights.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import logging
import math
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch import nn
from torch.utils.data import DataLoader, DistributedSampler

from predictor.atomic import atomic_write
from predictor.atomic import atomic_write_text as _atomic_write_text
from predictor.net.data import IRMTDataset, Labels
from predictor.net.losses import Losses, LossWeights, total_loss
from predictor.net.model import ConfigError, IRMTNet, NetConfig, NetError, check_setting_types

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_NAME",
    "LOG_COLUMNS",
    "Checkpoint",
    "RunConfig",
    "StepInfo",
    "TrainConfig",
    "TrainResult",
    "atomic_write_text",
    "load_checkpoint",
    "load_config",
    "load_model",
    "save_checkpoint",
    "train",
]

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    tomllib = None  # type: ignore[assignment]

log = logging.getLogger(__name__)

CHECKPOINT_FORMAT = "irmt-net-checkpoint/1"
CHECKPOINT_NAME = "checkpoint.pt"
PRECISIONS = ("fp32", "bf16", "fp16")
LOG_COLUMNS = (
    "step",
    "epoch",
    "time_s",
    "lr",
    "total",
    "action",
    "margin",
    "object",
    "trajectory",
)


@dataclass(frozen=True)
class TrainConfig:
    """The ``[train]`` settings.

    Attributes:
        seed: seeds initialisation, data order, dropout and substitute negatives.
        epochs: passes over the split.
        batch_size: global batch (64 in the paper); split over DDP processes.
        lr: Adam learning rate (1e-4).
        weight_decay: Adam weight decay.
        betas: Adam betas.
        split: data split to train on.
        max_steps: stop after this many optimizer steps (0: no limit).
        max_minutes: stop after this wall time [min] (0: no limit); the stop is agreed by all
            DDP ranks.
        checkpoint_every: write ``checkpoint.pt`` every this many epochs (and at the end).
        num_workers: DataLoader worker processes (0: load in the main process).
        threads: ``torch.set_num_threads`` (0: leave as is).
        cache: keep decoded images in memory.
        grad_clip: clip the gradient norm to this value (0: off).
        precision: ``"fp32"``, or mixed precision under ``torch.autocast``: ``"bf16"`` or
            ``"fp16"`` (with a gradient scaler).
        accumulate: split each batch into this many micro-batches whose gradients add up
            before the optimizer step (same step count and effective batch; the activations
            of one micro-batch at a time).
        channels_last: run the backbone's convolutions in NHWC memory order.
        device: ``"cpu"``, ``"cuda"``, ``"cuda:N"`` or ``"auto"`` (CUDA when present).
    """

    seed: int = 0
    epochs: int = 30
    batch_size: int = 64
    lr: float = 1e-4
    weight_decay: float = 0.0
    betas: tuple[float, float] = (0.9, 0.999)
    split: str = "train"
    max_steps: int = 0
    max_minutes: float = 0.0
    checkpoint_every: int = 1
    num_workers: int = 0
    threads: int = 0
    cache: bool = True
    grad_clip: float = 0.0
    precision: str = "fp32"
    accumulate: int = 1
    channels_last: bool = False
    device: str = "cpu"

    def __post_init__(self) -> None:
        object.__setattr__(self, "betas", tuple(float(b) for b in self.betas))
        for name in ("epochs", "batch_size", "checkpoint_every"):
            if getattr(self, name) < 1:
                raise ConfigError(f"train.{name} = {getattr(self, name)} must be >= 1")
        for name in ("max_steps", "num_workers", "threads"):
            if getattr(self, name) < 0:
                raise ConfigError(f"train.{name} = {getattr(self, name)} must be >= 0")
        if not self.lr > 0:
            raise ConfigError(f"train.lr = {self.lr} must be > 0")
        for name in ("weight_decay", "max_minutes", "grad_clip"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"train.{name} = {getattr(self, name)} must be >= 0")
        if len(self.betas) != 2 or not all(0.0 <= b < 1.0 for b in self.betas):
            raise ConfigError(f"train.betas = {list(self.betas)} must be two values in [0, 1)")
        if self.precision not in PRECISIONS:
            raise ConfigError(
                f"train.precision = {self.precision!r}; use one of {list(PRECISIONS)}"
            )
        if self.accumulate < 1:
            raise ConfigError(f"train.accumulate = {self.accumulate} must be >= 1")
        if not (self.device in ("cpu", "cuda", "auto") or self.device.startswith("cuda:")):
            raise ConfigError(
                f"train.device = {self.device!r}; use 'cpu', 'cuda', 'cuda:N' or 'auto'"
            )

    def torch_device(self) -> torch.device:
        """The device to train on (``"auto"``: CUDA when present, else the CPU)."""
        if self.device == "auto":
            return torch.device("cuda" if torch.cuda.is_available() else "cpu")
        if self.device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError(f"train.device = {self.device!r} but no CUDA device is present")
        return torch.device(self.device)


@dataclass(frozen=True)
class RunConfig:
    """A whole configuration file: ``model``, ``loss`` and ``train`` sections."""

    model: NetConfig = field(default_factory=NetConfig)
    loss: LossWeights = field(default_factory=LossWeights)
    train: TrainConfig = field(default_factory=TrainConfig)

    def to_dict(self) -> dict[str, Any]:
        """Every setting, JSON-able."""
        t = asdict(self.train)
        t["betas"] = list(self.train.betas)
        return {"model": self.model.to_dict(), "loss": self.loss.to_dict(), "train": t}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Build from nested dicts; unknown sections or keys raise :class:`ConfigError`."""
        unknown = sorted(set(data) - {"model", "loss", "train"})
        if unknown:
            raise ConfigError(f"unknown config sections {unknown}; use [model], [loss], [train]")
        return cls(
            model=NetConfig.from_dict(dict(data.get("model", {}))),
            loss=_build(LossWeights, data.get("loss", {}), "loss"),
            train=_build(TrainConfig, data.get("train", {}), "train"),
        )


def _build(cls: type, data: dict[str, Any], section: str) -> Any:
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"unknown [{section}] settings {unknown}; known: {sorted(known)}")
    check_setting_types(cls, data, section)
    return cls(**data)


def load_config(path: str | Path | None) -> RunConfig:
    """Read a ``.toml`` or ``.json`` config file (``None``: all defaults)."""
    if path is None:
        return RunConfig()
    path = Path(path)
    if path.suffix.lower() not in (".toml", ".json"):
        raise ConfigError(f"config file {path} must end in .toml or .json")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"config file {path} cannot be read ({exc})") from exc
    if path.suffix.lower() == ".toml" and tomllib is None:
        raise ConfigError(f"reading {path} needs Python >= 3.11 (tomllib); give a .json config")
    try:
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(raw.decode("utf-8"))
        else:
            data = json.loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:  # TOMLDecodeError, JSONDecodeError
        raise ConfigError(f"config file {path} does not parse ({exc})") from exc
    return RunConfig.from_dict(data)


# -- checkpoints -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: configuration, vocabulary, states and progress."""

    config: RunConfig
    vocab: Labels
    model_state: dict[str, torch.Tensor]
    optimizer_state: dict[str, Any] | None
    epoch: int
    batch_in_epoch: int
    step: int
    elapsed_s: float
    rng_state: torch.Tensor | None
    history: list[dict[str, float]]


def _atomic_save(obj: Any, path: Path) -> None:
    atomic_write(Path(path), lambda tmp: torch.save(obj, tmp))


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file whole or not at all (temp file in the same folder + ``os.replace``)."""
    _atomic_write_text(path, text)


def save_checkpoint(
    path: str | Path,
    model: IRMTNet,
    config: RunConfig,
    vocab: Labels,
    *,
    optimizer: torch.optim.Optimizer | None = None,
    epoch: int = 0,
    batch_in_epoch: int = 0,
    step: int = 0,
    elapsed_s: float = 0.0,
    history: list[dict[str, float]] | None = None,
) -> Path:
    """Write a checkpoint atomically (temp file + ``os.replace``); return its path."""
    path = Path(path)
    _atomic_save(
        {
            "format": CHECKPOINT_FORMAT,
            "config": config.to_dict(),
            "vocab": vocab.to_dict(),
            "model": model.state_dict(),
            "optimizer": None if optimizer is None else optimizer.state_dict(),
            "epoch": int(epoch),
            "batch_in_epoch": int(batch_in_epoch),
            "step": int(step),
            "elapsed_s": float(elapsed_s),
            "rng": torch.get_rng_state(),
            "history": list(history or []),
        },
        path,
    )
    return path


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint written by :func:`save_checkpoint` (tensors only, no pickled code).

    A file that is not one, or one whose parts are missing or of the wrong type, raises
    :class:`NetError` naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise NetError(f"checkpoint {path} not found; give the checkpoint.pt that irmt train wrote")
    try:
        raw = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for a bad file
        raise NetError(
            f"checkpoint {path} cannot be read ({type(exc).__name__}: {exc}); it is damaged or"
            " not a checkpoint.pt of irmt train"
        ) from exc
    if not isinstance(raw, dict) or raw.get("format") != CHECKPOINT_FORMAT:
        raise NetError(f"{path} is not an IRMT-Net checkpoint (format {CHECKPOINT_FORMAT})")
    damaged = f"checkpoint {path} is damaged"
    for key in ("config", "vocab", "model"):
        if not isinstance(raw.get(key), dict):
            raise NetError(
                f"{damaged}: its {key!r} is {type(raw.get(key)).__name__}, not a mapping;"
                " train again (irmt train) or use another checkpoint"
            )
    try:
        config = RunConfig.from_dict(raw["config"])
        vocab = Labels.from_dict(raw["vocab"])
        return Checkpoint(
            config=config,
            vocab=vocab,
            model_state=raw["model"],
            optimizer_state=raw.get("optimizer"),
            epoch=int(raw["epoch"]),
            batch_in_epoch=int(raw["batch_in_epoch"]),
            step=int(raw["step"]),
            elapsed_s=float(raw.get("elapsed_s", 0.0)),
            rng_state=raw.get("rng"),
            history=list(raw.get("history", [])),
        )
    except NetError as exc:  # ConfigError: a setting of its stored configuration
        raise NetError(f"{damaged}: its configuration: {exc}") from exc
    except (KeyError, TypeError, ValueError) as exc:
        what = f"no {exc}" if isinstance(exc, KeyError) else f"{type(exc).__name__}: {exc}"
        raise NetError(
            f"{damaged} ({what}); train again (irmt train) or use another checkpoint"
        ) from exc


def load_model(path: str | Path) -> tuple[IRMTNet, Labels, RunConfig]:
    """The network of a checkpoint in eval mode, its vocabulary and configuration.

    The backbone is built without loading ``backbone_weights`` (the checkpoint holds them).
    Weights that do not fit the stored configuration, or that hold NaN or inf (a diverged
    training), raise :class:`NetError` naming the file.
    """
    ckpt = load_checkpoint(path)
    model = _quiet_model(ckpt.config.model)
    try:
        model.load_state_dict(ckpt.model_state)
    except (RuntimeError, TypeError, AttributeError) as exc:
        first = str(exc).strip().splitlines()
        detail = " ".join(line.strip() for line in first[:3])
        raise NetError(
            f"checkpoint {path}: its weights do not fit its model configuration ({detail});"
            " train again (irmt train) or use another checkpoint"
        ) from exc
    bad = [
        name
        for name, t in model.state_dict().items()
        if t.is_floating_point() and not bool(torch.isfinite(t).all())
    ]
    if bad:
        raise NetError(
            f"checkpoint {path}: {len(bad)} weight tensor(s) hold NaN or inf ({bad[0]}, ...):"
            " the training diverged; train again with a lower learning rate"
        )
    model.eval()
    return model, ckpt.vocab, ckpt.config


def _quiet_model(config: NetConfig) -> IRMTNet:
    """Build a network whose weights are about to be overwritten (no random-init warning)."""
    backbone_log = logging.getLogger("predictor.net.model")
    level = backbone_log.level
    backbone_log.setLevel(logging.ERROR)
    try:
        return IRMTNet(config.with_(backbone_weights=""))
    finally:
        backbone_log.setLevel(level)


# -- the loop --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StepInfo:
    """What the progress callback receives after each optimizer step."""

    step: int
    total_steps: int
    epoch: int
    losses: dict[str, float]
    elapsed_s: float


@dataclass(frozen=True)
class TrainResult:
    """The outcome of :func:`train`.

    Attributes:
        model: the trained network (unwrapped from DDP, eval mode).
        config: the resolved configuration.
        vocab: label names of the class outputs.
        history: one dict a step, keys :data:`LOG_COLUMNS`.
        checkpoint: path of ``checkpoint.pt`` (``None`` on ranks other than 0).
        steps: optimizer steps taken in total (including resumed ones).
        elapsed_s: training wall time [s] in total.
        stopped_by: ``"epochs"``, ``"max_steps"`` or ``"max_minutes"``.
    """

    model: IRMTNet
    config: RunConfig
    vocab: Labels
    history: list[dict[str, float]]
    checkpoint: Path | None
    steps: int
    elapsed_s: float
    stopped_by: str


@dataclass
class _Dist:
    world: int = 1
    rank: int = 0
    created: bool = False

    @property
    def active(self) -> bool:
        return self.world > 1


def _init_distributed() -> _Dist:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return _Dist()
    if dist.is_initialized():
        return _Dist(dist.get_world_size(), dist.get_rank(), False)
    dist.init_process_group(backend="gloo")
    log.info("DDP: rank %d of %d (gloo)", dist.get_rank(), dist.get_world_size())
    return _Dist(dist.get_world_size(), dist.get_rank(), True)


def _sync_buffers(model: nn.Module, ddp: _Dist) -> None:
    """Average the floating buffers (BatchNorm running statistics) over the DDP ranks.

    DDP broadcasts rank 0's buffers at each forward, but the last forward updates each rank's
    statistics with its own batch; averaging makes every rank end with the same weights.
    """
    if not ddp.active:
        return
    with torch.no_grad():
        for buf in model.buffers():
            if buf.is_floating_point():
                dist.all_reduce(buf)
                buf.div_(ddp.world)


def _batches(
    dataset: IRMTDataset,
    sampler: DistributedSampler,
    per_rank: int,
    skip: int,
    workers: int,
    pin: bool = False,
) -> Iterator[dict[str, torch.Tensor]]:
    """The rank's batches from position ``skip``; ``workers`` processes decode the PNG / JPEG
    frames and images in parallel (``pin``: page-locked memory for a CUDA device)."""
    indices = list(sampler)[skip * per_rank :]
    loader = DataLoader(
        torch.utils.data.Subset(dataset, indices),
        batch_size=per_rank,
        shuffle=False,
        num_workers=workers,
        pin_memory=pin,
        drop_last=False,
        # a generator of its own, so that creating the iterator leaves torch's RNG alone
        generator=torch.Generator().manual_seed(0),
    )
    yield from loader


def _micro_batches(batch: dict[str, torch.Tensor], parts: int) -> list[dict[str, torch.Tensor]]:
    n = int(batch["positive"].shape[0])
    parts = max(1, min(parts, n))
    bounds = np.linspace(0, n, parts + 1).round().astype(int)
    return [{k: v[a:b] for k, v in batch.items()} for a, b in itertools.pairwise(bounds)]


def _step(
    net: nn.Module,
    batch: dict[str, torch.Tensor],
    config: RunConfig,
    device: torch.device,
    scaler: Any,
    ddp: _Dist,
) -> dict[str, float]:
    """Forward and backward of one batch (in ``train.accumulate`` micro-batches, under
    autocast for bf16 / fp16); returns the loss terms of the whole batch. The gradients are
    left in the parameters (scaled when fp16)."""
    import contextlib

    tc, mc = config.train, config.model
    dtype = {"bf16": torch.bfloat16, "fp16": torch.float16}.get(tc.precision)
    use_negative = mc.video_branch and config.loss.margin != 0.0
    chunks = _micro_batches(batch, tc.accumulate)
    n = float(batch["positive"].shape[0])
    sums = dict.fromkeys(LOG_COLUMNS[4:], 0.0)
    for k, chunk in enumerate(chunks):
        chunk = {key: v.to(device, non_blocking=True) for key, v in chunk.items()}
        weight = chunk["positive"].shape[0] / n
        last = k == len(chunks) - 1
        sync = net.no_sync() if ddp.active and not last else contextlib.nullcontext()
        autocast = (
            torch.autocast(device.type, dtype=dtype)
            if dtype is not None
            else contextlib.nullcontext()
        )
        with sync:
            with autocast:
                output = net(
                    chunk["frames"] if mc.video_branch else None,
                    chunk["positive"],
                    chunk["motion"],
                    chunk["negative"] if use_negative else None,
                )
                losses: Losses = total_loss(
                    output, chunk["action"], chunk["object"], chunk["trajectory"], config.loss
                )
            scaler.scale(losses.total * weight).backward()
        for key, value in losses.items().items():
            sums[key] += weight * value
    return sums


def _write_log(out: Path, history: list[dict[str, float]]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(LOG_COLUMNS), lineterminator="\n")
    writer.writeheader()
    for row in history:
        writer.writerow({k: row.get(k, "") for k in LOG_COLUMNS})
    atomic_write_text(out / "loss_log.csv", buf.getvalue())


def _plot_curves(path: Path, history: list[dict[str, float]]) -> None:
    if not history:
        return
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    steps = np.array([r["step"] for r in history])
    window = max(1, len(history) // 50)
    for key in ("total", "action", "margin", "object", "trajectory"):
        values = np.array([r[key] for r in history], dtype=float)
        if window > 1:
            kernel = np.ones(window) / window
            values = np.convolve(values, kernel, mode="valid")
            xs = steps[window - 1 :]
        else:
            xs = steps
        label = f"{key} (×10 in total)" if key == "trajectory" else key
        ax.plot(xs, values, label=label, lw=1.2 if key == "total" else 0.9)
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    ax.set_yscale("log")
    ax.set_title("IRMT-Net training losses (eq. 7)" + (f", mean of {window}" if window > 1 else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    atomic_write(Path(path), lambda tmp: fig.savefig(tmp, format="png"))


def train(
    data: str | Path,
    out: str | Path,
    config: RunConfig | None = None,
    *,
    resume: bool = True,
    on_step: Callable[[StepInfo], None] | None = None,
) -> TrainResult:
    """Train IRMT-Net on the ``config.train.split`` split of a data set folder.

    Args:
        data: an ``irmt.dataset/1`` folder.
        out: output folder (created); holds config.json, checkpoint.pt, loss_log.csv/png.
        config: the settings (default: all defaults). ``model.num_actions`` / ``num_objects`` /
            ``num_motions`` are replaced by the data set's vocabulary sizes.
        resume: continue from ``<out>/checkpoint.pt`` when it exists (its model settings must
            equal this config's); otherwise start afresh and overwrite.
        on_step: called after each optimizer step on rank 0 (progress bars).

    Torch's global RNG is seeded from ``config.train.seed`` inside and restored on return.
    """
    config = config or RunConfig()
    out = Path(out)
    tc = config.train
    if tc.threads:
        torch.set_num_threads(tc.threads)
    ddp = _init_distributed()
    try:
        with torch.random.fork_rng(devices=[]):
            return _train(Path(data), out, config, resume, on_step, ddp)
    finally:
        if ddp.created:
            dist.destroy_process_group()


def _train(
    data: Path,
    out: Path,
    config: RunConfig,
    resume: bool,
    on_step: Callable[[StepInfo], None] | None,
    ddp: _Dist,
) -> TrainResult:
    tc = config.train
    mc = config.model
    torch.manual_seed(tc.seed)
    dataset = IRMTDataset(data, tc.split, mc.image_size, mc.frames, seed=tc.seed, cache=tc.cache)
    vocab = dataset.vocab
    mc = mc.with_(
        num_actions=len(vocab.actions),
        num_objects=len(vocab.objects),
        num_motions=len(vocab.motions),
    )
    config = replace(config, model=mc)
    ckpt_path = out / CHECKPOINT_NAME
    ckpt = load_checkpoint(ckpt_path) if resume and ckpt_path.is_file() else None
    if ckpt is not None:
        if ckpt.config.model.with_(backbone_weights="") != mc.with_(backbone_weights=""):
            raise ConfigError(
                f"{ckpt_path} was trained with other [model] settings; use another --out folder "
                "or the same config (or delete the checkpoint to start afresh)"
            )
        if ckpt.vocab != vocab:
            raise ConfigError(f"{ckpt_path} was trained on another vocabulary than {data}")
        model = _quiet_model(mc)
        model.load_state_dict(ckpt.model_state)
    else:
        model = IRMTNet(mc)
    device = tc.torch_device()
    model.to(device)
    if tc.channels_last:
        model.to(memory_format=torch.channels_last)
        model.backbone.channels_last = True
    scaler = torch.amp.GradScaler(device.type, enabled=tc.precision == "fp16")
    optimizer = torch.optim.Adam(
        [p for p in model.parameters() if p.requires_grad],
        lr=tc.lr,
        betas=tc.betas,
        weight_decay=tc.weight_decay,
    )
    epoch, skip, step, elapsed0 = 0, 0, 0, 0.0
    history: list[dict[str, float]] = []
    if ckpt is not None:
        if ckpt.optimizer_state is not None:
            optimizer.load_state_dict(ckpt.optimizer_state)
        epoch, skip, step, elapsed0 = ckpt.epoch, ckpt.batch_in_epoch, ckpt.step, ckpt.elapsed_s
        history = ckpt.history
        if ckpt.rng_state is not None:
            torch.set_rng_state(ckpt.rng_state)
        log.info("resuming %s at epoch %d, step %d", ckpt_path, epoch, step)
    if ddp.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "config.json", json.dumps(config.to_dict(), indent=2) + "\n")
    net: nn.Module = model
    if ddp.active:
        net = nn.parallel.DistributedDataParallel(model)
    per_rank = max(1, tc.batch_size // ddp.world)
    sampler = DistributedSampler(
        dataset, num_replicas=ddp.world, rank=ddp.rank, shuffle=True, seed=tc.seed
    )
    batches_per_epoch = math.ceil(len(sampler) / per_rank)
    total_steps = tc.epochs * batches_per_epoch
    if tc.max_steps:
        total_steps = min(total_steps, tc.max_steps)
    t0 = time.monotonic() - elapsed0
    stopped_by = "epochs"

    def checkpoint(e: int, b: int) -> None:
        _sync_buffers(model, ddp)
        if ddp.rank != 0:
            return
        save_checkpoint(
            ckpt_path,
            model,
            config,
            vocab,
            optimizer=optimizer,
            epoch=e,
            batch_in_epoch=b,
            step=step,
            elapsed_s=time.monotonic() - t0,
            history=history,
        )
        _write_log(out, history)

    def should_stop() -> str:
        reason = ""
        if tc.max_steps and step >= tc.max_steps:
            reason = "max_steps"
        elif tc.max_minutes and time.monotonic() - t0 >= 60.0 * tc.max_minutes:
            reason = "max_minutes"
        if ddp.active:  # every rank must stop at the same step
            flag = torch.tensor([0 if not reason else (1 if reason == "max_steps" else 2)])
            dist.all_reduce(flag, op=dist.ReduceOp.MAX)
            reason = ("", "max_steps", "max_minutes")[int(flag)]
        return reason

    net.train()
    stopped = should_stop() if step else ""
    while not stopped and epoch < tc.epochs:
        sampler.set_epoch(epoch)
        b = skip
        pin = device.type == "cuda"
        for batch in _batches(dataset, sampler, per_rank, skip, tc.num_workers, pin):
            optimizer.zero_grad(set_to_none=True)
            items = _step(net, batch, config, device, scaler, ddp)
            if tc.grad_clip:
                scaler.unscale_(optimizer)
                nn.utils.clip_grad_norm_(model.parameters(), tc.grad_clip)
            scaler.step(optimizer)
            scaler.update()
            step += 1
            b += 1
            if ddp.active:
                vec = torch.tensor([items[k] for k in LOG_COLUMNS[4:]], dtype=torch.float64)
                dist.all_reduce(vec)
                items = dict(zip(LOG_COLUMNS[4:], (vec / ddp.world).tolist(), strict=True))
            elapsed = time.monotonic() - t0
            history.append({"step": step, "epoch": epoch, "time_s": elapsed, "lr": tc.lr, **items})
            if on_step is not None and ddp.rank == 0:
                on_step(StepInfo(step, total_steps, epoch, items, elapsed))
            stopped = should_stop()
            if stopped:
                break
        skip = 0
        if stopped and b < batches_per_epoch:  # stopped inside the epoch: resume from here
            checkpoint(epoch, b)
            break
        epoch += 1
        if epoch % tc.checkpoint_every == 0 or epoch == tc.epochs or stopped:
            checkpoint(epoch, 0)
    if stopped:
        stopped_by = stopped
    _sync_buffers(model, ddp)
    if device.type != "cpu":
        model.to("cpu")
    if ddp.rank == 0:
        _plot_curves(out / "loss_curves.png", history)
    model.eval()
    return TrainResult(
        model=model,
        config=config,
        vocab=vocab,
        history=history,
        checkpoint=ckpt_path if ddp.rank == 0 else None,
        steps=step,
        elapsed_s=time.monotonic() - t0,
        stopped_by=stopped_by,
    )
