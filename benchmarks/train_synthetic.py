"""Train a small IRMT-Net on a seeded synthetic data set on the CPU and score it (Tables II/III/V).

A small configuration (ResNet-18 cut after stage 3, 96 px, T = 4)
trained for at most ``--minutes`` (15) on this 2-core CPU, scored on the held-out split against
the center-bias baseline (Table II, KLD / SIM / AUC-J) and the per-motion mean trajectory
(Table III / V, RMS_p). Both scoring protocols are printed: ``mit`` (the saliency benchmark's
reference metrics at the image resolution) and ``hotspots`` (the Hotspots evaluation code that
scored Table II's Hotspot and HAG-Net rows).

    python benchmarks/train_synthetic.py                 # ~15 min training + a few min data/eval
    python benchmarks/train_synthetic.py --minutes 2 --samples 600    # a quick look

The data set is generated once into ``--work`` (default ``/tmp/irmt-bench``) and reused when its
seed and size match; training resumes from ``--work/run/checkpoint.pt`` unless ``--fresh``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _ensure_data(folder: Path, samples: int, seed: int, size: int, frames: int) -> float:
    from predictor.dataset import load_info
    from predictor.synthetic import generate_dataset

    want = {"seed": seed, "samples": samples, "size": size, "frames": frames}
    stamp = folder / "bench.json"
    if stamp.is_file() and json.loads(stamp.read_text()) == want:
        return 0.0
    if folder.exists():
        shutil.rmtree(folder)
    t0 = time.monotonic()
    generate_dataset(folder, samples, seed=seed, image_size=(size, size), frames=frames)
    load_info(folder)
    stamp.write_text(json.dumps(want))
    return time.monotonic() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--work", type=Path, default=Path("/tmp/irmt-bench"))
    p.add_argument("--minutes", type=float, default=15.0, help="training wall-time budget")
    p.add_argument("--samples", type=int, default=3000, help="synthetic samples (20%% test)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--size", type=int, default=96, help="image side [px] (multiple of 16)")
    p.add_argument("--frames", type=int, default=4, help="T")
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--epochs", type=int, default=1000, help="upper bound; time stops first")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--fresh", action="store_true", help="discard an earlier run's checkpoint")
    args = p.parse_args(argv)

    import torch

    torch.set_num_threads(args.threads)
    from predictor.net.evaluate import evaluate
    from predictor.net.model import NetConfig
    from predictor.net.train import RunConfig, TrainConfig, train

    data = args.work / "data"
    run = args.work / "run"
    gen_s = _ensure_data(data, args.samples, args.seed, args.size, args.frames)
    if args.fresh and run.exists():
        shutil.rmtree(run)
    config = RunConfig(
        model=NetConfig.tiny(
            image_size=args.size,
            frames=args.frames,
            transformer_layers=1,
            transformer_ff=512,
            dropout=0.1,
            trajectory_hidden=(256, 256),
        ),
        train=TrainConfig(
            seed=args.seed,
            epochs=args.epochs,
            batch_size=args.batch,
            lr=args.lr,
            max_minutes=args.minutes,
            threads=args.threads,
            checkpoint_every=5,
        ),
    )
    last_print = [0.0]

    def on_step(info):  # a line a minute
        if info.elapsed_s - last_print[0] >= 60 or info.step == 1:
            last_print[0] = info.elapsed_s
            print(
                f"  step {info.step:5d}  epoch {info.epoch:3d}  {info.elapsed_s / 60:5.1f} min  "
                + "  ".join(f"{k} {v:.3f}" for k, v in info.losses.items()),
                flush=True,
            )

    made = f"generated in {gen_s:.0f} s" if gen_s else "reused"
    print(
        f"data: {args.samples} synthetic samples, seed {args.seed}, {args.size} px, T = "
        f"{args.frames} ({made}) in {data}"
    )
    print(
        f"model: {config.model.backbone} stage {config.model.stage}, {config.model.image_size} px"
        f" (n = {config.model.grid}, d = {config.model.feature_dim}), T = {config.model.frames};"
        f" Adam lr {args.lr}, batch {args.batch}; budget {args.minutes} min, "
        f"{args.threads} threads"
    )
    result = train(data, run, config, on_step=on_step)
    print(
        f"trained {result.steps} steps ({result.history[-1]['epoch'] + 1 if result.history else 0}"
        f" epochs) in {result.elapsed_s / 60:.1f} min, stopped by {result.stopped_by}; "
        f"checkpoint {result.checkpoint}"
    )
    t0 = time.monotonic()
    reports = {
        proto: evaluate(result.model, result.vocab, data, "test", protocol=proto)
        for proto in ("mit", "hotspots")
    }
    print(f"evaluated in {time.monotonic() - t0:.0f} s\n")
    verdict = []
    for proto, rep in reports.items():
        if proto == "mit":
            print(rep.format_text())
        else:  # the trajectory tables do not depend on the protocol: Table II only
            title, header, rows = rep.tables()[0]
            widths = [max(len(c) for c in col) for col in zip(header, *rows, strict=True)]
            print(title)
            for row in (header, *rows):
                print("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)))
        print()
        cb = rep.region["Center bias"]
        for name in ("IRMT-Net (grad. from v)", "IRMT-Net (grad. from v and c)"):
            s = rep.region[name]
            ok = s.kld < cb.kld and s.sim > cb.sim and s.auc_j > cb.auc_j
            verdict.append(f"{proto:8s} {name}: beats center bias on KLD, SIM, AUC-J: {ok}")
    rep = reports["mit"]
    net, base = rep.trajectory["IRMT-Net"], rep.trajectory["Per-motion mean"]
    verdict.append(
        f"RMS_p {100 * net.rms_p:.2f} cm vs per-motion mean {100 * base.rms_p:.2f} cm: "
        f"beats it: {net.rms_p < base.rms_p}"
    )
    print("\n".join(verdict))
    (args.work / "figures.json").write_text(
        json.dumps({k: v.to_json() for k, v in reports.items()}, indent=2)
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
