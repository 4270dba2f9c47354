"""Train the built-in detector on the twin's detector-train set; resumable, with a progress bar.

    python -m bridgeinspect.detector.training.train --train-dir /work/data/detector-train --out runs/v1

Every epoch ends with a checkpoint (`last.pt`: network, EMA, optimiser, samplers' states) and a row of
`history.csv`; a run started again on the same `--out` continues from its last checkpoint.
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from .data import CLASSES, CropPolicy, CropSampler, collate, load_dataset
from .loss import DetectionLoss
from .network import NetworkSpec, YoloV8


class ModelEMA:
    """Exponential moving average of the weights; the decay ramps up over the first `tau` updates."""

    def __init__(self, model: torch.nn.Module, decay: float = 0.999, tau: float = 500.0) -> None:
        self.ema = copy.deepcopy(model).eval()
        self.decay, self.tau, self.updates = decay, tau, 0
        for p in self.ema.parameters():
            p.requires_grad_(False)

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        self.updates += 1
        d = self.decay * (1 - math.exp(-self.updates / self.tau))
        msd = model.state_dict()
        for k, v in self.ema.state_dict().items():
            if v.dtype.is_floating_point:
                v.mul_(d).add_(msd[k].detach(), alpha=1 - d)


@torch.no_grad()
def recalibrate_batchnorm(model: torch.nn.Module, sampler: CropSampler, *, batches: int, batch_size: int) -> None:
    """Recomputes every BatchNorm's running statistics as the plain average over fresh training batches.

    The EMA's averaged weights do not match the running statistics it averaged alongside them (nor do the
    live network's, which lag a fast-moving network at momentum 0.03): evaluated as they are, the class
    logits explode. As SWA's update_bn does, the statistics are measured again for the weights as they are."""
    bns = [m for m in model.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    saved = [m.momentum for m in bns]
    for m in bns:
        m.reset_running_stats()
        m.momentum = None  # cumulative average
    was_training = model.training
    model.train()
    for _ in range(batches):
        x, _ = collate([sampler.sample() for _ in range(batch_size)])
        model(torch.from_numpy(x))
    for m, mom in zip(bns, saved, strict=True):
        m.momentum = mom
    model.train(was_training)


def lr_at(step: int, total: int, base: float, warmup: int, final_fraction: float = 0.05) -> float:
    """Linear warm-up, then cosine decay to final_fraction of base."""
    if step < warmup:
        return base * (step + 1) / warmup
    t = (step - warmup) / max(total - warmup, 1)
    return base * (final_fraction + (1 - final_fraction) * 0.5 * (1 + math.cos(math.pi * t)))


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="train-detector", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--train-dir", type=Path, required=True)
    ap.add_argument("--val-dir", type=Path, help="quick validation (loss and AP50 on fixed crops) after each epoch")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--epochs", type=int, default=20)
    ap.add_argument("--iters", type=int, default=125, help="iterations per epoch")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--size", type=int, default=320, help="crop side, px")
    ap.add_argument("--width", type=float, default=0.25)
    ap.add_argument("--depth", type=float, default=0.33)
    ap.add_argument("--lr", type=float, default=0.002)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--train-limit", type=int, help="only the first N images of the train set")
    ap.add_argument("--val-crops", type=int, default=96)
    ap.add_argument("--bn-batches", type=int, default=16, help="batches that re-measure the EMA's BatchNorm statistics")
    return ap.parse_args(argv)


def save_checkpoint(path: Path, **state: object) -> None:
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    tmp.replace(path)  # a run killed while writing keeps the previous checkpoint


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    a.out.mkdir(parents=True, exist_ok=True)
    spec = NetworkSpec(nc=len(CLASSES), width=a.width, depth=a.depth)
    model = YoloV8(spec)
    ema = ModelEMA(model)
    decay: list[torch.nn.Parameter] = []
    no_decay: list[torch.nn.Parameter] = []
    for name, p in model.named_parameters():
        (decay if p.ndim > 1 and "bn" not in name else no_decay).append(p)
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": 5e-4}, {"params": no_decay, "weight_decay": 0.0}],
                            lr=a.lr, betas=(0.9, 0.999))
    images = load_dataset(a.train_dir, limit=a.train_limit)
    policy = CropPolicy(size=a.size)
    sampler = CropSampler(images, policy, seed=a.seed)
    loss_fn = DetectionLoss(spec.nc)
    bn_sampler = CropSampler(images, policy, seed=a.seed + 2)  # its own draws: the training stream is untouched
    total = a.epochs * a.iters
    warmup = max(100, total // 30)
    start_epoch, wall_before = 0, 0.0
    ckpt = a.out / "last.pt"
    if ckpt.exists():
        st = torch.load(ckpt, weights_only=False)
        model.load_state_dict(st["model"])
        ema.ema.load_state_dict(st["ema"])
        ema.updates = st["ema_updates"]
        opt.load_state_dict(st["optimizer"])
        sampler.rng.bit_generator.state = st["sampler_rng"]
        if "bn_sampler_rng" in st:
            bn_sampler.rng.bit_generator.state = st["bn_sampler_rng"]
        torch.set_rng_state(st["torch_rng"])
        start_epoch, wall_before = st["epoch"], st["wall_s"]
        print(f"resuming after epoch {start_epoch} ({wall_before / 60:.1f} min trained so far)", flush=True)
    (a.out / "config.json").write_text(json.dumps({k: str(v) for k, v in vars(a).items()} | {
        "train_images": len(images), "classes": CLASSES, "network": spec.__dict__,
        "crop_policy": policy.__dict__}, indent=1))
    val = None

    def validation() -> object | None:
        # The val set may still be rendering when training starts; it joins once complete (poses.json written).
        nonlocal val
        if val is None and a.val_dir and (a.val_dir / "poses.json").exists():
            from .quick_eval import QuickValidation
            val = QuickValidation(a.val_dir, policy, crops=a.val_crops, seed=a.seed + 1)
        return val
    history = a.out / "history.csv"
    pool = ThreadPoolExecutor(1)  # one producer keeps the sampler's draws in a fixed order

    def batch() -> tuple[np.ndarray, np.ndarray]:
        return collate([sampler.sample() for _ in range(a.batch)])

    for epoch in range(start_epoch, a.epochs):
        model.train()
        t0 = time.perf_counter()
        sums = torch.zeros(3)
        nxt = pool.submit(batch)
        bar = tqdm(range(a.iters), desc=f"epoch {epoch + 1}/{a.epochs}", unit="it", dynamic_ncols=True)
        for i in bar:
            step = epoch * a.iters + i
            for g in opt.param_groups:
                g["lr"] = lr_at(step, total, a.lr, warmup)
            x, t = nxt.result()
            if i + 1 < a.iters:
                nxt = pool.submit(batch)
            loss, parts = loss_fn(model(torch.from_numpy(x)), torch.from_numpy(t))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            opt.step()
            ema.update(model)
            sums += parts
            bar.set_postfix(box=f"{parts[0]:.3f}", cls=f"{parts[1]:.3f}", dfl=f"{parts[2]:.3f}",
                            lr=f"{opt.param_groups[0]['lr']:.2e}")
        row: dict[str, float | int] = {"epoch": epoch + 1, "iterations": (epoch + 1) * a.iters,
                                       "samples": (epoch + 1) * a.iters * a.batch, "wall_s": 0.0}
        row |= dict(zip(("box", "cls", "dfl"), (sums / a.iters).tolist(), strict=True))
        recalibrate_batchnorm(ema.ema, bn_sampler, batches=a.bn_batches, batch_size=a.batch)
        if validation() is not None:
            row |= val.run(ema.ema, loss_fn)  # type: ignore[union-attr]
        wall = wall_before + time.perf_counter() - t0
        row["wall_s"] = round(wall, 1)
        wall_before = wall
        save_checkpoint(ckpt, model=model.state_dict(), ema=ema.ema.state_dict(), ema_updates=ema.updates,
                        optimizer=opt.state_dict(), sampler_rng=sampler.rng.bit_generator.state,
                        bn_sampler_rng=bn_sampler.rng.bit_generator.state,
                        torch_rng=torch.get_rng_state(), epoch=epoch + 1, wall_s=wall,
                        spec=spec.__dict__, classes=CLASSES, size=a.size)
        rows = [] if epoch == 0 or not history.exists() else list(csv.DictReader(history.open()))[:epoch]
        rows.append({k: round(v, 5) if isinstance(v, float) else v for k, v in row.items()})
        fields = list(dict.fromkeys(k for r in rows for k in r))
        with history.open("w", newline="") as f:  # rewritten whole: columns appear when validation joins
            w = csv.DictWriter(f, fieldnames=fields, restval="")
            w.writeheader()
            w.writerows(rows)
        print(json.dumps(row), flush=True)
    pool.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
