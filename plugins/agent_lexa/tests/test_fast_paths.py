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
                          "--repeats", "1", "--batch", "4", "--length", "10", "--run-steps", "40",
                          "--profile", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    result = json.loads(out.stdout)
    assert result["fp32_fast_vs_reference_max_rel_diff"] < 1e-4  # the fast path changes no loss
    for key in ("reference_full_update_s", "full_update_s", "wm_update_s", "imagined_steps_per_s",
                "run_env_steps_per_s", "reference_run_env_steps_per_s", "env_step_s", "act_s", "eval_s_per_goal",
                "peak_memory_mb", "replay_bytes_per_step"):
        assert result[key] > 0, key
    assert result["speedup"] == pytest.approx(result["reference_full_update_s"] / result["full_update_s"])
    assert result["run_speedup"] == pytest.approx(result["run_env_steps_per_s"]
                                                  / result["reference_run_env_steps_per_s"])
    assert 0 < result["run_fraction_of_env_speed"] < 1
    assert 0 < result["full_update_ops"] < result["reference_full_update_ops"]  # the fast path dispatches fewer ops
    assert 0 < result["profile_matmul_share"] < 1 and result["profile_top_ops"]  # --profile


def test_lambda_return_as_one_product_equals_the_recursion():
    from poel_agent_lexa import behavior

    g = torch.Generator().manual_seed(0)
    reward, value = torch.randn(15, 7, generator=g), torch.randn(16, 7, generator=g)
    try:
        behavior.RETURNS_AS_PRODUCT = False
        loop = behavior.lambda_return(reward, value, 0.95, 0.9)
        behavior.RETURNS_AS_PRODUCT = True
        product = behavior.lambda_return(reward, value, 0.95, 0.9)
    finally:
        behavior.RETURNS_AS_PRODUCT = True
    assert torch.allclose(product, loop, atol=1e-5)
    # the last target bootstraps from the last value: R_{H-1} = r + gamma ((1 - lam) v_H + lam v_H)
    assert torch.allclose(product[-1], reward[-1] + 0.95 * value[-1], atol=1e-6)


def test_op_counter_counts_forward_and_backward_operations():
    from poel_agent_lexa.op_count import count_ops

    x = torch.randn(4, 3, requires_grad=True)
    forward, _ = count_ops(lambda: (x * 2).sum())
    both, _ = count_ops(lambda: (x * 2).sum().backward())
    assert forward >= 2 and both > forward


def test_native_bf16_is_read_from_the_cpu_flags_not_from_onednn():
    from poel_agent_lexa.agent import cpu_has_native_bf16

    avx512 = "processor\t: 0\nflags\t\t: fpu sse avx2 avx512f avx512bw avx512vl\n"
    assert cpu_has_native_bf16(avx512) is False  # oneDNN emulates bf16 here: slower than fp32
    assert cpu_has_native_bf16(avx512.replace("avx512vl", "avx512vl avx512_bf16")) is True
    assert cpu_has_native_bf16(avx512.replace("avx512vl", "amx_tile amx_bf16")) is True


def test_precision_auto_follows_the_hardware_and_bad_names_fail():
    from poel_agent_lexa.agent import cpu_has_native_bf16, resolve_precision

    from poel_core.errors import ConfigError

    cpu = torch.device("cpu")
    assert resolve_precision("auto", cpu) == ("bf16" if cpu_has_native_bf16() else "fp32")
    assert resolve_precision("fp32", cpu) == "fp32" and resolve_precision("bf16", cpu) == "bf16"
    with pytest.raises(ConfigError, match="auto, fp32, bf16"):
        resolve_precision("fp16", cpu)


def _agent(fast: bool, preset: str = "cpu", seed: int = 0, extra: tuple[str, ...] = ()):
    from poel_agent_lexa.agent import LexaAgent
    from poel_trainer.run.config import resolve_config

    from poel_core.agent import EnvSpec

    cfg = resolve_config("lexa", preset, ["replay.batch=4", "replay.length=10", f"agent.fast={str(fast).lower()}",
                                          "agent.imag_starts=0", *extra])
    obs = {"proprio": ((8,), "float32"), "objects": ((3, 7), "float32")}
    spec = EnvSpec("state", obs, 5, 50, ("red_cube", "green_cube", "blue_cube"))
    return LexaAgent(spec, cfg, seed=seed), spec


@pytest.mark.parametrize(("preset", "extra"), [("cpu", ()), ("smoke", ()),  # observation and temporal rewards
                                               ("cpu", ("agent.model.prior_recon=1",))])  # the prior decoded too
def test_fast_path_updates_like_the_reference_path(preset, extra):
    """Three updates each: the joint rollout, fused optimizers and hoisted projections change no number."""
    from poel_agent_lexa import bench

    from poel_core.reward import RewardContext

    ctx = RewardContext(object_names=("red_cube", "green_cube", "blue_cube"))
    losses, params = {}, {}
    for fast in (False, True):
        agent, spec = _agent(fast, preset, extra=extra)
        batch = bench._batch(spec, 4, 10, "cpu")
        batch["is_first"][2, 6] = True  # an episode start inside a window: the masks must still apply
        losses[fast] = [agent.update_on(batch, ctx) for _ in range(3)]
        params[fast] = torch.cat([p.detach().flatten() for p in agent.achiever.actor.parameters()])
    for ref, new in zip(losses[False], losses[True], strict=True):
        assert ref.keys() == new.keys()
        for key in ref:
            assert new[key] == pytest.approx(ref[key], rel=1e-4, abs=1e-6), key
    assert torch.allclose(params[False], params[True], atol=1e-5)
    agent.set_fast(False)  # module-level switches back for the other tests
    agent.set_fast(True)


def test_joint_imagination_gives_each_actor_only_its_own_gradient():
    from poel_agent_lexa.behavior import Learner, draw_noise, imagine_jointly

    agent, _ = _agent(True)
    rssm = agent.wm.rssm
    start = rssm.initial(6, "cpu")
    goal = torch.randn(6, agent.wm.embed_dim)
    learners = [Learner(agent.explorer, lambda t: t["feat"].sum((0, 2))[None], None, (),
                        draw_noise(15, 6, 5, rssm.stoch, torch.device("cpu"))),
                Learner(agent.achiever, lambda t: t["feat"].sum((0, 2))[None], goal, (),
                        draw_noise(15, 6, 5, rssm.stoch, torch.device("cpu")))]
    explorer_traj, achiever_traj = imagine_jointly(rssm, start, learners)
    assert explorer_traj["feat"].shape == (16, 6, rssm.feat_dim) and achiever_traj["action"].shape == (15, 6, 5)
    explorer_traj["feat"].sum().backward()
    assert all(p.grad is None or not p.grad.any() for p in agent.achiever.actor.parameters())
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in agent.explorer.actor.parameters())


@pytest.mark.parametrize("dtype", [torch.float32, torch.bfloat16])
def test_exp_elu_matches_torch_elu_in_value_and_gradient(dtype):
    from poel_agent_lexa import nets
    from torch.nn import functional as F

    x = (torch.randn(300, 64, generator=torch.Generator().manual_seed(0)) * 4).to(dtype)
    x[0, :3] = torch.tensor([0.0, -1e-6, 1e-6])
    ours, ref = x.clone().requires_grad_(True), x.clone().requires_grad_(True)
    tol = 1e-6 if dtype == torch.float32 else 1e-2
    assert torch.allclose(nets._ExpELU.apply(ours), F.elu(ref), atol=tol, rtol=tol)
    grad = torch.randn(300, 64).to(dtype)
    nets._ExpELU.apply(ours).backward(grad)
    F.elu(ref).backward(grad)
    assert torch.allclose(ours.grad, ref.grad, atol=tol, rtol=tol)
    assert torch.autograd.gradcheck(nets._ExpELU.apply, (torch.randn(20, 5, dtype=torch.float64, requires_grad=True),))


def test_the_reward_terms_elu_layers_follow_the_agents_switch():
    from poel_agent_lexa import nets
    from torch import nn

    seq = nn.Sequential(nn.Linear(4, 8), nn.ELU(), nn.Sequential(nn.Linear(8, 8), nn.ELU()), nn.ELU(alpha=0.5))
    keys = list(seq.state_dict())
    assert nets.use_exp_elu(seq) == 2  # alpha 0.5 is another function: left alone
    assert isinstance(seq[1], nets.ELU) and isinstance(seq[2][1], nets.ELU) and type(seq[3]) is nn.ELU
    assert list(seq.state_dict()) == keys  # checkpoints load unchanged
    agent, _ = _agent(True)
    ensemble = agent.terms["disagreement"].net
    assert isinstance(ensemble.act, nets.ELU)


def test_the_fast_path_updates_under_bf16_autocast():
    """The paper preset's precision on CPU: the GRU's one-kernel blend must accept bf16 gates and an fp32 state."""
    import math

    from poel_agent_lexa import bench
    from poel_agent_lexa.agent import LexaAgent
    from poel_trainer.run.config import resolve_config

    from poel_core.agent import EnvSpec
    from poel_core.reward import RewardContext

    cfg = resolve_config("lexa", "smoke", ["agent.precision=bf16", "agent.imag_starts=0"])
    obs = {"proprio": ((8,), "float32"), "objects": ((3, 7), "float32")}
    spec = EnvSpec("state", obs, 5, 50, ("red_cube", "green_cube", "blue_cube"))
    agent = LexaAgent(spec, cfg, seed=0)
    assert agent.fast and agent.precision == "bf16"
    out = agent.update_on(bench._batch(spec, 2, 6, "cpu"), RewardContext(object_names=spec.object_names))
    assert all(math.isfinite(v) for v in out.values())


def test_update_profile_splits_matrix_products_from_the_rest():
    from poel_agent_lexa.update_profile import profile_update

    a, b = torch.randn(256, 256), torch.randn(256, 256)
    small = torch.randn(8)

    def products() -> None:
        for _ in range(4):
            a @ b

    def elementwise() -> None:
        for _ in range(200):
            small.exp()

    heavy = profile_update(products, updates=2, top=3)
    light = profile_update(elementwise, updates=2, top=3)
    assert heavy["profile_matmul_share"] > 0.9 and light["profile_matmul_share"] == 0.0
    assert heavy["profile_top_ops"][0]["op"] == "aten::mm"
    assert heavy["profile_top_ops"][0]["calls_per_update"] == 4
    assert light["profile_aten_events_per_update"] >= 200
    # 4 products of 2 x 256^3 flops in the measured self time: a rate, bounded by the CPU's
    assert 0 < heavy["profile_matmul_gflops"] < 20 * heavy["profile_gemm_peak_gflops"]
