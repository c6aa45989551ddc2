"""``vtenv train``: SB3 training of a yaw-damper controller from an experiment file.

A run directory holds (written as the run goes; a run that stops early keeps what it had):

* ``config.yaml``: the resolved experiment (algo, seeds, held-out seeds, the env-id entry);
* ``command.txt``: the command line that started the run;
* ``run.json``: vtenv / SB3 / torch / gymnasium versions, git commit, seeds, start time; at the
  end the wall time, env steps, steps/s and the last and best validation results;
* ``model.zip``: the final SB3 model; ``vecnormalize.pkl``: its observation normalisation
  (SB3 ``VecNormalize.save``);
* ``best/``: model.zip, vecnormalize.pkl and config.yaml of the best validation (a policy
  directory of its own);
* ``evaluations.json``: every validation of the callback (steps, mean return, hunting share,
  lateral force and frame acceleration r.m.s.);
* ``tb/``: TensorBoard logs (``tensorboard --logdir RUN/tb``).

A *policy directory* is any directory with model.zip, config.yaml and (when the run normalised
observations) vecnormalize.pkl: the run directory, its ``best/``, or a shipped policy under
``agents/policies/``. :class:`TrainedPolicy` loads one and offers SB3's ``predict`` on raw
environment observations (normalising them with the saved statistics).
"""

from __future__ import annotations

import json
import pickle
import platform
import shutil
import sys
import time
import zipfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import yaml

from agents.evaluation import aggregate, run_episode
from agents.experiment import Experiment, algorithm_class, experiment_from_mapping

POLICY_FILES = ("model.zip", "config.yaml")


def make_env(env_id: str, env_kwargs: dict):
    """``gymnasium.make(env_id, **env_kwargs)`` (vtenv registers its ids on import)."""
    import gymnasium as gym

    import vtenv  # noqa: F401  (registers the ids)

    env = gym.make(env_id, **env_kwargs)
    env.unwrapped._vtenv_kwargs = dict(env_kwargs)  # for the evaluation report
    return env


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    import vtenv

    versions = {
        "vtenv": vtenv.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
    try:
        import sb3_contrib

        versions["sb3_contrib"] = sb3_contrib.__version__
    except ImportError:
        pass
    return versions


def _git(*args: str) -> str | None:
    import subprocess

    try:
        out = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _git_commit() -> str | None:
    return _git("rev-parse", "HEAD") or None


def _git_dirty() -> bool | None:
    """True when the source tree has uncommitted changes (the commit alone is not the code)."""
    status = _git("status", "--porcelain", "--untracked-files=no")
    return None if status is None else bool(status)


# ------------------------------------------------------------------------------------------------
# A saved policy
# ------------------------------------------------------------------------------------------------


class PolicyFileError(ValueError):
    """A policy directory whose files exist but cannot be loaded (truncated, corrupt)."""


def _unreadable_zip(path: Path) -> str | None:
    """Why ``path`` is not a complete zip archive (e.g. a truncated copy), or None."""
    if not zipfile.is_zipfile(path):
        return f"not a complete zip archive ({path.stat().st_size} bytes; truncated?)"
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError) as error:
        return f"a damaged zip archive ({error})"
    return None if bad is None else f"a damaged zip archive (entry {bad!r} fails its CRC)"


class TrainedPolicy:
    """A policy directory (model.zip, config.yaml, vecnormalize.pkl) with SB3's ``predict``.

    ``predict`` takes raw environment observations, normalises them with the saved
    ``VecNormalize`` statistics (frozen: evaluation never updates them) and calls the model.
    """

    def __init__(self, directory: str | Path, device: str = "cpu"):
        directory = Path(directory)
        if directory.is_file() and directory.name == "model.zip":
            directory = directory.parent
        missing = [f for f in POLICY_FILES if not (directory / f).is_file()]
        if missing:
            raise FileNotFoundError(
                f"policy {str(directory)!r}: no {missing[0]}; expected a run directory of "
                "vtenv train (model.zip, config.yaml, vecnormalize.pkl)"
            )
        self.directory = directory
        raw = yaml.safe_load((directory / "config.yaml").read_text())
        raw = {k: v for k, v in raw.items() if k not in ("source", "training_first_reset_seeds")}
        raw.get("evaluation", {}).pop("seeds", None)
        self.experiment: Experiment = experiment_from_mapping(raw, str(directory / "config.yaml"))
        cls = algorithm_class(self.experiment.algo)
        model = directory / "model.zip"
        unreadable = _unreadable_zip(model)
        if unreadable:
            raise PolicyFileError(
                f"policy {str(directory)!r}: model.zip is {unreadable}; expected the model.zip "
                "that vtenv train wrote (copy it again)"
            )
        try:
            self.model = cls.load(model, device=device)
        except (AssertionError, ValueError, KeyError, EOFError, OSError, RuntimeError,
                zipfile.BadZipFile) as error:  # fmt: skip
            # SB3 asserts on a zip without its data entry, torch raises on a damaged tensor file
            reason = (str(error).splitlines() or ["-"])[0]
            raise PolicyFileError(
                f"policy {str(directory)!r}: model.zip is not a {self.experiment.algo} model SB3 "
                f"can load ({type(error).__name__}: {reason}); expected the model.zip that vtenv "
                "train wrote"
            ) from None
        norm = directory / "vecnormalize.pkl"
        self.normalizer = None
        if norm.is_file():
            try:
                with norm.open("rb") as fh:
                    self.normalizer = pickle.load(fh)  # VecNormalize without its venv
            except (pickle.UnpicklingError, EOFError, AttributeError, ImportError) as error:
                raise PolicyFileError(
                    f"policy {str(directory)!r}: vecnormalize.pkl cannot be read "
                    f"({type(error).__name__}); expected the file that vtenv train wrote"
                ) from None
            self.normalizer.training = False
        elif self.experiment.normalize is not None:
            raise FileNotFoundError(
                f"policy {str(directory)!r}: the experiment normalises observations but "
                "vecnormalize.pkl is missing"
            )
        self.recurrent = self.experiment.algo == "ppo_lstm"

    @property
    def env_kwargs(self) -> dict:
        """The environment the policy was validated on (training + evaluation overrides)."""
        return self.experiment.eval_env_kwargs

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.normalizer is None:
            return obs
        return self.normalizer.normalize_obs(obs).astype(np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = self.normalize(np.asarray(observation, dtype=np.float32))
        if self.recurrent:
            return self.model.predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )
        return self.model.predict(obs, deterministic=deterministic)

    def __repr__(self) -> str:
        return f"TrainedPolicy({str(self.directory)!r}, algo={self.experiment.algo})"


# ------------------------------------------------------------------------------------------------
# The validation callback
# ------------------------------------------------------------------------------------------------


def _validation_callback(experiment: Experiment, run_dir: Path, log):
    from stable_baselines3.common.callbacks import BaseCallback

    class HeldOutValidation(BaseCallback):
        """Every ``freq`` env steps: the current policy on the held-out validation seeds.

        Runs on its own (non-vectorised) environment with the evaluation env_kwargs, the
        observation statistics of the training VecNormalize frozen; logs eval/* to TensorBoard,
        appends to evaluations.json, keeps the best policy in best/ (highest mean return; a tie
        goes to the later one).
        """

        def __init__(self):
            super().__init__(verbose=0)
            self.env = None
            self.best = -np.inf
            self.history: list[dict] = []
            self._next = experiment.evaluation.freq

        def _on_training_start(self) -> None:
            self.env = make_env(experiment.env_id, experiment.eval_env_kwargs)

        def _policy(self):
            vec = self.model.get_vec_normalize_env()
            model = self.model
            recurrent = experiment.algo == "ppo_lstm"

            class Current:
                def predict(self, obs, state=None, episode_start=None, deterministic=True):
                    o = np.asarray(obs, dtype=np.float32)
                    if vec is not None:
                        o = vec.normalize_obs(o).astype(np.float32)
                    if recurrent:
                        return model.predict(o, state=state, episode_start=episode_start,
                                             deterministic=deterministic)  # fmt: skip
                    return model.predict(o, deterministic=deterministic)

            return Current()

        def evaluate(self) -> dict:
            t0 = time.perf_counter()
            ev = experiment.evaluation
            episodes = [
                run_episode(self.env, self._policy(), s, deterministic=ev.deterministic)
                for s in ev.seeds
            ]
            m = aggregate(episodes)
            row = {
                "timesteps": int(self.num_timesteps),
                "wall_s": time.perf_counter() - self._t_start,
                "mean_return": float(np.mean([e.reward for e in episodes])),
                "mean_length": float(np.mean([e.steps for e in episodes])),
                "hunting_share": m["hunting_share"],
                "lateral_force_rms_kN": m["lateral_force_rms_kN"],
                "frame_accel_rms_ms2": m["frame_accel_rms_ms2"],
                "actuator_force_rms_kN": m["actuator_force_rms_kN"],
                "terminations": [e.termination for e in episodes],
                "eval_s": time.perf_counter() - t0,
            }
            for key in ("mean_return", "mean_length", "hunting_share", "lateral_force_rms_kN",
                        "frame_accel_rms_ms2", "actuator_force_rms_kN"):  # fmt: skip
                self.logger.record(f"eval/{key}", row[key])
            self.logger.dump(self.num_timesteps)
            self.history.append(row)
            if row["mean_return"] >= self.best:
                self.best = row["mean_return"]
                save_policy(self.model, run_dir / "best", run_dir / "config.yaml")
                row["best"] = True
            (run_dir / "evaluations.json").write_text(json.dumps(self.history, indent=2) + "\n")
            log(
                f"validation at {row['timesteps']} steps: return {row['mean_return']:.1f}, "
                f"hunting {row['hunting_share']:.2f}, Y rms {row['lateral_force_rms_kN']:.2f} kN, "
                f"frame acc rms {row['frame_accel_rms_ms2']:.2f} m/s2"
                + (" (best)" if row.get("best") else "")
            )
            return row

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._next += experiment.evaluation.freq
                self.evaluate()
            return True

        def _init_callback(self) -> None:
            self._t_start = time.perf_counter()

    return HeldOutValidation()


def save_policy(model, directory: Path, config_path: Path) -> None:
    """model.zip, vecnormalize.pkl and config.yaml of ``model`` into ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    model.save(directory / "model.zip")
    vec = model.get_vec_normalize_env()
    if vec is not None:
        vec.save(str(directory / "vecnormalize.pkl"))
    if config_path.resolve() != (directory / "config.yaml").resolve():
        shutil.copyfile(config_path, directory / "config.yaml")


# ------------------------------------------------------------------------------------------------
# Training
# ------------------------------------------------------------------------------------------------


def default_run_dir(experiment: Experiment, root: str | Path = "runs") -> Path:
    name = Path(experiment.source).stem if experiment.source else experiment.algo
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S")
    return Path(root) / f"{name}_seed{experiment.seed}_{stamp}"


def train(
    experiment: Experiment,
    run_dir: str | Path,
    command: list[str],
    progress_bar: bool = True,
    log=None,
    device: str = "cpu",
) -> dict:
    """Train ``experiment`` into ``run_dir`` (see the module docstring); returns run.json."""
    import torch
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    log = log or (lambda message: print(message, file=sys.stderr))
    run_dir = Path(run_dir)
    if (run_dir / "model.zip").exists():
        raise FileExistsError(f"run directory {str(run_dir)!r} already holds a model.zip")
    run_dir.mkdir(parents=True, exist_ok=True)
    # One thread: the 2-core machine is shared, and a small MLP gains nothing from more.
    torch.set_num_threads(1)
    set_random_seed(experiment.seed)

    config_path = run_dir / "config.yaml"
    config_path.write_text(yaml.safe_dump(experiment.resolved(), sort_keys=False))
    (run_dir / "command.txt").write_text(" ".join(command) + "\n")
    info = {
        "status": "running",
        "started_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": command,
        "algo": experiment.algo,
        "env_id": experiment.env_id,
        "seed": experiment.seed,
        "training_first_reset_seeds": list(
            range(experiment.seed, experiment.seed + experiment.n_envs)
        ),
        "validation_seeds": experiment.evaluation.seeds,
        "test_seed_start": experiment.test_seed_start,
        "n_timesteps": experiment.n_timesteps,
        "versions": _versions(),
        "git_commit": _git_commit(),
        "git_dirty": _git_dirty(),
        "machine": {"cpus": __import__("os").cpu_count(), "torch_threads": 1},
    }
    (run_dir / "run.json").write_text(json.dumps(info, indent=2) + "\n")

    env_kwargs = experiment.env_kwargs

    def factory(rank: int):
        def build():
            return Monitor(make_env(experiment.env_id, env_kwargs))

        return build

    vec_cls = SubprocVecEnv if experiment.vec_env == "subproc" else DummyVecEnv
    venv = vec_cls([factory(i) for i in range(experiment.n_envs)])
    venv.seed(experiment.seed)  # first resets: seed .. seed + n_envs - 1; later ones fresh entropy
    norm = experiment.normalize
    if norm is not None:
        venv = VecNormalize(venv, **norm)

    cls = algorithm_class(experiment.algo)
    kwargs = experiment.algorithm_kwargs()
    noise = experiment.action_noise(venv.action_space.shape[0])
    if noise is not None:
        kwargs["action_noise"] = noise
    model = cls(
        experiment.hyperparams.get("policy", "MlpPolicy"),
        venv,
        seed=experiment.seed,
        tensorboard_log=str(run_dir / "tb"),
        device=device,
        verbose=0,
        **kwargs,
    )
    callback = _validation_callback(experiment, run_dir, log)
    log(
        f"training {experiment.algo} on {experiment.env_id} for {experiment.n_timesteps} steps "
        f"into {run_dir} (track {env_kwargs.get('track')})"
    )
    t0 = time.perf_counter()
    status = "finished"
    try:
        model.learn(
            total_timesteps=experiment.n_timesteps,
            callback=callback,
            progress_bar=progress_bar,
            tb_log_name="run",
        )
    except KeyboardInterrupt:
        status = "interrupted"
        log("interrupted: saving the model as it is")
    wall = time.perf_counter() - t0
    save_policy(model, run_dir, config_path)
    if not callback.history or callback.history[-1]["timesteps"] != model.num_timesteps:
        callback.evaluate()  # the final model's validation
    venv.close()
    best = max(callback.history, key=lambda r: r["mean_return"])
    info.update(
        status=status,
        finished_utc=datetime.now(UTC).isoformat(timespec="seconds"),
        wall_time_s=wall,
        env_steps=int(model.num_timesteps),
        env_steps_per_s=model.num_timesteps / wall if wall > 0 else None,
        final_validation=callback.history[-1],
        best_validation=best,
    )
    (run_dir / "run.json").write_text(json.dumps(info, indent=2) + "\n")
    log(f"done in {wall:.0f} s ({model.num_timesteps} env steps): {run_dir}")
    return info


__all__ = ["TrainedPolicy", "default_run_dir", "make_env", "save_policy", "train"]
