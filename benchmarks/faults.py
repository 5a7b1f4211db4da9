"""Fault figures: what each failure does to a sweep and what it costs, measured on real runs.

``python benchmarks/faults.py`` runs, one after another, on a local Ray started by the sweep CLI:

1. ``kill -9`` of the trial's worker process mid-iteration (Tune restores it from its latest
   checkpoint): time from the kill to the next new iteration, iterations redone (read from the
   row where ``iterations_since_restore`` restarts at 1), duplicate ``training_iteration`` rows
   in ``progress.csv`` and steps that TensorBoard shows twice;
2. ``kill -9`` of the driver, then the same command with ``--resume``;
3. an env that raises on step (the sweeps' ``fault_injection`` option);
4. a burst of non-finite DreamerV2 losses (NaN rewards in the sampled batches): skipped and
   counted, the weights stay finite;
5. corrupted checkpoints met by ``--resume``: all but the oldest (the trial goes on from the
   oldest) and all of them (one error naming the checkpoint);
6. an env fuzz run: random and extreme actions over every registered id.

and prints a Markdown table (fault, what happens, what is lost). Every sweep is a one-seed PPO
copy of ``tune_configs/smoke.yaml`` with a checkpoint every ``CHECKPOINT_EVERY`` iterations;
nothing outside a temporary folder is written, and every process started here is stopped by
process group. Takes about 10 minutes on 2 shared cores.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable
from pathlib import Path

import numpy as np
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

CHECKPOINT_EVERY = 2
ITERATIONS = 6
ITERATION_S = 3  # min_time_s_per_iteration: long enough to land a kill mid-iteration
TIMEOUT_S = 600
FUZZ_STEPS = 100_000
TAG_VAR = "AUV_RAY_FAULT_RUN"


def _env(tag: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        PYTHONPATH=str(REPO_ROOT),
        OMP_NUM_THREADS="1",
        SDL_VIDEODRIVER="dummy",
        SDL_AUDIODRIVER="dummy",
        PYGAME_HIDE_SUPPORT_PROMPT="1",
        WANDB_MODE="disabled",
        RAY_AUTH_MODE="token",
        RAY_USAGE_STATS_ENABLED="0",
    )
    env[TAG_VAR] = tag  # inherited by Ray's workers: finds this run's processes, no one else's
    env.pop("RAY_ADDRESS", None)
    return env


def _sweep(folder: Path, name: str, edit: Callable[[dict], None] | None = None) -> Path:
    raw = yaml.safe_load((REPO_ROOT / "tune_configs" / "smoke.yaml").read_text())
    del raw["algorithms"]["dreamerv2"]
    raw.update(seeds=1, evaluation_episodes=0, max_failures=3)
    raw["checkpoint"] = {"frequency": CHECKPOINT_EVERY, "num_to_keep": 50, "at_end": True}
    raw["algorithms"]["ppo"]["reporting"] = {"min_time_s_per_iteration": ITERATION_S}
    raw["budgets"]["quick"]["stop"] = {"training_iteration": ITERATIONS}
    if edit is not None:
        edit(raw)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


class Sweep:
    """One ``python -m auv_ray.tune`` process group with its own tag and storage."""

    def __init__(self, folder: Path, sweep_file: Path, *extra: str):
        self.storage = folder / "results"
        self.tag = uuid.uuid4().hex
        self.args = ["--sweep", str(sweep_file), "--storage-path", str(self.storage), *extra]
        self.log = folder / "driver.log"
        self.proc: subprocess.Popen | None = None

    def start(self, *more: str) -> None:
        with self.log.open("a") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "auv_ray.tune", *self.args, *more],
                env=_env(self.tag),
                cwd=REPO_ROOT,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )

    def wait(self) -> int:
        try:
            return self.proc.wait(timeout=TIMEOUT_S)
        finally:
            self.kill_all()

    def kill_all(self) -> None:
        """SIGKILL what is left of this run: the driver's group and any tagged Ray process."""
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
        for pid in tagged_processes(self.tag):
            _kill(pid)

    def tensorboard_duplicates(self) -> int:
        """Steps that TensorBoard shows more than once, on the trial's most logged scalar."""
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

        trial = self.trial()
        if trial is None:
            return 0
        events = EventAccumulator(str(trial))
        events.Reload()
        tags = events.Tags()["scalars"]
        if not tags:
            return 0
        steps = max(([e.step for e in events.Scalars(tag)] for tag in tags), key=len)
        return _duplicates(steps)

    def trial(self) -> Path | None:
        experiment = self.storage / "ppo"
        trials = sorted(experiment.glob("*/params.json")) if experiment.is_dir() else []
        return trials[0].parent if trials else None

    def rows(self) -> list[dict[str, str]]:
        trial = self.trial()
        path = trial / "progress.csv" if trial else None
        if path is None or not path.is_file():
            return []
        with path.open() as f:
            return list(csv.DictReader(f))

    def iterations(self) -> list[int]:
        return [int(row["training_iteration"]) for row in self.rows()]

    def restored_from(self) -> int | None:
        """The iteration the last restore continued from (its first row restarts
        ``iterations_since_restore`` at 1), or None if the trial was never restored."""
        restarts = [
            int(row["training_iteration"]) - 1
            for row in self.rows()
            if int(row["iterations_since_restore"]) == 1 and int(row["training_iteration"]) > 1
        ]
        return restarts[-1] if restarts else None

    def wait_for(self, predicate: Callable[[], bool], what: str) -> float:
        start = time.monotonic()
        while time.monotonic() - start < TIMEOUT_S:
            if predicate():
                return time.monotonic() - start
            if self.proc is not None and self.proc.poll() is not None and not predicate():
                self.kill_all()
                raise RuntimeError(
                    f"the sweep ended before {what}:\n{self.log.read_text()[-2000:]}"
                )
            time.sleep(0.2)
        self.kill_all()  # leave no Ray behind when a fault run gives up
        raise RuntimeError(f"timed out waiting for {what}")


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def tagged_processes(tag: str, name_prefix: str = "") -> list[int]:
    """PIDs whose environment carries this run's tag (and whose command starts with a prefix)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if f"{TAG_VAR}={tag}".encode() in environ.split(b"\0") and cmdline.startswith(name_prefix):
            found.append(int(entry.name))
    return found


def _duplicates(iterations: list[int]) -> int:
    return len(iterations) - len(set(iterations))


def fault_kill_trial_worker(folder: Path) -> dict:
    sweep = Sweep(folder, _sweep(folder, "kill_worker"))
    sweep.start()
    sweep.wait_for(lambda: len(sweep.iterations()) >= CHECKPOINT_EVERY + 1, "3 iterations")
    time.sleep(ITERATION_S / 2)  # mid-iteration
    workers = tagged_processes(sweep.tag, "ray::PPO")
    for pid in workers:
        _kill(pid)
    killed = time.monotonic()
    # The driver writes the dead worker's last results a moment later; the rows stay until the
    # restored trial's first result replaces the redone ones.
    time.sleep(1.0)
    last = max(sweep.iterations())
    sweep.wait_for(lambda: max(sweep.iterations() or [0]) > last, "the next iteration")
    recover_s = time.monotonic() - killed
    code = sweep.wait()
    iterations = sweep.iterations()
    restored_from = sweep.restored_from()
    return {
        "fault": "`kill -9` of the trial's worker mid-iteration",
        "happens": f"Tune restores the trial from its latest checkpoint and finishes (exit {code})",
        "lost": f"{last - restored_from} finished iteration(s) redone "
        f"(checkpoint every {CHECKPOINT_EVERY}), the iteration in flight, {recover_s:.0f} s to "
        f"the next new iteration; {_duplicates(iterations)} duplicate rows in progress.csv, "
        f"{sweep.tensorboard_duplicates()} duplicate steps in TensorBoard",
        "killed": len(workers),
    }


def fault_kill_driver(folder: Path) -> dict:
    sweep = Sweep(folder, _sweep(folder, "kill_driver"))
    sweep.start()
    sweep.wait_for(lambda: len(sweep.iterations()) >= CHECKPOINT_EVERY + 1, "3 iterations")
    time.sleep(ITERATION_S / 2)
    os.kill(sweep.proc.pid, signal.SIGKILL)
    sweep.kill_all()  # the driver's local Ray dies with the machine it ran on
    last = max(sweep.iterations())
    started = time.monotonic()
    sweep.start("--resume")
    sweep.wait_for(lambda: max(sweep.iterations() or [0]) > last, "a new iteration after --resume")
    recover_s = time.monotonic() - started
    code = sweep.wait()
    iterations = sweep.iterations()
    return {
        "fault": "`kill -9` of the driver, then `--resume`",
        "happens": f"`--resume` continues the trial from its latest checkpoint (exit {code})",
        "lost": f"{last - sweep.restored_from()} finished iteration(s) redone, "
        f"{recover_s:.0f} s from `--resume` to the next new iteration (Ray start included); "
        f"{_duplicates(iterations)} duplicate rows in progress.csv, "
        f"{sweep.tensorboard_duplicates()} duplicate steps in TensorBoard",
    }


def fault_env_raises(folder: Path) -> dict:
    markers = folder / "markers"

    def edit(raw):
        ppo = raw["algorithms"]["ppo"]
        ppo["env_config"]["max_episode_steps"] = 40
        ppo["env_config"]["fault_injection"] = {
            "after_steps": 5,
            "episodes": [25],
            "marker_dir": str(markers),
        }

    sweep = Sweep(folder, _sweep(folder, "env_raises", edit))
    sweep.start()
    sweep.wait_for(lambda: (markers / "episode_25").is_file(), "the injected fault")
    last = max(sweep.iterations() or [0])
    recover_s = sweep.wait_for(lambda: max(sweep.iterations() or [0]) > last, "recovery")
    code = sweep.wait()
    iterations = sweep.iterations()
    restored_from = sweep.restored_from()
    redone = last - restored_from if restored_from is not None else 0
    return {
        "fault": "the env raises on step (`fault_injection`)",
        "happens": f"the trial fails and Tune restores it from its latest checkpoint (exit {code})",
        "lost": f"{redone} finished iteration(s) redone, the iteration in flight, "
        f"{recover_s:.0f} s to the next new iteration; {_duplicates(iterations)} duplicate rows, "
        f"{sweep.tensorboard_duplicates()} duplicate TensorBoard steps",
    }


def _corrupt(checkpoints: list[Path]) -> None:
    for checkpoint in checkpoints:
        for pickle_file in checkpoint.rglob("*.pkl"):
            pickle_file.write_bytes(b"corrupted")


def _corrupted_checkpoint_run(folder: Path, name: str, keep_oldest: bool) -> dict:
    """Kill the driver once it has recorded 2 checkpoints, corrupt checkpoints, ``--resume``."""

    def edit(raw):
        raw["budgets"]["quick"]["stop"] = {"training_iteration": 3 * CHECKPOINT_EVERY + 4}

    sweep = Sweep(folder, _sweep(folder, name, edit))
    sweep.start()
    # One checkpoint interval past the second checkpoint: Tune's experiment state (what
    # --resume reads) has recorded it by then.
    sweep.wait_for(
        lambda: max(sweep.iterations() or [0]) >= 3 * CHECKPOINT_EVERY, "3 checkpoint intervals"
    )
    os.kill(sweep.proc.pid, signal.SIGKILL)
    sweep.kill_all()
    last = max(sweep.iterations())
    checkpoints = sorted(sweep.trial().glob("checkpoint_*"))
    corrupted = checkpoints[1:] if keep_oldest else checkpoints
    _corrupt(corrupted)
    log_start = sweep.log.stat().st_size
    sweep.start("--resume")
    code = sweep.wait()
    resumed_log = sweep.log.read_text()[log_start:]
    restored_from = sweep.restored_from()
    fell_back = "the trial goes on from the earlier" in resumed_log
    error_files = list(sweep.trial().glob("error*.txt"))
    reason = ""
    if error_files:
        lines = [ln for ln in error_files[0].read_text().splitlines() if ln.strip()]
        reason = lines[-1].split(": ", 1)[-1][:200] if lines else ""
    what = f"{len(corrupted)} of {len(checkpoints)} checkpoints corrupted"
    what += " (all but the oldest)" if keep_oldest else " (all)"
    if restored_from is not None:
        how = "from the oldest, with a warning naming the corrupt one" if fell_back else ""
        happens = f"the trial resumed from iteration {restored_from} {how}; exit {code}"
        lost = f"{last - restored_from} iteration(s) redone"
    else:
        happens = f"the trial ends with one error: {reason}; exit {code}"
        lost = "nothing saved; the trial cannot continue (start it again)"
    return {"fault": f"{what}, then `--resume`", "happens": happens, "lost": lost}


def fault_corrupted_checkpoint(folder: Path) -> dict:
    return _corrupted_checkpoint_run(folder, "corrupt", keep_oldest=True)


def fault_corrupted_all_checkpoints(folder: Path) -> dict:
    return _corrupted_checkpoint_run(folder, "corrupt_all", keep_oldest=False)


def fault_nonfinite_burst(folder: Path, burst: int = 5) -> dict:
    import ray
    import torch

    from auv_ray.algorithms.dreamerv2 import DreamerV2Config

    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    try:
        algo = (
            DreamerV2Config()
            .environment("Pendulum-v1")
            .env_runners(num_env_runners=0, rollout_fragment_length=8)
            .training(
                model_size="nano",
                batch_size_B=4,
                batch_length_L=8,
                horizon_H=5,
                prefill_steps=64,
                training_ratio=16.0,
                replay_capacity=10_000,
            )
            .reporting(min_sample_timesteps_per_iteration=32)
            .debugging(seed=0)
            .build_algo()
        )
        algo.train()
        sample = algo.replay_buffer.sample
        poisoned = {"left": burst}

        def poisoned_sample(*args, **kwargs):
            batch = sample(*args, **kwargs)
            if poisoned["left"] > 0:
                poisoned["left"] -= 1
                batch["rewards"] = np.full_like(batch["rewards"], np.nan)
            return batch

        algo.replay_buffer.sample = poisoned_sample
        result = {}
        while poisoned["left"] > 0 or not result:
            result = algo.train()
        result = algo.train()
        skipped = result["learners"]["default_policy"]["num_nonfinite_skipped"]
        module = algo.learner_group._learner.module["default_policy"]
        finite = all(torch.isfinite(p).all() for p in module.parameters())
        updates = result["num_updates_lifetime"]
        algo.stop()
    finally:
        ray.shutdown()
    return {
        "fault": f"a burst of {burst} non-finite DreamerV2 losses",
        "happens": f"each update is skipped and counted (`num_nonfinite_skipped` = {skipped:.0f}); "
        f"weights finite: {finite}; training goes on ({updates:.0f} updates)",
        "lost": f"{burst} updates; more than `max_consecutive_nonfinite` (10) in a row stop the "
        "trial with an error",
    }


def fault_env_fuzz(folder: Path, steps: int = FUZZ_STEPS) -> dict:
    import gymnasium as gym

    from auv_ray.envs import ENV_IDS

    rng = np.random.default_rng(0)
    per_env = steps // len(ENV_IDS)
    episodes = crashes = nonfinite = 0
    started = time.monotonic()
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        env.reset(seed=int(rng.integers(1 << 30)))
        for step in range(per_env):
            kind = step % 4
            if kind == 0:
                action = rng.uniform(-1.0, 1.0, 2)
            elif kind == 1:
                action = rng.choice([-1.0, 1.0], 2)  # the corners of the action box
            elif kind == 2:
                action = rng.uniform(-1e3, 1e3, 2)  # far outside the box
            else:
                action = np.zeros(2)
            try:
                obs, reward, terminated, truncated, _ = env.step(action.astype(np.float32))
            except Exception:  # noqa: BLE001 - every exception is a finding here
                crashes += 1
                env.reset()
                continue
            flat = gym.spaces.flatten(env.observation_space, obs).astype(np.float64)
            nonfinite += int(not (np.isfinite(flat).all() and np.isfinite(reward)))
            if terminated or truncated:
                episodes += 1
                env.reset(seed=int(rng.integers(1 << 30)))
        env.close()
    took_s = time.monotonic() - started
    return {
        "fault": f"env fuzz: {per_env * len(ENV_IDS):,} random, corner, far out-of-box and zero "
        f"actions over all {len(ENV_IDS)} ids",
        "happens": f"{crashes} exceptions, {nonfinite} non-finite observations or rewards, "
        f"{episodes} episodes ended ({took_s:.0f} s)",
        "lost": "nothing",
    }


FAULTS = {
    "kill_worker": fault_kill_trial_worker,
    "kill_driver": fault_kill_driver,
    "env_raises": fault_env_raises,
    "nonfinite": fault_nonfinite_burst,
    "corrupt_checkpoint": fault_corrupted_checkpoint,
    "corrupt_all": fault_corrupted_all_checkpoints,
    "fuzz": fault_env_fuzz,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(FAULTS), action="append", help="run only these")
    parser.add_argument("--json", type=Path, help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    for name in args.only or list(FAULTS):
        with tempfile.TemporaryDirectory(prefix=f"auvray-fault-{name}-", dir="/tmp") as tmp:
            print(f"running {name} ...", file=sys.stderr, flush=True)
            started = time.monotonic()
            row = FAULTS[name](Path(tmp))
            row["wall_s"] = round(time.monotonic() - started, 1)
            rows.append(row)
            print(json.dumps(row), file=sys.stderr, flush=True)
    print("| fault | what happens | what is lost |")
    print("|---|---|---|")
    for row in rows:
        print(f"| {row['fault']} | {row['happens']} | {row['lost']} |")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
