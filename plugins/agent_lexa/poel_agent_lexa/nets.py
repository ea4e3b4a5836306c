"""Building blocks: MLPs, the 64x64 conv encoder/decoder, the action distribution."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn
from torch.nn import functional as F

#: Conv layers run in channels-last memory format (oneDNN's fast path on CPU); False is the naive reference.
CHANNELS_LAST = True
#: The decoder's first transposed conv (1x1 input) runs as the matrix product it is; False: ConvTranspose2d.
DECONV_AS_MATMUL = True


#: ELU as exp(min(x, 0)) - 1 + relu(x) with its backward written out; False: ``F.elu`` (the reference).
EXP_ELU = True


class _ExpELU(torch.autograd.Function):
    """ELU (alpha 1) from ``exp``: torch's CPU ELU evaluates ``expm1`` one element at a time.

    Measured with torch 2.14.1 on a 2-core AMD EPYC (AVX-512), one thread: ``F.elu`` on
    (5, 1920, 64) took 9.2 ms forward, ``exp`` 0.46 ms, this function 1.1 ms (2.6 ms with its
    backward, against 11.2 ms); ELU was 37% of a ``cpu``-preset update's time. ``exp(x) - 1``
    differs from ``expm1(x)`` by at most an ulp of 1 near 0 (1.2e-7 from float64 ELU, as for
    ``F.elu``). Half-precision inputs are computed in fp32 and rounded once.
    """

    @staticmethod
    def forward(ctx: Any, x: torch.Tensor) -> torch.Tensor:
        xf = x.float() if x.dtype in (torch.bfloat16, torch.float16) else x
        slope = xf.clamp(max=0).exp_()  # exp(min(x, 0)): also ELU's derivative (1 where x > 0)
        out = (slope - 1).add_(xf.relu())
        ctx.save_for_backward(slope if slope.dtype == x.dtype else slope.to(x.dtype))
        return out if out.dtype == x.dtype else out.to(x.dtype)

    @staticmethod
    def backward(ctx: Any, grad: torch.Tensor) -> torch.Tensor:
        (slope,) = ctx.saved_tensors
        return grad * slope


def elu(x: torch.Tensor) -> torch.Tensor:
    """ELU with alpha 1: the exp form on the fast path (``EXP_ELU``), ``F.elu`` otherwise."""
    return _ExpELU.apply(x) if EXP_ELU else F.elu(x)


class ELU(nn.Module):
    """:func:`elu` as a module; has no parameters, so it replaces ``nn.ELU()`` in any checkpoint."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return elu(x)


def use_exp_elu(module: nn.Module) -> int:
    """Replace every ``nn.ELU()`` (alpha 1) inside ``module`` by :class:`ELU`; returns how many.

    The agent applies it to the reward terms' networks, which come from other plugins and
    build their layers with ``nn.ELU``; the replacement follows ``EXP_ELU`` like the agent's own.
    """
    swapped = 0
    for name, child in module.named_children():
        if type(child) is nn.ELU and child.alpha == 1.0 and not child.inplace:
            setattr(module, name, ELU())
            swapped += 1
        else:
            swapped += use_exp_elu(child)
    return swapped


def _layout(x: torch.Tensor) -> torch.Tensor:
    return x.contiguous(memory_format=torch.channels_last) if CHANNELS_LAST else x.contiguous()


def mlp(inp: int, out: int, units: int, layers: int, act: type[nn.Module] = ELU,
        norm: bool = False) -> nn.Sequential:
    """``layers`` hidden layers of ``units`` (LayerNorm before the activation if ``norm``), then a linear output."""
    mods: list[nn.Module] = []
    size = inp
    for _ in range(layers):
        mods += [nn.Linear(size, units)] + ([nn.LayerNorm(units)] if norm else []) + [act()]
        size = units
    if out:
        mods.append(nn.Linear(size, out))
    return nn.Sequential(*mods)


class ConvEncoder(nn.Module):
    """(..., 64, 64, 3) uint8 -> (..., 1024): 4 convs, kernel 4, stride 2, depth 32/64/128/256, ELU."""

    def __init__(self, depth: int = 32) -> None:
        super().__init__()
        chans = [3, depth, 2 * depth, 4 * depth, 8 * depth]
        self.convs = nn.ModuleList(nn.Conv2d(a, b, 4, 2) for a, b in zip(chans[:-1], chans[1:], strict=True))
        self.out_dim = 8 * depth * 4

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        lead = image.shape[:-3]
        x = image.reshape(-1, *image.shape[-3:]).permute(0, 3, 1, 2).float() / 255.0 - 0.5  # (N, 3, 64, 64)
        x = _layout(x)
        for conv in self.convs:
            x = elu(conv(x))
        return x.reshape(*lead, -1)  # (..., 1024)


class ConvDecoder(nn.Module):
    """(..., F) -> (..., 64, 64, 3) image mean in [-0.5, 0.5] units: dense, 1x1x1024, transposed convs 5,5,6,6."""

    def __init__(self, feat: int, depth: int = 32) -> None:
        super().__init__()
        self.fc = nn.Linear(feat, 32 * depth)
        chans = [32 * depth, 4 * depth, 2 * depth, depth, 3]
        kernels = [5, 5, 6, 6]
        self.deconvs = nn.ModuleList(
            nn.ConvTranspose2d(a, b, k, 2) for a, b, k in zip(chans[:-1], chans[1:], kernels, strict=True)
        )

    def forward(self, feat: torch.Tensor) -> torch.Tensor:
        lead = feat.shape[:-1]
        x = self.fc(feat.reshape(-1, feat.shape[-1]))  # (N, 1024)
        for i, deconv in enumerate(self.deconvs):
            x = self._first(x, deconv) if i == 0 else deconv(x)
            if i < len(self.deconvs) - 1:
                x = elu(x)
        return x.permute(0, 2, 3, 1).reshape(*lead, 64, 64, 3)

    @staticmethod
    def _first(x: torch.Tensor, deconv: nn.ConvTranspose2d) -> torch.Tensor:
        """The transposed conv of a 1x1 map: (N, C) -> (N, C', k, k).

        out[n, c', i, j] = sum_c x[n, c] w[c, c', i, j] + b[c'].

        On a 1x1 input every output pixel sees exactly one input pixel, so the
        layer is one matrix product; oneDNN's transposed conv spends 10x longer
        on it (forward and backward) than the GEMM does.
        """
        if not DECONV_AS_MATMUL:
            return deconv(_layout(x[:, :, None, None]))
        cin, cout, k, _ = deconv.weight.shape
        y = F.linear(x, deconv.weight.reshape(cin, cout * k * k).t())  # (N, C' k k)
        y = y.reshape(-1, cout, k, k) + deconv.bias[:, None, None]
        return _layout(y)


class Actor(nn.Module):
    """Tanh-mean Gaussian clipped to [-1, 1] with a straight-through gradient; std = 2 sigmoid(x/2) + 0.1."""

    def __init__(self, inp: int, action_dim: int, units: int, layers: int, norm: bool = False) -> None:
        super().__init__()
        self.net = mlp(inp, 2 * action_dim, units, layers, norm=norm)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, std = self.net(x).chunk(2, -1)
        return torch.tanh(mean), 2 * torch.sigmoid(std / 2) + 0.1

    @staticmethod
    def sample(mean: torch.Tensor, std: torch.Tensor, noise: torch.Tensor | None = None) -> torch.Tensor:
        """Reparameterised sample kept in [-1, 1]; the clip passes the gradient straight through.

        ``noise``: the standard normal draw (same shape as ``mean``), when drawn beforehand.
        """
        x = mean + std * (torch.randn_like(mean) if noise is None else noise)
        return x + (x.clamp(-0.999, 0.999) - x).detach()

    @staticmethod
    def entropy(std: torch.Tensor) -> torch.Tensor:
        """Entropy of the unclipped Gaussian (the truncation's correction is ignored), summed over dims."""
        return (0.5 * torch.log(2 * torch.pi * torch.e * std.pow(2))).sum(-1)
