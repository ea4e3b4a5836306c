"""The run loop: collect, update, evaluate, checkpoint, for any agent over any simulator.

Schedule (all counts are env steps): the first ``run.prefill`` steps take
uniform random actions; then ``run.pretrain`` updates run once, and one
update follows every ``run.train_every`` steps. Evaluation on the goal suite
runs every ``run.eval_every`` steps (0: only at the end) and a checkpoint is
written every ``run.checkpoint_every`` steps, both at episode boundaries, so
a checkpoint never holds a half episode and a killed run loses at most the
steps since its last checkpoint.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.agent import EnvSpec, EpisodePlan
from poel_core.errors import ConfigError, PoelError
from poel_core.registry import RunHooks
from poel_core.reward import RewardContext
from poel_core.task import DEFAULT_TASK, get_task

from ..purpose_run import PURPOSE_KEYS
from . import agentfile, checkpoint, metrics
from .config import resolve_config
from .evaluate import evaluate, select_goals
from .replay import Replay
from .rundir import RunDir


class NonFiniteLoss(PoelError):
    """An update produced NaN or inf; the run stops before checkpointing it."""


@dataclass
class RunOptions:
    """Everything ``poel run`` passes in.

    ``relevant``: purpose-relevant object names (in the reward context and for
    ``env.init=near_relevant``); ``detected``: detected object names (for
    ``env.init=near_detected``); ``callbacks``: this run's own run-hook
    implementations, objects with ``@hookimpl`` methods named after
    :data:`poel_core.hookspecs.RUN_HOOKS` (``poel_run_start``,
    ``poel_step_fields``, ``poel_episode_end``, ``poel_run_end``), called
    after those of the installed plugins.
    """

    sim: str
    agent: str
    preset: str = "smoke"
    steps: int = 1000
    seed: int = 0
    logdir: str = "runs/run"
    resume: bool = False
    overrides: Sequence[str] = ()
    device: str = "cpu"
    progress: bool = True
    relevant: Sequence[str] = ()
    detected: Sequence[str] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)
    callbacks: Sequence[Any] = ()
    config: Mapping[str, Any] | None = None  # a resolved config instead of preset + overrides
    #: backend options by section (``{"sim": {...}}``, see :mod:`poel_core.options`), saved in run.json
    options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    #: the task (a ``poel_tasks`` record's name), saved in run.json; a run.json without one means ``tabletop``
    task: str = DEFAULT_TASK


def _preset_defaults(opts: RunOptions) -> dict[str, Any]:
    """What a key absent from an old run.json meant: the preset without overrides (flat, ``config.``-prefixed),
    and the task every run had before runs recorded theirs."""
    from poel_core.config import flatten

    from .config import resolve_config

    try:
        return flatten(resolve_config(opts.agent, opts.preset, []), "config.") | {"task": DEFAULT_TASK}
    except ConfigError:  # a run given a resolved config of its own: no preset to take defaults from
        return {"task": DEFAULT_TASK}


def make_env(sim: str, cfg: Mapping[str, Any], sim_options: Mapping[str, Any] | None = None,
             task: str = DEFAULT_TASK) -> Any:
    """The environment of task ``task`` over simulator ``sim`` (the task comes from the registry, its scene with it)."""
    env_cfg = cfg["env"]
    return get_task(task).make_env(sim, obs_mode=env_cfg["obs_mode"], episode_length=env_cfg["episode_length"],
                                   sim_options=dict(sim_options or {}))


def make_agent(name: str, spec: EnvSpec, cfg: Mapping[str, Any], device: str, seed: int) -> Any:
    from poel_core.registry import get_registry

    return get_registry().create("agent", name, spec=spec, config=dict(cfg), device=device, seed=seed)


def _record(obs: Mapping[str, np.ndarray], action: np.ndarray, info: Mapping[str, Any], first: bool,
            explore: bool, names: Sequence[str], heights: Mapping[str, float]) -> dict[str, np.ndarray]:
    rec = {k: np.asarray(v) for k, v in obs.items()}
    rec["action"] = np.asarray(action, dtype=np.float32)
    rec["is_first"] = np.bool_(first)
    rec["explore"] = np.uint8(explore)
    rec["ee_position"] = np.asarray(info["ee_position"], dtype=np.float32)
    rec["object_positions"] = np.stack([info["object_positions"][n] for n in names]).astype(np.float32)  # (N, 3)
    rec["initial_heights"] = np.array([heights[n] for n in names], dtype=np.float32)  # (N,)
    return rec


def _count_start(counters: dict[str, Any], start: str) -> None:
    """Episodes started so far near each object (or at ``home``): logged as ``starts/<name>``, checkpointed.

    Near-object starts draw one object of the pool per episode; these counts
    are the record of which, and they show a purpose change switch the pool.
    """
    starts = counters.setdefault("starts", {})
    starts[start] = int(starts.get(start, 0)) + 1


def _reset_options(cfg: Mapping[str, Any], opts: RunOptions, rng: np.random.Generator) -> dict[str, Any]:
    init = cfg["env"]["init"]
    if init == "home":
        return {}
    pool = list(opts.relevant if init == "near_relevant" else opts.detected)
    if not pool:
        raise ConfigError(f"env.init={init} needs {'relevant' if init == 'near_relevant' else 'detected'} objects",
                          "give a purpose that selects objects, or set env.init=home")
    return {"init": "near", "object": pool[int(rng.integers(len(pool)))]}


class _Progress:
    """tqdm over env steps with updates/s, main losses and the last evaluation.

    Output never costs data: a bar or a stdout that fails (a closed pipe,
    ``poel run ... | head -1``) is switched off and the run goes on to its
    final checkpoint; ``failed`` keeps the first such error.
    """

    def __init__(self, total: int, initial: int, enabled: bool) -> None:
        self.bar = None
        self.failed: str | None = None
        self.last = initial
        if enabled:
            self._guard(lambda: setattr(self, "bar", _tqdm(total, initial)))

    def _guard(self, show: Callable[[], Any]) -> None:
        if self.failed is not None:
            return
        try:
            show()
        except Exception as exc:  # OSError of a closed pipe, or anything a progress bar raises
            self.failed, self.bar = f"{type(exc).__name__}: {exc}", None

    def update(self, step: int, postfix: Mapping[str, Any]) -> None:
        if self.bar is not None:
            bar = self.bar
            self._guard(lambda: (bar.update(step - self.last), bar.set_postfix(postfix, refresh=False)))
        self.last = step

    def write(self, text: str) -> None:
        bar = self.bar
        self._guard(lambda: bar.write(text) if bar is not None else print(text, flush=True))

    def close(self) -> None:
        if self.bar is not None:
            self._guard(self.bar.close)


def _tqdm(total: int, initial: int) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True, smoothing=0.05)


def _check_finite(values: Mapping[str, float], step: int, last_ckpt: str | None) -> None:
    bad = [k for k, v in values.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        where = f"the last good checkpoint is {last_ckpt}" if last_ckpt else "no checkpoint was written yet"
        raise NonFiniteLoss(f"non-finite {', '.join(bad)} at env step {step}; the run stopped ({where})",
                            "lower the learning rates or check the inputs, then resume")


def _main_losses(values: Mapping[str, float], keys: Sequence[str]) -> dict[str, str]:
    return {k.split("/")[-1] if len(keys) < 2 else k: f"{values[k]:.3g}" for k in keys if k in values}


def run(opts: RunOptions) -> dict[str, Any]:
    """Train (or continue) one run; returns the final evaluation.

    The run directory's lock is held throughout, so two processes never write one run.
    """
    cfg = dict(opts.config) if opts.config is not None else resolve_config(opts.agent, opts.preset, opts.overrides)
    if isinstance(opts.steps, bool) or not isinstance(opts.steps, int) or opts.steps <= 0:
        raise ConfigError(f"--steps {opts.steps} trains nothing", "give a positive whole number of env steps")
    rd = RunDir(opts.logdir)
    with rd.lock():
        return _run_locked(opts, cfg, rd)


def _run_locked(opts: RunOptions, cfg: dict[str, Any], rd: RunDir) -> dict[str, Any]:
    hooks = RunHooks(opts.callbacks)  # installed plugins' run hooks + this run's callbacks; a bad one fails now
    task = get_task(opts.task)  # an unknown task is a one-line error naming the installed ones, before any work
    meta = {"sim": opts.sim, "agent": opts.agent, "task": opts.task, "seed": int(opts.seed), "config": cfg}
    if any(opts.options.values()):  # a run without backend options keeps the run.json it always had
        meta["options"] = {k: dict(v) for k, v in opts.options.items() if v}
    # a missing or different run to resume fails before any work
    # ... except the purpose, which a resume may change (it takes effect from the resumed step on)
    resumed = rd.prepare(meta, True, may_change=PURPOSE_KEYS, defaults=_preset_defaults(opts)) if opts.resume \
        else False
    # env and agent first: a config the agent refuses fails before a new run directory is written
    env = make_env(opts.sim, cfg, opts.options.get("sim"), opts.task)
    try:
        select_goals(env.scene, cfg["run"]["eval_goals"], task)  # a bad goal list fails now, not after training
        spec = EnvSpec.from_env(env)
        agent = make_agent(opts.agent, spec, cfg, opts.device, opts.seed)
        if not opts.resume:
            rd.prepare(meta, False)
    except BaseException:
        env.close()
        raise
    names = spec.object_names
    run_cfg, env_cfg, rep_cfg = cfg["run"], cfg["env"], cfg["replay"]
    replay = Replay(rd.replay, rep_cfg["capacity"], rep_cfg["on_disk"])
    rng = np.random.default_rng(opts.seed)
    counters = {"step": 0, "episode": 0, "updates": 0, "pretrained": False, "last_eval": -1, "wall": 0.0}
    last_ckpt: str | None = None
    if resumed:
        found = checkpoint.load_latest(rd.checkpoints)
        if found is not None:
            path, _, state = found

            def restore_rest(saved: Mapping[str, Any]) -> None:
                rng.bit_generator.state = saved["rng"]
                counters.update(dict(saved["counters"]))
                replay.restore(saved["replay"], prune=True)

            checkpoint.restore(path, state, agent.load_state_dict, restore_rest)  # a bad one is one line
            last_ckpt = path.name
            metrics.truncate_after(rd.metrics, counters["step"], rd.tb)
        else:
            replay.prune(())
            metrics.truncate_after(rd.metrics, -1, rd.tb)
    hooks.call("poel_run_start", rundir=rd, config=cfg, step=counters["step"], resumed=resumed)
    context = RewardContext(relevant=tuple(opts.relevant), object_names=names, extra=dict(opts.extra))
    # the object columns the purpose reward terms select, logged so a purpose change shows in metrics.jsonl
    columns = {f"purpose/column/{n}": float(n in context.relevant) for n in names} if context.relevant else {}
    log = metrics.MetricsLog(rd.metrics, rd.tb)
    progress = _Progress(opts.steps, counters["step"], opts.progress)
    if resumed and last_ckpt:
        progress.write(f"resumed {rd.path} from {last_ckpt} at env step {counters['step']}")
    repeat = int(env_cfg["action_repeat"])
    progress_keys = list(getattr(agent, "progress_keys", ()))
    pending: dict[str, list[float]] = {}
    last_log = counters["step"]
    t_start, upd_t, upd_n = time.time(), 0.0, 0
    t_log = t_start
    wall0 = counters["wall"]
    last_eval: dict[str, Any] | None = None

    def do_eval(step: int) -> dict[str, Any]:
        from ..report import video

        # goal image and final frame of every goal, every frame of a few episodes: TensorBoard and RUN/media/
        recorder = video.MediaRecorder(chooser=video.first_of_each_category())
        result = evaluate(env, agent, run_cfg["eval_episodes"], run_cfg["eval_goals"], seed=10_000 + step,
                          action_repeat=repeat, recorder=recorder, task=task)
        rd.write_json(f"eval/step_{step:010d}.json", {"step": step, **result})
        log.log(step, {f"eval/{k}": v for k, v in result["categories"].items()}
                | {f"eval_distance/{k}": v for k, v in result.get("category_distances", {}).items()})
        video.save_training(rd.path, step, recorder.episodes, log)
        counters["last_eval"] = step
        return result

    def do_checkpoint(step: int) -> str:
        counters["wall"] = wall0 + time.time() - t_start
        state = {"agent": agent.state_dict(), "replay": replay.state(), "rng": rng.bit_generator.state,
                 "counters": dict(counters)}
        path = checkpoint.save(rd.checkpoints, step, state, keep=run_cfg["keep_checkpoints"],
                               keep_every=int(run_cfg.get("keep_every", 0)))
        keep: set[int] = set()
        for p in checkpoint.list_checkpoints(rd.checkpoints):
            try:
                keep |= set(json.loads((p / "state.json").read_text())["state"]["replay"]["ids"])
            except (OSError, ValueError, KeyError):
                continue
        replay.prune(keep)
        return path.name

    limit = float(run_cfg.get("time_limit", 0))
    stop = False
    rd.clear_complete()  # rewritten below once this call's final checkpoint is on disk
    try:
        while counters["step"] < opts.steps and not stop:
            step0 = counters["step"]
            prefill = step0 < run_cfg["prefill"]
            plan = EpisodePlan("explore") if prefill else agent.plan_episode(counters["episode"], replay, rng)
            ep_seed = int(opts.seed) * 1_000_003 + int(counters["episode"])
            reset = _reset_options(cfg, opts, rng)
            obs, info = env.reset(seed=ep_seed, options=dict(reset))
            _count_start(counters, reset.get("object", "home"))
            heights = env.initial_heights
            zero = np.zeros(spec.action_dim, dtype=np.float32)
            rec = _record(obs, zero, info, True, plan.mode == "explore", names, heights)
            rec.update(hooks.merged("poel_step_fields", info=info, plan=plan))
            replay.add(rec)
            state = None
            for _ in range(spec.episode_length):
                if counters["step"] < run_cfg["prefill"]:
                    action = rng.uniform(-1, 1, spec.action_dim).astype(np.float32)
                else:
                    action, state = agent.act(obs, state, mode=plan.mode, goal=plan.goal)
                truncated = False
                for _ in range(repeat):
                    obs, _, _, truncated, info = env.step(action)
                    counters["step"] += 1
                    if truncated:
                        break
                rec = _record(obs, action, info, False, plan.mode == "explore", names, heights)
                rec.update(hooks.merged("poel_step_fields", info=info, plan=plan))
                replay.add(rec)
                step = counters["step"]
                if step >= run_cfg["prefill"] and replay.num_episodes > 0:
                    n = 0
                    if not counters["pretrained"]:
                        n, counters["pretrained"] = int(run_cfg["pretrain"]), True
                    elif step % run_cfg["train_every"] < repeat:
                        n = 1
                    for _ in range(n):
                        t0 = time.time()
                        values = agent.update(replay, context)
                        upd_t += time.time() - t0
                        upd_n += 1
                        counters["updates"] += 1
                        _check_finite(values, step, last_ckpt)
                        for k, v in values.items():
                            pending.setdefault(k, []).append(float(v))
                if truncated or step >= opts.steps:
                    break
            replay.end_episode()
            counters["episode"] += 1
            step = counters["step"]
            summary = {"episode/mode_" + plan.mode: 1.0, "episode/length": float(step - step0),
                       **{f"starts/{k}": float(v) for k, v in counters["starts"].items()}, **columns}
            summary.update(hooks.merged("poel_episode_end", summary=dict(summary), step=step))
            wall = wall0 + time.time() - t_start
            final = stop = step >= opts.steps or (limit > 0 and wall >= limit)
            if step - last_log >= run_cfg["log_every"] or final:
                now = time.time()
                row = {k: float(np.mean(v)) for k, v in pending.items()}
                row |= summary | {"updates": counters["updates"], "episodes": counters["episode"], "perf/wall_s": wall,
                                  "perf/updates_per_s": upd_n / upd_t if upd_t else 0.0,
                                  "perf/env_steps_per_s": (step - last_log) / max(now - t_log, 1e-9)}
                log.log(step, row)
                pending, last_log, t_log = {}, step, now
            every = int(run_cfg["eval_every"])
            due = every > 0 and step >= run_cfg["prefill"] and step // every > max(counters["last_eval"], 0) // every
            if due or (final and counters["last_eval"] != step):
                last_eval = do_eval(step)
                progress.write(f"step {step}: eval " + ", ".join(f"{k} {v:.2f}" for k, v in
                                                                last_eval["categories"].items()))
            if step // int(run_cfg["checkpoint_every"]) > step0 // int(run_cfg["checkpoint_every"]) or final:
                last_ckpt = do_checkpoint(step)
                if not final:  # resuming starts a fresh simulator (PyBullet keeps traces of past contacts
                    env.close()  # through a reset): so does the run itself, and resumes stay bit-exact
                    env = make_env(opts.sim, cfg, opts.options.get("sim"), opts.task)
            postfix = {"upd/s": f"{upd_n / upd_t:.2f}" if upd_t else "-"}
            postfix |= _main_losses({k: v[-1] for k, v in pending.items()}, progress_keys)
            if last_eval is not None:
                postfix["eval"] = f"{last_eval['categories']['all']:.2f}"
            progress.update(step, postfix)
        if counters["step"] >= opts.steps or stop:  # the final checkpoint is on disk: only now is the run complete
            rd.mark_complete(counters["step"], last_ckpt, "steps" if counters["step"] >= opts.steps else "time_limit")
        if last_eval is None:
            last_eval = _latest_eval(rd)
        hooks.call("poel_run_end", rundir=rd, step=counters["step"], result=last_eval)
        return last_eval or {}
    finally:
        progress.close()
        log.close()
        env.close()


def _latest_eval(rd: RunDir) -> dict[str, Any] | None:
    files = sorted(rd.evals.glob("step_*.json")) if rd.evals.exists() else []
    return json.loads(files[-1].read_text()) if files else None


def evaluate_run(logdir: str | Path, episodes: int = 1, device: str = "cpu",
                 progress: Callable[[str], None] | None = None, start: str | None = None,
                 recorder: Any = None, sets: Sequence[str] = (), task: str | None = None) -> dict[str, Any]:
    """Evaluate a run directory's latest checkpoint, or an agent file, on the goal suite (from home or ``start``).

    ``recorder``: a :class:`poel_trainer.run.evaluate.Recorder` that receives frames (for ``poel eval --video``).
    ``sets``: ``sim.KEY=VALUE`` items that change the run's saved simulator options for this evaluation.
    ``task``: the task to evaluate on; None: the one the run recorded (``tabletop`` when it recorded none).
    """
    if episodes < 1:
        raise ConfigError(f"--episodes {episodes} evaluates nothing", "give at least 1 episode per goal")
    meta, name, step, load = _trained(logdir)
    cfg = meta["config"]
    task = task or meta.get("task") or DEFAULT_TASK
    get_task(task)  # an unknown --task fails before the simulator is built
    env = make_env(meta["sim"], cfg, _eval_sim_options(meta, sets), task)
    try:
        agent = make_agent(meta["agent"], EnvSpec.from_env(env), cfg, device, int(meta["seed"]))
        load(agent)
        cubes = [c.name for c in env.scene.cubes]
        if start is not None and start not in cubes:
            raise ConfigError(f"--start {start!r} is not a cube of the scene", f"choose one of: {', '.join(cubes)}")
        result = evaluate(env, agent, episodes, cfg["run"]["eval_goals"], seed=20_000,
                          action_repeat=int(cfg["env"]["action_repeat"]), start=start, recorder=recorder,
                          task=get_task(task))
    finally:
        env.close()
    return {"run": str(Path(logdir)), "checkpoint": name, "step": step, "sim": meta["sim"], "agent": meta["agent"],
            "task": task, **result}


def _eval_sim_options(meta: Mapping[str, Any], sets: Sequence[str]) -> dict[str, Any]:
    """The run's saved simulator options (run.json), with ``--set sim.KEY=V`` of ``poel eval`` over them."""
    from poel_core.options import resolve_all, split

    backend_sets, rest = split(sets)
    if rest:
        raise ConfigError(f"poel eval takes backend options only, not {rest[0]!r}",
                          "evaluate with the run's own config; give --set sim.KEY=VALUE to change the simulator")
    return resolve_all(backend_sets, {"sim": meta["sim"]}, saved=meta.get("options"))["sim"]


def _trained(source: str | Path) -> tuple[dict[str, Any], str, int, Callable[[Any], None]]:
    """A run directory's latest checkpoint, or an agent file: (run meta, name, env step, load into an agent)."""
    if agentfile.is_agent_file(source):
        shipped = agentfile.read(source)
        meta = {"sim": shipped.sim, "agent": shipped.agent, "seed": shipped.seed, "config": shipped.config,
                "options": shipped.options, "task": shipped.task}
        return meta, shipped.path.name, shipped.step, lambda agent: agent.load_network_state(shipped.networks)
    rd = RunDir(source)
    meta = rd.read()
    path, step, state = checkpoint.require_latest(rd.path)
    # a checkpoint that does not fit the run's agent is a one-line error, as on --resume
    return meta, path.name, step, lambda agent: checkpoint.restore(path, state, agent.load_state_dict, lambda s: None)
