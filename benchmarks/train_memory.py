"""Peak memory and speed of one IRMT-Net training step, per option of the paper configuration.

The paper's network (ResNet-50 cut after stage 3, 448 px, T = 16 frames, trained end to end)
and the options of ``[model]`` / ``[train]`` that make it fit one GPU: a frozen backbone, one
trained from stage 3, the 224 px dilated layouts (stage 3 dilated: n = 28, d = 1024 as the
paper's features; the Hotspots code's ``dr50_n28``: stage 4, d = 2048, frozen), mixed precision
(bf16 / fp16 autocast), gradient accumulation (a batch of 2 in two micro-batches) and
channels-last. Each option runs alone in a fresh subprocess: one optimizer step (forward,
backward of eq. 7, Adam) on random inputs of the right shapes, so the peak is the step's own.

Peak memory on the CPU is the process's maximum resident set (``getrusage`` ``ru_maxrss``), and
"step" the part of it above the resident set before the step (model and optimizer built); on a
CUDA device it is ``torch.cuda.max_memory_allocated``. The device is printed. A last table times
the DataLoader decoding JPEG clips (as ``irmt data import`` stores them) with 0 and 2 workers.

    python benchmarks/train_memory.py                     # every option, batch 1, T = 16
    python benchmarks/train_memory.py --only paper,frozen --batch 2

Measured (2-core CPU shared with other jobs, torch 2.14 CPU, batch 1, T = 16, 2026-12-15):

    option         peak GB  step GB  step s  samples/s
    paper             7.05     6.12   101.9      0.010   ResNet-50 stage 3, 448 px, fp32
    frozen            1.69     0.76    43.4      0.023
    from-stage-3      2.53     1.60    54.4      0.018
    dilated-224       3.51     2.62    28.5      0.035   n = 28, d = 1024
    hotspots-224      2.79     1.57    25.1      0.040   n = 28, d = 2048, frozen
    bf16              4.52     3.60    70.2      0.014
    fp16                 -        -       -          -   not done after 1200 s (no fast CPU
                                                         fp16 convolutions; a GPU option)
    accumulate-2      7.61     6.65   148.7      0.013   batch 2 at about batch 1's peak
    channels-last     6.94     6.01    45.5      0.022

    DataLoader over 16-frame JPEG clips at 448 px: 1.02 samples/s (0 workers), 2.55 (2).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: option -> (NetConfig changes, TrainConfig changes, batch multiplier, description)
OPTIONS: dict[str, tuple[dict, dict, int, str]] = {
    "paper": ({}, {}, 1, "ResNet-50 stage 3, 448 px, end to end, fp32"),
    "frozen": ({"freeze_backbone": True}, {}, 1, "frozen backbone"),
    "from-stage-3": ({"train_from_stage": 3}, {}, 1, "stem, stages 1-2 frozen"),
    "dilated-224": ({"image_size": 224, "dilated": True}, {}, 1, "224 px dilated, n 28, d 1024"),
    "hotspots-224": (
        {"image_size": 224, "dilated": True, "stage": 4, "freeze_backbone": True},
        {},
        1,
        "224 px dr50_n28, d 2048, frozen",
    ),
    "bf16": ({}, {"precision": "bf16"}, 1, "autocast bf16"),
    "fp16": ({}, {"precision": "fp16"}, 1, "autocast fp16 + grad scaler"),
    "accumulate-2": ({}, {"accumulate": 2}, 2, "batch x2 in 2 micro-batches"),
    "channels-last": ({}, {"channels_last": True}, 1, "NHWC convolutions"),
}


def _rss_gb() -> float:
    with open("/proc/self/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e9


def run_one(name: str, batch: int, frames: int, threads: int) -> dict:
    import torch

    from predictor.net.model import IRMTNet, NetConfig
    from predictor.net.train import RunConfig, TrainConfig, _Dist, _step

    torch.set_num_threads(threads)
    net_changes, train_changes, mult, _ = OPTIONS[name]
    cuda = torch.cuda.is_available()
    device = torch.device("cuda" if cuda else "cpu")
    mc = NetConfig(frames=frames, **net_changes)
    b = batch * mult
    tc = TrainConfig(batch_size=b, device=device.type, **train_changes)
    config = RunConfig(model=mc, train=tc)
    torch.manual_seed(0)
    logging_off()
    model = IRMTNet(mc).to(device).train()
    if tc.channels_last:
        model.to(memory_format=torch.channels_last)
        model.backbone.channels_last = True
    optimizer = torch.optim.Adam([p for p in model.parameters() if p.requires_grad], lr=1e-4)
    scaler = torch.amp.GradScaler(device.type, enabled=tc.precision == "fp16")
    s = mc.image_size
    g = torch.Generator().manual_seed(0)
    x = {
        "frames": torch.rand(b, mc.frames, 3, s, s, generator=g),
        "positive": torch.rand(b, 3, s, s, generator=g),
        "negative": torch.rand(b, 3, s, s, generator=g),
        "motion": torch.arange(b) % mc.num_motions,
        "action": torch.arange(b) % mc.num_actions,
        "object": torch.arange(b) % mc.num_objects,
        "trajectory": torch.rand(b, mc.points, 3, generator=g) * 0.1,
    }
    before = _rss_gb()
    if cuda:
        torch.cuda.reset_peak_memory_stats()
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    optimizer.zero_grad(set_to_none=True)
    items = _step(model, x, config, device, scaler, _Dist())
    scaler.step(optimizer)
    scaler.update()
    if cuda:
        torch.cuda.synchronize()
    dt = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kB -> GB
    out = {
        "option": name,
        "device": torch.cuda.get_device_name(0) if cuda else f"cpu ({threads} threads)",
        "batch": b,
        "grid": mc.grid,
        "d": mc.feature_dim,
        "trainable_M": model.parameter_count() / 1e6,
        "peak_gb": peak,
        "step_gb": peak - before,
        "step_s": dt,
        "samples_s": b / dt,
        "loss": items["total"],
    }
    if cuda:
        out["peak_gb"] = torch.cuda.max_memory_allocated() / 1e9
        out["step_gb"] = out["peak_gb"]
    return out


def logging_off() -> None:
    import logging

    logging.getLogger("predictor.net.model").setLevel(logging.ERROR)


def loader_speed(workers_list: tuple[int, ...], clips: int, frames: int, size: int) -> list[dict]:
    """Samples/s of the training DataLoader over JPEG clips (256 x 456 EPIC-sized frames)."""
    import numpy as np
    from PIL import Image
    from torch.utils.data import DataLoader

    from predictor import dataset as ds
    from predictor.net.data import IRMTDataset

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        src = tmp_path / "src"
        src.mkdir()
        rng = np.random.default_rng(0)
        files = []
        for k in range(frames):
            arr = rng.integers(0, 255, (256, 456, 3), dtype=np.uint8)
            arr = (arr // 32 * 32).astype(np.uint8)
            path = src / f"f{k:02d}.jpg"
            Image.fromarray(arr).save(path, quality=90)
            files.append(path)
        data = tmp_path / "data"
        ds.create_dataset(data, image_size=(256, 456), frames=frames, objects=("drawer", "cup"))
        img = rng.integers(0, 255, (200, 200, 3), dtype=np.uint8)
        traj = np.zeros((31, 3))
        with ds.DatasetWriter(data) as w:
            for i in range(clips):
                w.add(
                    ds.Sample(
                        id=f"c{i}", split="train", action="open", object=("drawer", "cup")[i % 2],
                        motion="pull open",
                    ),
                    clip_files=files,
                    positive=img,
                    trajectory=traj,
                )  # fmt: skip
        dataset = IRMTDataset(data, "train", size, frames, cache=False)
        for _ in DataLoader(dataset, batch_size=2):  # warm the page cache first
            pass
        for workers in workers_list:
            loader = DataLoader(dataset, batch_size=2, num_workers=workers)
            t0 = time.perf_counter()
            n = sum(int(b["positive"].shape[0]) for b in loader)
            dt = time.perf_counter() - t0
            rows.append({"workers": workers, "samples": n, "s": dt, "samples_s": n / dt})
            del loader
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--only", default="", help="comma separated options (default: all)")
    p.add_argument("--batch", type=int, default=1, help="samples a step (x2 for accumulate-2)")
    p.add_argument("--frames", type=int, default=16, help="T")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--timeout", type=float, default=900.0, help="[s] per option")
    p.add_argument("--one", default="", help=argparse.SUPPRESS)
    p.add_argument("--no-loader", action="store_true", help="skip the JPEG DataLoader table")
    args = p.parse_args(argv)
    if args.one:
        print(json.dumps(run_one(args.one, args.batch, args.frames, args.threads)))
        return 0
    names = [n for n in args.only.split(",") if n] or list(OPTIONS)
    rows = []
    for name in names:
        if name not in OPTIONS:
            print(f"unknown option {name!r}; known: {list(OPTIONS)}", file=sys.stderr)
            return 2
        cmd = [sys.executable, __file__, "--one", name, "--batch", str(args.batch)]
        cmd += ["--frames", str(args.frames), "--threads", str(args.threads)]
        t0 = time.monotonic()
        try:
            res = subprocess.run(
                cmd, capture_output=True, text=True, check=False, timeout=args.timeout
            )
        except subprocess.TimeoutExpired:
            rows.append({"option": name, "error": f"not done after {args.timeout:.0f} s"})
            continue
        if res.returncode != 0:
            tail = (res.stderr.strip().splitlines() or [f"exit code {res.returncode}"])[-1]
            rows.append({"option": name, "error": tail})
        else:
            rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
        print(f"  {name}: done in {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    device = next((r["device"] for r in rows if "device" in r), "?")
    print(f"\nIRMT-Net, one training step per option, T = {args.frames}, device: {device}\n")
    head = ("option", "what", "batch", "n", "d", "trainable M", "peak GB", "step GB", "step s",
            "samples/s")  # fmt: skip
    print("  ".join(f"{h:>12}" if i > 1 else f"{h:<30}" for i, h in enumerate(head)))
    for r in rows:
        what = OPTIONS[r["option"]][3]
        if "error" in r:
            print(f"{r['option']:<30}  {what:<30}  error: {r['error']}")
            continue
        vals = (r["batch"], r["grid"], r["d"], f"{r['trainable_M']:.1f}", f"{r['peak_gb']:.2f}",
                f"{r['step_gb']:.2f}", f"{r['step_s']:.1f}", f"{r['samples_s']:.3f}")  # fmt: skip
        print(f"{r['option']:<30}  {what:<30}  " + "  ".join(f"{v:>12}" for v in vals))
    if not args.no_loader:
        print(
            f"\nDataLoader over JPEG clips ({args.frames} frames of 256 x 456 a clip, "
            "448 px input, batch 2):"
        )
        for r in loader_speed((0, 2), clips=8, frames=args.frames, size=448):
            print(
                f"  workers {r['workers']}: {r['samples']} samples in {r['s']:.2f} s = "
                f"{r['samples_s']:.2f} samples/s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
