"""A YOLOv8-style detector: C2f backbone, SPPF, PAN neck, decoupled anchor-free head with DFL.

Written from the published architecture (Jocher et al., YOLOv8, 2023; Li et al., Generalized Focal Loss /
DFL, 2020), not from Ultralytics' code. Widths and depths follow the "n" scaling (width 0.25, depth 0.33);
`width` and `depth` scale them further for the CPU budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn

REG_MAX = 16  # DFL bins per box side, in grid units (distances 0..15 strides)
STRIDES = (8, 16, 32)


class Conv(nn.Module):
    """Conv2d without bias, BatchNorm, SiLU."""

    def __init__(self, c1: int, c2: int, k: int = 1, s: int = 1) -> None:
        super().__init__()
        self.conv = nn.Conv2d(c1, c2, k, s, k // 2, bias=False)
        self.bn = nn.BatchNorm2d(c2, eps=1e-3, momentum=0.03)
        self.act = nn.SiLU(inplace=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(self.bn(self.conv(x)))


class Bottleneck(nn.Module):
    def __init__(self, c: int, shortcut: bool) -> None:
        super().__init__()
        self.cv1 = Conv(c, c, 3)
        self.cv2 = Conv(c, c, 3)
        self.add = shortcut

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.cv2(self.cv1(x))
        return x + y if self.add else y


class C2f(nn.Module):
    """CSP bottleneck with two convolutions: split, n bottlenecks on the second half, concatenate every stage."""

    def __init__(self, c1: int, c2: int, n: int, shortcut: bool) -> None:
        super().__init__()
        self.c = c2 // 2
        self.cv1 = Conv(c1, 2 * self.c, 1)
        self.cv2 = Conv((2 + n) * self.c, c2, 1)
        self.m = nn.ModuleList(Bottleneck(self.c, shortcut) for _ in range(n))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = list(self.cv1(x).chunk(2, 1))
        for m in self.m:
            y.append(m(y[-1]))
        return self.cv2(torch.cat(y, 1))


class SPPF(nn.Module):
    """Spatial pyramid pooling, fast: three chained 5x5 max pools (receptive fields 5, 9, 13)."""

    def __init__(self, c1: int, c2: int, k: int = 5) -> None:
        super().__init__()
        c = c1 // 2
        self.cv1 = Conv(c1, c, 1)
        self.cv2 = Conv(4 * c, c2, 1)
        self.m = nn.MaxPool2d(k, 1, k // 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = [self.cv1(x)]
        for _ in range(3):
            y.append(self.m(y[-1]))
        return self.cv2(torch.cat(y, 1))


class DFL(nn.Module):
    """Distribution focal loss integral: the expected distance under a softmax over REG_MAX bins."""

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(REG_MAX, 1, 1, bias=False).requires_grad_(False)
        self.conv.weight.data[:] = torch.arange(REG_MAX, dtype=torch.float32).view(1, REG_MAX, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, _, a = x.shape  # (batch, 4 * REG_MAX, anchors)
        return self.conv(x.view(b, 4, REG_MAX, a).transpose(2, 1).softmax(1)).view(b, 4, a)


class Head(nn.Module):
    """Decoupled head: per level a box branch (4 x REG_MAX logits) and a class branch (nc logits)."""

    def __init__(self, nc: int, ch: tuple[int, int, int]) -> None:
        super().__init__()
        self.nc = nc
        c2 = max(16, ch[0] // 4, REG_MAX * 4)
        c3 = max(ch[0], min(nc, 100))
        self.cv2 = nn.ModuleList(nn.Sequential(Conv(x, c2, 3), Conv(c2, c2, 3), nn.Conv2d(c2, 4 * REG_MAX, 1)) for x in ch)
        self.cv3 = nn.ModuleList(nn.Sequential(Conv(x, c3, 3), Conv(c3, c3, 3), nn.Conv2d(c3, nc, 1)) for x in ch)
        self.dfl = DFL()

    def init_biases(self, image_px: int = 640) -> None:
        # Box logits start uniform; class priors at about 5 objects per image over each level's cells.
        for a, b, s in zip(self.cv2, self.cv3, STRIDES, strict=True):
            a[-1].bias.data[:] = 1.0
            b[-1].bias.data[: self.nc] = math.log(5 / self.nc / (image_px / s) ** 2)

    def forward(self, feats: list[torch.Tensor]) -> list[torch.Tensor]:
        return [torch.cat((self.cv2[i](x), self.cv3[i](x)), 1) for i, x in enumerate(feats)]


@dataclass(frozen=True)
class NetworkSpec:
    """Size of the network: classes, width multiplier on (64, 128, 256, 512, 1024), depth multiplier on (3, 6)."""

    nc: int
    width: float = 0.25
    depth: float = 0.33
    max_channels: int = 1024

    def ch(self, c: int) -> int:
        return max(8, int(math.ceil(min(c, self.max_channels) * self.width / 8) * 8))

    def n(self, n: int) -> int:
        return max(round(n * self.depth), 1)


class YoloV8(nn.Module):
    """Backbone (P1..P5, C2f, SPPF), PAN neck and head. forward returns per-level raw maps in training and the
    exported layout [B, 4 + nc, N] (centre x, centre y, width, height in input pixels, then class scores) in eval."""

    def __init__(self, spec: NetworkSpec) -> None:
        super().__init__()
        self.spec = spec
        c = spec.ch
        c1, c2, c3, c4, c5 = c(64), c(128), c(256), c(512), c(1024)
        self.stem = nn.Sequential(Conv(3, c1, 3, 2), Conv(c1, c2, 3, 2), C2f(c2, c2, spec.n(3), True))
        self.p3 = nn.Sequential(Conv(c2, c3, 3, 2), C2f(c3, c3, spec.n(6), True))
        self.p4 = nn.Sequential(Conv(c3, c4, 3, 2), C2f(c4, c4, spec.n(6), True))
        self.p5 = nn.Sequential(Conv(c4, c5, 3, 2), C2f(c5, c5, spec.n(3), True), SPPF(c5, c5))
        self.up = nn.Upsample(scale_factor=2, mode="nearest")
        self.top_down4 = C2f(c5 + c4, c4, spec.n(3), False)
        self.top_down3 = C2f(c4 + c3, c3, spec.n(3), False)
        self.down3 = Conv(c3, c3, 3, 2)
        self.bottom_up4 = C2f(c3 + c4, c4, spec.n(3), False)
        self.down4 = Conv(c4, c4, 3, 2)
        self.bottom_up5 = C2f(c4 + c5, c5, spec.n(3), False)
        self.head = Head(spec.nc, (c3, c4, c5))
        self.head.init_biases()
        self.export_layout = False

    def features(self, x: torch.Tensor) -> list[torch.Tensor]:
        x3 = self.p3(self.stem(x))
        x4 = self.p4(x3)
        x5 = self.p5(x4)
        t4 = self.top_down4(torch.cat((self.up(x5), x4), 1))
        o3 = self.top_down3(torch.cat((self.up(t4), x3), 1))
        o4 = self.bottom_up4(torch.cat((self.down3(o3), t4), 1))
        o5 = self.bottom_up5(torch.cat((self.down4(o4), x5), 1))
        return [o3, o4, o5]

    def forward(self, x: torch.Tensor) -> list[torch.Tensor] | torch.Tensor:
        maps = self.head(self.features(x))
        if self.training:
            return maps
        return decode(maps, self.head.dfl, self.spec.nc)


def anchor_grid(maps: list[torch.Tensor], offset: float = 0.5) -> tuple[torch.Tensor, torch.Tensor]:
    """Cell centres (N, 2) in grid units of their level and each one's stride (N, 1)."""
    points, strides = [], []
    for m, s in zip(maps, STRIDES, strict=True):
        h, w = m.shape[2:]
        sy, sx = torch.meshgrid(torch.arange(h, dtype=m.dtype, device=m.device) + offset,
                                torch.arange(w, dtype=m.dtype, device=m.device) + offset, indexing="ij")
        points.append(torch.stack((sx, sy), -1).view(-1, 2))
        strides.append(torch.full((h * w, 1), float(s), dtype=m.dtype, device=m.device))
    return torch.cat(points), torch.cat(strides)


def decode(maps: list[torch.Tensor], dfl: DFL, nc: int) -> torch.Tensor:
    """Raw head maps to [B, 4 + nc, N]: xywh boxes in input pixels, then sigmoid class scores."""
    b = maps[0].shape[0]
    x = torch.cat([m.view(b, 4 * REG_MAX + nc, -1) for m in maps], 2)
    box, cls = x.split((4 * REG_MAX, nc), 1)
    points, strides = anchor_grid(maps)
    lt, rb = dfl(box).chunk(2, 1)
    p = points.transpose(0, 1).unsqueeze(0)
    x1y1, x2y2 = p - lt, p + rb
    xywh = torch.cat(((x1y1 + x2y2) / 2, x2y2 - x1y1), 1) * strides.transpose(0, 1)
    return torch.cat((xywh, cls.sigmoid()), 1)
