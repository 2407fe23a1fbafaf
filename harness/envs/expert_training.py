"""Training the experts: each environment's recipe, and the run that writes its files.

A :class:`Recipe` fixes the algorithm, every hyperparameter and the seed; the
values follow rl-baselines3-zoo's tuned settings for these environments.
:func:`train` runs one and writes the files :mod:`harness.envs.experts` loads
(``<env>.zip`` and its run record ``<env>.json``). ``harness expert train ENV``
calls it; users and CI never retrain.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.envs.experts import (
    Algorithm,
    ObsNormalization,
    SB3Expert,
    algorithm_class,
    evaluate_expert,
    expert_paths,
    load_model,
)

if TYPE_CHECKING:
    from harness.envs.spec import EnvSpec


@dataclass(frozen=True)
class Recipe:
    """How one expert is trained.

    Attributes:
        env: Registry name of the environment.
        algo: ``"ppo"`` (stable-baselines3) or ``"trpo"`` (sb3-contrib).
        n_timesteps: Total environment steps of training.
        n_envs: Parallel training environments (``DummyVecEnv``, one process).
        hyperparams: Keyword arguments of the algorithm's constructor; a value
            ``"lin_X"`` is a schedule decaying linearly from ``X`` to 0.
        normalize: Whether training wraps the environments in ``VecNormalize``
            (observations and rewards; rewards are discounted with ``gamma``).
        seed: Seed of the agent and of the training environments.
        source: Where the hyperparameters come from.

    """

    env: str
    algo: Algorithm
    n_timesteps: int
    n_envs: int
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    normalize: bool = False
    seed: int = 0
    source: str = "rl-baselines3-zoo hyperparams"


RECIPES: Mapping[str, Recipe] = {
    "cartpole": Recipe(
        env="cartpole",
        algo="ppo",
        n_timesteps=100_000,
        n_envs=8,
        hyperparams={
            "n_steps": 32,
            "batch_size": 256,
            "gae_lambda": 0.8,
            "gamma": 0.98,
            "n_epochs": 20,
            "ent_coef": 0.0,
            "learning_rate": "lin_0.001",
            "clip_range": "lin_0.2",
        },
    ),
    "mountaincar": Recipe(
        env="mountaincar",
        algo="trpo",
        n_timesteps=100_000,
        n_envs=2,
        hyperparams={"n_steps": 1024, "n_critic_updates": 20},
        normalize=True,
    ),
    "acrobot": Recipe(
        env="acrobot",
        algo="trpo",
        n_timesteps=100_000,
        n_envs=2,
        hyperparams={"n_steps": 1024},
        normalize=True,
    ),
    "lunarlander": Recipe(
        env="lunarlander",
        algo="ppo",
        n_timesteps=1_000_000,
        n_envs=16,
        hyperparams={
            "n_steps": 1024,
            "batch_size": 64,
            "gae_lambda": 0.98,
            "gamma": 0.999,
            "n_epochs": 4,
            "ent_coef": 0.01,
        },
    ),
}

#: Package-data folder of the trained experts.


def _hyperparams(recipe: Recipe) -> dict[str, Any]:
    kwargs: dict[str, Any] = {}
    for key, value in recipe.hyperparams.items():
        if isinstance(value, str) and value.startswith("lin_"):
            kwargs[key] = _linear(float(value.removeprefix("lin_")))
        else:
            kwargs[key] = value
    return kwargs


def _linear(start: float) -> Callable[[float], float]:
    # SB3 calls schedules with the remaining progress, from 1 down to 0.
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * start

    return schedule


def train(
    spec: EnvSpec,
    recipe: Recipe | None = None,
    *,
    folder: Path | None = None,
    verbose: int = 0,
    eval_episodes: int = 100,
) -> dict[str, Any]:
    """Train the expert of ``spec`` by its recipe and write its zip and run record.

    Args:
        spec: The environment.
        recipe: The recipe; ``RECIPES[spec.name]`` by default.
        folder: Where to write ``<env>.zip`` and ``<env>.json``; the package
            data folder by default (replacing the committed expert).
        verbose: stable-baselines3 verbosity (1 logs every update).
        eval_episodes: Episodes of the greedy and the sampled evaluation
            recorded under ``"evaluation"``.

    Returns:
        The run record written next to the model.

    """
    import sb3_contrib
    import stable_baselines3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    recipe = recipe or RECIPES[spec.name]
    # One thread: the result does not depend on the machine's core count and
    # training leaves the other cores to the rest of the machine.
    torch.set_num_threads(1)
    venv = make_vec_env(lambda: spec.make_env(), n_envs=recipe.n_envs, seed=recipe.seed)
    if recipe.normalize:
        venv = VecNormalize(venv, gamma=recipe.hyperparams.get("gamma", 0.99))
    model = algorithm_class(recipe.algo)(
        "MlpPolicy",
        venv,
        seed=recipe.seed,
        device="cpu",
        verbose=verbose,
        **_hyperparams(recipe),
    )
    start = time.perf_counter()
    model.learn(total_timesteps=recipe.n_timesteps)
    seconds = time.perf_counter() - start
    normalization = None
    if isinstance(venv, VecNormalize):
        rms = venv.obs_rms
        normalization = ObsNormalization(
            rms.mean.copy(), rms.var.copy(), venv.clip_obs, venv.epsilon
        )
    venv.close()

    record = {
        "env": spec.name,
        "gym_id": spec.gym_id,
        "recipe": dataclasses.asdict(recipe),
        "policy": "MlpPolicy",
        "train_seconds": round(seconds, 1),
        "torch_threads": 1,
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "sb3_contrib": sb3_contrib.__version__,
            "torch": torch.__version__,
            "python": platform.python_version(),
        },
        "obs_normalization": None if normalization is None else normalization.to_json(),
        "evaluation": evaluate_expert(
            spec, SB3Expert(model, normalization, seed=0), episodes=eval_episodes
        ),
    }
    zip_path, record_path = expert_paths(spec.name, folder)
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    # Write beside the targets, then rename: a crash never leaves a zip without its record.
    model.save(zip_path.with_suffix(".zip.tmp"))
    record_path.with_suffix(".json.tmp").write_text(json.dumps(record, indent=2) + "\n")
    zip_path.with_suffix(".zip.tmp").replace(zip_path)
    record_path.with_suffix(".json.tmp").replace(record_path)
    load_model.cache_clear()
    return record
