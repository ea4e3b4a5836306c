"""The fast paths compute what the plain layers compute."""

from __future__ import annotations

import sys

import pytest
import torch
from poel_agent_lexa import nets
from poel_agent_lexa.memory import keep_freed_memory


def test_first_deconv_as_matmul_matches_conv_transpose(monkeypatch):
    torch.manual_seed(0)
    dec = nets.ConvDecoder(feat=40, depth=4)
    feat = torch.randn(6, 40, requires_grad=True)
    outs, grads = [], []
    for fast in (True, False):
        monkeypatch.setattr(nets, "DECONV_AS_MATMUL", fast)
        dec.zero_grad()
        feat.grad = None
        y = dec(feat)  # (6, 64, 64, 3)
        (y * torch.linspace(-1, 1, y.numel()).reshape(y.shape)).sum().backward()
        outs.append(y.detach())
        grads.append((feat.grad.clone(), dec.deconvs[0].weight.grad.clone(), dec.deconvs[0].bias.grad.clone()))
    assert outs[0].shape == (6, 64, 64, 3)
    assert torch.allclose(outs[0], outs[1], atol=1e-5)
    for a, b in zip(grads[0], grads[1], strict=True):
        assert torch.allclose(a, b, rtol=1e-4, atol=1e-5)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt is a Linux capability")
def test_keep_freed_memory_applies_once_and_tensors_still_work():
    assert keep_freed_memory() is True
    assert keep_freed_memory() is True  # idempotent
    a = torch.ones(4_000_000)
    del a
    b = torch.zeros(4_000_000)  # a reused block must still come back zeroed by torch, not by the kernel
    assert float(b.abs().sum()) == 0.0


def test_bench_agent_reports_equal_losses_and_every_figure():
    import json
    import subprocess

    out = subprocess.run([sys.executable, "-m", "poel_core", "bench", "agent", "--config", "smoke", "--compare",
                          "--repeats", "1", "--batch", "4", "--length", "10", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    assert result["fp32_fast_vs_naive_max_rel_diff"] < 1e-4  # the fast path changes no loss
    for key in ("naive_full_update_s", "full_update_s", "wm_update_s", "imagined_steps_per_s", "run_env_steps_per_s",
                "peak_memory_mb", "replay_bytes_per_step"):
        assert result[key] > 0, key
    assert result["speedup"] == pytest.approx(result["naive_full_update_s"] / result["full_update_s"])


def test_precision_auto_follows_the_hardware_and_bad_names_fail():
    from poel_agent_lexa.agent import resolve_precision

    from poel_core.errors import ConfigError

    cpu = torch.device("cpu")
    native = torch.ops.mkldnn._is_mkldnn_bf16_supported()
    assert resolve_precision("auto", cpu) == ("bf16" if native else "fp32")
    assert resolve_precision("fp32", cpu) == "fp32" and resolve_precision("bf16", cpu) == "bf16"
    with pytest.raises(ConfigError, match="auto, fp32, bf16"):
        resolve_precision("fp16", cpu)
