"""YOLOv8's training objective: task-aligned assignment, CIoU and DFL box losses, BCE class loss.

Task-aligned assigner after Feng et al., TOOD (2021): an anchor's alignment with a ground-truth box is
score^alpha * IoU^beta; each box takes its top-k aligned anchors among those whose centre lies inside it.
CIoU after Zheng et al. (2020); DFL after Li et al., Generalized Focal Loss (2020).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F  # noqa: N812

from .network import REG_MAX, anchor_grid


def box_iou_ciou(a: torch.Tensor, b: torch.Tensor, *, ciou: bool, eps: float = 1e-7) -> torch.Tensor:
    """IoU (or CIoU) of xyxy boxes a and b of the same shape (..., 4)."""
    ax1, ay1, ax2, ay2 = a.unbind(-1)
    bx1, by1, bx2, by2 = b.unbind(-1)
    w1, h1 = ax2 - ax1, (ay2 - ay1).clamp(min=eps)
    w2, h2 = bx2 - bx1, (by2 - by1).clamp(min=eps)
    inter = (torch.minimum(ax2, bx2) - torch.maximum(ax1, bx1)).clamp(0) * \
            (torch.minimum(ay2, by2) - torch.maximum(ay1, by1)).clamp(0)
    union = w1 * h1 + w2 * h2 - inter + eps
    iou = inter / union
    if not ciou:
        return iou
    cw = torch.maximum(ax2, bx2) - torch.minimum(ax1, bx1)
    ch = torch.maximum(ay2, by2) - torch.minimum(ay1, by1)
    c2 = cw**2 + ch**2 + eps  # squared diagonal of the enclosing box
    rho2 = ((bx1 + bx2 - ax1 - ax2) ** 2 + (by1 + by2 - ay1 - ay2) ** 2) / 4  # squared centre distance
    v = (4 / math.pi**2) * (torch.atan(w2 / h2) - torch.atan(w1 / h1)).pow(2)
    with torch.no_grad():
        alpha = v / (v - iou + (1 + eps))
    return iou - (rho2 / c2 + v * alpha)


@dataclass(frozen=True)
class LossGains:
    """Weights of the three terms (YOLOv8's published defaults)."""

    box: float = 7.5
    cls: float = 0.5
    dfl: float = 1.5


class TaskAlignedAssigner:
    """Assigns each anchor at most one ground-truth box (the highest-IoU one among those that chose it)."""

    def __init__(self, nc: int, topk: int = 10, alpha: float = 0.5, beta: float = 6.0, eps: float = 1e-9) -> None:
        self.nc, self.topk, self.alpha, self.beta, self.eps = nc, topk, alpha, beta, eps

    @torch.no_grad()
    def __call__(self, pd_scores: torch.Tensor, pd_boxes: torch.Tensor, anchors: torch.Tensor,
                 gt_labels: torch.Tensor, gt_boxes: torch.Tensor, gt_mask: torch.Tensor
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """pd_scores (B, N, nc) probabilities, pd_boxes (B, N, 4) xyxy px, anchors (N, 2) px, gt_labels (B, M),
        gt_boxes (B, M, 4) xyxy px, gt_mask (B, M) bool. Returns target labels (B, N), boxes (B, N, 4),
        scores (B, N, nc) and the foreground mask (B, N)."""
        b, n, _ = pd_scores.shape
        m = gt_boxes.shape[1]
        if m == 0:
            z = torch.zeros_like(pd_scores[..., 0], dtype=torch.bool)
            return (torch.zeros((b, n), dtype=torch.long, device=pd_scores.device), torch.zeros_like(pd_boxes),
                    torch.zeros_like(pd_scores), z)
        # Anchor centres strictly inside each gt box: (B, M, N).
        lt = anchors[None, None] - gt_boxes[:, :, None, :2]
        rb = gt_boxes[:, :, None, 2:] - anchors[None, None]
        in_gts = torch.cat((lt, rb), -1).amin(-1) > self.eps
        mask = in_gts & gt_mask[:, :, None]
        labels = gt_labels.long().clamp(0, self.nc - 1)
        scores = pd_scores.gather(2, labels[:, None, :].expand(b, n, m)).transpose(1, 2)  # (B, M, N)
        ious = box_iou_ciou(gt_boxes[:, :, None, :], pd_boxes[:, None, :, :], ciou=False).clamp(0)
        ious = ious * mask
        align = scores.pow(self.alpha) * ious.pow(self.beta) * mask
        # Top-k anchors per gt by alignment, among its candidates.
        k = min(self.topk, n)
        top_idx = align.topk(k, dim=-1).indices
        topk_mask = torch.zeros_like(mask).scatter_(-1, top_idx, True)
        pos = topk_mask & mask
        # An anchor chosen by several gts keeps the one it overlaps most.
        multi = pos.sum(1) > 1  # (B, N)
        if multi.any():
            best = ious.argmax(1)  # (B, N)
            one = F.one_hot(best, m).permute(0, 2, 1).bool()
            pos = torch.where(multi[:, None, :], one & mask, pos)
        fg = pos.any(1)
        gt_idx = pos.float().argmax(1)  # (B, N)
        batch = torch.arange(b, device=gt_boxes.device)[:, None]
        t_labels = labels[batch, gt_idx]
        t_boxes = gt_boxes[batch, gt_idx]
        # Soft targets: alignment normalised per gt so its best anchor scores that gt's best IoU.
        align = align * pos
        norm = (align * ious.amax(-1, keepdim=True) / (align.amax(-1, keepdim=True) + self.eps)).amax(1)  # (B, N)
        t_scores = F.one_hot(t_labels, self.nc).float() * (norm * fg)[..., None]
        return t_labels, t_boxes, t_scores, fg


def bbox_to_dist(anchors: torch.Tensor, boxes: torch.Tensor) -> torch.Tensor:
    """xyxy boxes (grid units) to ltrb distances from anchors, clamped inside the DFL range."""
    x1y1, x2y2 = boxes.chunk(2, -1)
    return torch.cat((anchors - x1y1, x2y2 - anchors), -1).clamp(0, REG_MAX - 1 - 0.01)


def dfl_loss(logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Distribution focal loss: cross-entropy on the two bins around each continuous target distance."""
    tl = target.long()
    wl = tl + 1 - target
    wr = 1 - wl
    left = F.cross_entropy(logits, tl.view(-1), reduction="none").view(tl.shape) * wl
    right = F.cross_entropy(logits, (tl + 1).view(-1), reduction="none").view(tl.shape) * wr
    return (left + right).mean(-1, keepdim=True)


class DetectionLoss:
    """Sum of box (CIoU), DFL and BCE class losses over a batch, each normalised by the target score mass."""

    def __init__(self, nc: int, gains: LossGains | None = None) -> None:
        self.nc = nc
        self.gains = gains or LossGains()
        self.assigner = TaskAlignedAssigner(nc)
        self.proj = torch.arange(REG_MAX, dtype=torch.float32)

    def __call__(self, maps: list[torch.Tensor], targets: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """maps: the network's raw per-level outputs; targets (T, 6): image index, class, x1, y1, x2, y2 in input
        pixels. Returns the loss to minimise (scaled by batch size) and the three parts (detached)."""
        b = maps[0].shape[0]
        x = torch.cat([mp.view(b, 4 * REG_MAX + self.nc, -1) for mp in maps], 2)
        box_logits, cls_logits = x.split((4 * REG_MAX, self.nc), 1)
        box_logits = box_logits.permute(0, 2, 1).contiguous()  # (B, N, 4*REG_MAX)
        cls_logits = cls_logits.permute(0, 2, 1).contiguous()  # (B, N, nc)
        anchors, strides = anchor_grid(maps)
        # Predicted boxes in grid units from the DFL expectation.
        dist = box_logits.view(b, -1, 4, REG_MAX).softmax(3) @ self.proj.to(x.dtype)
        pd_boxes = torch.cat((anchors - dist[..., :2], anchors + dist[..., 2:]), -1)

        counts = torch.bincount(targets[:, 0].long(), minlength=b) if len(targets) else torch.zeros(b, dtype=torch.long)
        m = int(counts.max()) if len(targets) else 0
        gt = torch.zeros((b, m, 5), dtype=x.dtype)
        for i in range(b):
            rows = targets[targets[:, 0] == i, 1:]
            gt[i, : len(rows)] = rows
        gt_mask = torch.arange(m)[None, :] < counts[:, None]
        t_labels, t_boxes, t_scores, fg = self.assigner(
            cls_logits.detach().sigmoid(), (pd_boxes.detach() * strides).type(gt.dtype), anchors * strides,
            gt[..., 0], gt[..., 1:], gt_mask)
        score_sum = max(t_scores.sum(), 1.0)
        loss_cls = F.binary_cross_entropy_with_logits(cls_logits, t_scores.to(x.dtype), reduction="sum") / score_sum
        loss_box = torch.zeros((), dtype=x.dtype)
        loss_dfl = torch.zeros((), dtype=x.dtype)
        if fg.any():
            t_boxes = t_boxes / strides
            weight = t_scores.sum(-1)[fg].unsqueeze(-1)
            iou = box_iou_ciou(pd_boxes[fg], t_boxes[fg], ciou=True)
            loss_box = ((1.0 - iou).unsqueeze(-1) * weight).sum() / score_sum
            t_dist = bbox_to_dist(anchors.expand(b, -1, -1)[fg], t_boxes[fg])
            loss_dfl = (dfl_loss(box_logits[fg].view(-1, REG_MAX), t_dist) * weight).sum() / score_sum
        parts = torch.stack((loss_box * self.gains.box, loss_cls * self.gains.cls, loss_dfl * self.gains.dfl))
        return parts.sum() * b, parts.detach()
