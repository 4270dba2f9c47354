"""The SC-Transformer (seed 001 §3.1) in PyTorch, for training and ONNX export only (the service never imports
it): node features standardised, embedded and added to the geometric positional encoding of eq. 20 (sinusoids of
the centroid over the bridge's extents), L layers of multi-head self-attention over each node's graph neighbours
(eq. 21-24; keys and values carry a learned encoding of the neighbour's offset, so attention sees where each
neighbour lies, as seed 001's edges carry the centroid distance), each followed by layer normalisation and a
GELU-gated feed-forward network (eq. 25-27, the paper's sigma(.) ⊙ .), residual connections throughout
(eq. 28), and the classification branch (eq. 31) as a linear layer to class logits.
"""

from __future__ import annotations

import math

import torch
from torch import nn


def sinusoids(pos: torch.Tensor, freqs: int) -> torch.Tensor:
    """(S, 3) positions in [0, 1] -> (S, 6 * freqs) sin and cos at octave frequencies (seed 001 eq. 20)."""
    f = (2.0 ** torch.arange(freqs, dtype=pos.dtype, device=pos.device)) * math.pi
    a = pos[:, :, None] * f  # (S, 3, freqs)
    return torch.cat([torch.sin(a), torch.cos(a)], -1).reshape(pos.shape[0], -1)


class NeighbourAttention(nn.Module):
    """One graph-Transformer layer: pre-norm attention over the K neighbour slots, then a gated FFN."""

    def __init__(self, d: int, heads: int) -> None:
        super().__init__()
        self.h, self.dh = heads, d // heads
        self.norm1, self.norm2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.q, self.k, self.v, self.o = nn.Linear(d, d), nn.Linear(d, d), nn.Linear(d, d), nn.Linear(d, d)
        self.ff_in = nn.Linear(d, 4 * d)  # value and gate halves
        self.ff_out = nn.Linear(2 * d, d)

    def forward(self, x: torch.Tensor, nbr: torch.Tensor, rel: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
        s, k = nbr.shape
        y = self.norm1(x)
        q = self.q(y).reshape(s, 1, self.h, self.dh)
        kk = (self.k(y)[nbr] + rel).reshape(s, k, self.h, self.dh)
        vv = (self.v(y)[nbr] + rel).reshape(s, k, self.h, self.dh)
        att = (q * kk).sum(-1) / math.sqrt(self.dh) + bias[:, :, None]  # (S, K, H)
        att = torch.softmax(att, dim=1)
        out = (att[..., None] * vv).sum(1).reshape(s, -1)
        x = x + self.o(out)
        a, g = self.ff_in(self.norm2(x)).chunk(2, dim=-1)
        return x + self.ff_out(nn.functional.gelu(g) * a)


class SCTransformer(nn.Module):
    """Supervoxel graph -> class logits (module docstring)."""

    def __init__(self, n_features: int, n_classes: int, *, d: int = 64, heads: int = 4, layers: int = 3,
                 freqs: int = 6) -> None:
        super().__init__()
        self.freqs = freqs
        self.register_buffer("mean", torch.zeros(n_features))
        self.register_buffer("std", torch.ones(n_features))
        self.embed = nn.Sequential(nn.Linear(n_features, d), nn.GELU(), nn.Linear(d, d))
        self.pos = nn.Linear(6 * freqs, d)
        self.rel = nn.Sequential(nn.Linear(3, 32), nn.GELU(), nn.Linear(32, d))
        self.layers = nn.ModuleList(NeighbourAttention(d, heads) for _ in range(layers))
        self.head = nn.Sequential(nn.LayerNorm(d), nn.Linear(d, n_classes))

    def forward(self, features: torch.Tensor, neighbors: torch.Tensor, offsets: torch.Tensor, mask: torch.Tensor,
                positions: torch.Tensor) -> torch.Tensor:
        x = self.embed((features - self.mean) / self.std) + self.pos(sinusoids(positions, self.freqs))
        rel = self.rel(offsets)  # (S, K, d), shared by the layers
        bias = (mask - 1.0) * 1e4  # -1e4 on empty slots: softmax gives them 0
        for layer in self.layers:
            x = layer(x, neighbors, rel, bias)
        return self.head(x)
