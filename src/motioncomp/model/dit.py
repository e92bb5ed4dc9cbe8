"""A 1-D Diffusion Transformer over joint trajectories, after facebookresearch/DiT ``models.py``.

The trajectory x (B, L, dof) is cut into L / patch tokens of ``patch * dof`` numbers each, embedded
linearly and given a fixed 1-D sin-cos position embedding. Every block is conditioned by adaLN-Zero
on c = TimestepEmbedder(t) + ObsEmbedder(cond), where ``cond`` is the normalised initial state q0.
All modulation layers and the final projection start at zero, so a fresh model predicts ε = 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from motioncomp.runtime.errors import MotioncompError

ACTIVATIONS = {"gelu": "none", "gelu_tanh": "tanh"}  # name -> nn.GELU(approximate=...)


@dataclass(frozen=True)
class DiTConfig:
    """Sizes of a :class:`DiT1D`; stored in ``config.json``."""

    horizon: int = 64  # L, number of future states
    dof: int = 7
    cond_dim: int = 7  # size of the conditioning vector (the normalised q0)
    patch: int = 4
    hidden: int = 128
    depth: int = 4
    heads: int = 4
    mlp_ratio: float = 4.0
    # MLP activation: exact GELU (erf), or DiT's tanh approximation, which PyTorch's CPU kernel
    # computes ~5x slower (3.3 vs 0.64 ms for 4000x512; ~10% of a cpu-preset forward).
    activation: str = "gelu"

    def __post_init__(self):
        if self.activation not in ACTIVATIONS:
            raise MotioncompError(f"unknown activation '{self.activation}' (valid: {', '.join(ACTIVATIONS)})")
        if self.horizon <= 0 or self.horizon % self.patch:
            raise MotioncompError(f"horizon {self.horizon} must be a positive multiple of patch {self.patch}")
        if self.hidden % self.heads or (self.hidden // self.heads) % 2:
            raise MotioncompError(f"hidden {self.hidden} must split into {self.heads} heads of even size")
        if self.hidden % 2:
            raise MotioncompError(f"hidden must be even for the sin-cos embedding, got {self.hidden}")
        if not (isinstance(self.mlp_ratio, (int, float)) and 0 < self.mlp_ratio * self.hidden < float("inf")
                and int(self.hidden * self.mlp_ratio) >= 1):
            raise MotioncompError(f"mlp_ratio must be a positive number (hidden x mlp_ratio >= 1), got {self.mlp_ratio}")

    @property
    def tokens(self) -> int:
        """Sequence length seen by the transformer: horizon / patch."""
        return self.horizon // self.patch

    def to_dict(self) -> dict:
        """The config as a JSON-able dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DiTConfig":
        """The config stored in a checkpoint; configs written before ``activation`` existed used gelu_tanh."""
        try:
            return cls(**{"activation": "gelu_tanh", **d})
        except TypeError as e:
            raise MotioncompError(f"invalid model config {d}: {e}") from None


def modulate(x: torch.Tensor, shift: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """adaLN modulation: x·(1 + scale) + shift, broadcast over the tokens."""
    return x * (1 + scale.unsqueeze(1)) + shift.unsqueeze(1)


def sincos_1d(dim: int, n: int) -> np.ndarray:
    """(n, dim) fixed sin-cos embedding of positions 0..n-1, as in MAE / DiT."""
    omega = 1.0 / 10000 ** (np.arange(dim // 2, dtype=np.float64) / (dim / 2.0))
    out = np.arange(n, dtype=np.float64)[:, None] * omega[None]
    return np.concatenate([np.sin(out), np.cos(out)], axis=1)


class TimestepEmbedder(nn.Module):
    """Embeds integer diffusion steps t into vectors: sinusoidal features, then an MLP."""

    def __init__(self, hidden: int, frequency_size: int = 256):
        super().__init__()
        self.frequency_size = frequency_size
        self.mlp = nn.Sequential(nn.Linear(frequency_size, hidden), nn.SiLU(), nn.Linear(hidden, hidden))
        half = frequency_size // 2
        freqs = torch.exp(-math.log(10000) * torch.arange(half, dtype=torch.float32) / half)
        self.register_buffer("freqs", freqs, persistent=False)

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        """Sinusoidal embedding of the diffusion steps t (B,), then the MLP: (B, hidden)."""
        args = t.float()[:, None] * self.freqs[None]
        return self.mlp(torch.cat([torch.cos(args), torch.sin(args)], dim=-1))


class Attention(nn.Module):
    """Multi-head self-attention over the tokens (PyTorch's scaled_dot_product_attention)."""
    def __init__(self, hidden: int, heads: int):
        super().__init__()
        self.heads = heads
        self.qkv = nn.Linear(hidden, 3 * hidden)
        self.proj = nn.Linear(hidden, hidden)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Self-attention of x (B, N, C): (B, N, C)."""
        B, N, C = x.shape
        q, k, v = self.qkv(x).view(B, N, 3, self.heads, C // self.heads).permute(2, 0, 3, 1, 4)
        y = F.scaled_dot_product_attention(q, k, v)
        return self.proj(y.transpose(1, 2).reshape(B, N, C))


class DiTBlock(nn.Module):
    """Transformer block with adaLN-Zero conditioning (shift, scale, gate for attention and MLP)."""

    def __init__(self, hidden: int, heads: int, mlp_ratio: float, activation: str = "gelu"):
        super().__init__()
        self.norm1 = nn.LayerNorm(hidden, elementwise_affine=False, eps=1e-6)
        self.attn = Attention(hidden, heads)
        self.norm2 = nn.LayerNorm(hidden, elementwise_affine=False, eps=1e-6)
        inner = int(hidden * mlp_ratio)
        self.mlp = nn.Sequential(nn.Linear(hidden, inner), nn.GELU(approximate=ACTIVATIONS[activation]), nn.Linear(inner, hidden))
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(hidden, 6 * hidden))

    def forward(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """One adaLN-Zero block: gated attention and MLP, both modulated by the conditioning c (B, hidden)."""
        shift_a, scale_a, gate_a, shift_m, scale_m, gate_m = self.adaLN_modulation(c).chunk(6, dim=1)
        x = x + gate_a.unsqueeze(1) * self.attn(modulate(self.norm1(x), shift_a, scale_a))
        return x + gate_m.unsqueeze(1) * self.mlp(modulate(self.norm2(x), shift_m, scale_m))


class FinalLayer(nn.Module):
    """adaLN-modulated LayerNorm and a linear map from tokens back to patches."""
    def __init__(self, hidden: int, out: int):
        super().__init__()
        self.norm = nn.LayerNorm(hidden, elementwise_affine=False, eps=1e-6)
        self.linear = nn.Linear(hidden, out)
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(hidden, 2 * hidden))

    def forward(self, x: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """Tokens (B, N, hidden) to patches (B, N, patch·dof), modulated by c."""
        shift, scale = self.adaLN_modulation(c).chunk(2, dim=1)
        return self.linear(modulate(self.norm(x), shift, scale))


class DiT1D(nn.Module):
    """ε-prediction network: ``forward(x (B,L,dof), t (B,) long, cond (B,cond_dim)) -> ε (B,L,dof)``."""

    def __init__(self, config: DiTConfig):
        super().__init__()
        self.config = c = config
        self.x_embedder = nn.Linear(c.patch * c.dof, c.hidden)
        self.t_embedder = TimestepEmbedder(c.hidden)
        self.c_embedder = nn.Sequential(nn.Linear(c.cond_dim, c.hidden), nn.SiLU(), nn.Linear(c.hidden, c.hidden))
        pos = torch.from_numpy(sincos_1d(c.hidden, c.tokens)).float().unsqueeze(0)
        self.register_buffer("pos_embed", pos, persistent=False)
        self.blocks = nn.ModuleList(DiTBlock(c.hidden, c.heads, c.mlp_ratio, c.activation) for _ in range(c.depth))
        self.final_layer = FinalLayer(c.hidden, c.patch * c.dof)
        self.initialize_weights()

    def initialize_weights(self) -> None:
        """Xavier-uniform linears, the fixed positional embedding, and zeroed adaLN and output layers (DiT's init)."""
        def _basic_init(m: nn.Module):
            if isinstance(m, nn.Linear):
                nn.init.xavier_uniform_(m.weight)
                nn.init.zeros_(m.bias)

        self.apply(_basic_init)
        for mlp in (self.t_embedder.mlp, self.c_embedder):
            nn.init.normal_(mlp[0].weight, std=0.02)
            nn.init.normal_(mlp[2].weight, std=0.02)
        for block in self.blocks:
            nn.init.zeros_(block.adaLN_modulation[-1].weight)
            nn.init.zeros_(block.adaLN_modulation[-1].bias)
        for layer in (self.final_layer.adaLN_modulation[-1], self.final_layer.linear):
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)

    def forward(self, x: torch.Tensor, t: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """The network output for x (B, horizon, dof) at steps t (B,) given cond (B, obs_dim): same shape as x."""
        c = self.config
        B = x.shape[0]
        h = self.x_embedder(x.reshape(B, c.tokens, c.patch * c.dof)) + self.pos_embed
        cvec = self.t_embedder(t) + self.c_embedder(cond)
        for block in self.blocks:
            h = block(h, cvec)
        return self.final_layer(h, cvec).reshape(B, c.horizon, c.dof)

    def num_params(self) -> int:
        """Number of parameters."""
        return sum(p.numel() for p in self.parameters())

    def flops_per_sample(self) -> float:
        """Forward multiply-add FLOPs (2 per MAC) for one sample; training step ≈ 3x this."""
        c = self.config
        h, n, inner = c.hidden, c.tokens, int(c.hidden * c.mlp_ratio)
        per_block = n * 2 * (3 * h * h + h * h + 2 * h * inner) + 2 * 2 * n * n * h + 2 * h * 6 * h
        embed = n * 2 * c.patch * c.dof * h + 2 * (self.t_embedder.frequency_size * h + h * h)
        embed += 2 * (c.cond_dim * h + h * h)
        final = 2 * h * 2 * h + n * 2 * h * c.patch * c.dof
        return float(c.depth * per_block + embed + final)
