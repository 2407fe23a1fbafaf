"""Training the experts: each environment's recipe, and the run that writes its files.

A :class:`Recipe` fixes the algorithm, every hyperparameter and the seed; the
values follow rl-baselines3-zoo's tuned settings for these environments.
:func:`train` runs one and writes the files :mod:`harness.envs.experts` loads
(``<env>.zip`` and its run record ``<env>.json``). ``harness expert train ENV``
calls it; users and CI never retrain. A run too long for one sitting trains
in chunks from a checkpoint folder (:mod:`harness.envs.expert_checkpoints`).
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
        algo: ``"ppo"`` or ``"sac"`` (stable-baselines3), ``"trpo"``, ``"tqc"``
            or ``"ars"`` (sb3-contrib).
        n_timesteps: Total environment steps of training.
        n_envs: Parallel training environments (``DummyVecEnv``, one process).
        hyperparams: Keyword arguments of the algorithm's constructor (JSON
            values; ``policy_kwargs`` is a dict); a value ``"lin_X"`` is a
            schedule decaying linearly from ``X`` to 0.
        normalize: Whether training wraps the environments in ``VecNormalize``
            (observations, and rewards unless ``normalize_reward`` is false;
            rewards are discounted with ``gamma``).
        normalize_reward: With ``normalize``, whether rewards are normalized too.
        policy: The stable-baselines3 policy name (``"LinearPolicy"`` for ARS).
        seed: Seed of the agent and of the training environments.
        source: Where the hyperparameters come from.

    """

    env: str
    algo: Algorithm
    n_timesteps: int
    n_envs: int
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    normalize: bool = False
    normalize_reward: bool = True
    policy: str = "MlpPolicy"
    seed: int = 0
    source: str = "rl-baselines3-zoo hyperparams"


#: The zoo's PPO settings of LunarLander, discrete and continuous alike.
_LUNAR_LANDER_PPO: Mapping[str, Any] = {
    "n_steps": 1024,
    "batch_size": 64,
    "gae_lambda": 0.98,
    "gamma": 0.999,
    "n_epochs": 4,
    "ent_coef": 0.01,
}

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
        hyperparams=_LUNAR_LANDER_PPO,
    ),
    # Box actions. Pendulum: the zoo's SAC settings (hyperparams/sac.yml).
    "pendulum": Recipe(
        env="pendulum",
        algo="sac",
        n_timesteps=20_000,
        n_envs=1,
        hyperparams={"learning_rate": 1e-3},
    ),
    # The zoo's tuned PPO settings (hyperparams/ppo.yml): 20,000 steps, about
    # 7 minutes on one core, where its SAC recipe took 19 minutes for 18,000
    # of its 50,000 steps here (ep_rew_mean about 75).
    "mountaincar-continuous": Recipe(
        env="mountaincar-continuous",
        algo="ppo",
        n_timesteps=20_000,
        n_envs=1,
        hyperparams={
            "batch_size": 256,
            "n_steps": 8,
            "gamma": 0.9999,
            "learning_rate": 7.77e-05,
            "ent_coef": 0.00429,
            "clip_range": 0.1,
            "n_epochs": 10,
            "gae_lambda": 0.9,
            "max_grad_norm": 5,
            "vf_coef": 0.19,
            "use_sde": True,
            "policy_kwargs": {"log_std_init": -3.29, "ortho_init": False},
        },
        normalize=True,
    ),
    # The zoo's PPO settings (hyperparams/ppo.yml), the same as discrete
    # LunarLander's: 1,000,000 steps, 22 minutes on one core beside a sweep.
    "lunarlander-continuous": Recipe(
        env="lunarlander-continuous",
        algo="ppo",
        n_timesteps=1_000_000,
        n_envs=16,
        hyperparams=_LUNAR_LANDER_PPO,
    ),
    # The zoo's ARS settings (hyperparams/ars.yml, Hopper-v3; zoo score 3344):
    # a linear policy on normalized observations, 7,000,000 steps at 300-550
    # steps per second here beside a sweep (6.3 hours, trained in chunks from a
    # checkpoint folder): greedy 3167 +- 679 over 100 episodes. SAC (zoo 2326)
    # ran 11-15 steps per second on this machine (1,000,000 steps: about a day)
    # and PPO's zoo score, 2410, is under the bar.
    "hopper": Recipe(
        env="hopper",
        algo="ars",
        n_timesteps=7_000_000,
        n_envs=1,
        hyperparams={
            "learning_rate": 0.01,
            "delta_std": 0.025,
            "n_delta": 8,
            "n_top": 4,
            "alive_bonus_offset": -1,
        },
        normalize=True,
        normalize_reward=False,
        policy="LinearPolicy",
    ),
}

#: Recipes whose expert is not committed yet (too long to train on the shared
#: machine so far); a long one trains in chunks from a checkpoint folder
#: (``harness expert train ENV --checkpoint DIR``, off-policy and ARS recipes). An entry
#: moves to :data:`RECIPES`, and its bar to :data:`harness.envs.experts.BARS`,
#: once its expert is trained and clears the bar.
UNFINISHED: Mapping[str, Recipe] = {}


def recipe_of(name: str) -> Recipe:
    """Return the recipe of environment ``name`` (finished or not).

    Raises:
        KeyError: No recipe trains an expert for ``name``.

    """
    if name in RECIPES:
        return RECIPES[name]
    return UNFINISHED[name]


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
    checkpoint: Path | None = None,
    checkpoint_every: int = 25_000,
    stop_at: int | None = None,
) -> dict[str, Any] | None:
    """Train the expert of ``spec`` by its recipe and write its zip and run record.

    Args:
        spec: The environment.
        recipe: The recipe; :func:`recipe_of` the environment by default.
        folder: Where to write ``<env>.zip`` and ``<env>.json``; the package
            data folder by default (replacing the committed expert).
        verbose: stable-baselines3 verbosity (1 logs every update).
        eval_episodes: Episodes of the greedy and the sampled evaluation
            recorded under ``"evaluation"``.
        checkpoint: Folder of a resumable run (off-policy and ARS recipes): the
            run resumes from it if it holds a checkpoint, and saves one every
            ``checkpoint_every`` steps. ``None`` trains in one go.
        checkpoint_every: Steps between checkpoints.
        stop_at: Stop (after checkpointing) once this many steps are done,
            even if the recipe asks for more; needs ``checkpoint``.

    Returns:
        The run record written next to the model, or ``None`` when the run
        stopped at ``stop_at`` before the recipe's step count.

    """
    import sb3_contrib
    import stable_baselines3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    recipe = recipe or recipe_of(spec.name)
    if stop_at is not None and checkpoint is None:
        raise ValueError("stop_at needs a checkpoint folder to resume from.")
    # One thread: the result does not depend on the machine's core count and
    # training leaves the other cores to the rest of the machine.
    torch.set_num_threads(1)
    venv = make_vec_env(lambda: spec.make_env(), n_envs=recipe.n_envs, seed=recipe.seed)
    if recipe.normalize:
        venv = VecNormalize(
            venv, norm_reward=recipe.normalize_reward, gamma=recipe.hyperparams.get("gamma", 0.99)
        )
    model = algorithm_class(recipe.algo)(
        recipe.policy,
        venv,
        seed=recipe.seed,
        device="cpu",
        verbose=verbose,
        **_hyperparams(recipe),
    )
    if checkpoint is None:
        start = time.perf_counter()
        model.learn(total_timesteps=recipe.n_timesteps)
        seconds = time.perf_counter() - start
    else:
        model, seconds = _learn_in_chunks(
            model, venv, recipe, checkpoint / spec.name, checkpoint_every, stop_at
        )
        if model.num_timesteps < recipe.n_timesteps:
            venv.close()
            return None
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
        "policy": recipe.policy,
        "train_seconds": round(seconds, 1),
        "torch_threads": 1,
        # A chunked run restarts its training episode at every checkpoint.
        "checkpoint_every": None if checkpoint is None else checkpoint_every,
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


def _learn_in_chunks(
    model: Any,
    venv: Any,
    recipe: Recipe,
    folder: Path,
    every: int,
    stop_at: int | None,
) -> tuple[Any, float]:
    """Train ``model`` from the checkpoint in ``folder`` (if any), saving one every ``every`` steps.

    Off-policy agents stop after exactly ``every`` steps; an ARS chunk ends
    after the update (``2 * n_delta`` episodes) that reaches them.

    Returns the agent and the training seconds of the whole run so far.
    """
    from sb3_contrib import ARS
    from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

    from harness.envs import expert_checkpoints

    off_policy = isinstance(model, OffPolicyAlgorithm)
    if not (off_policy or isinstance(model, ARS)):
        raise ValueError(
            f"Resumable training needs an off-policy or ARS recipe, not {recipe.algo!r}."
        )
    if not off_policy and any(
        isinstance(value, str) and value.startswith("lin_") for value in recipe.hyperparams.values()
    ):
        # ARS counts each chunk's progress from 0, which a schedule would see.
        raise ValueError("Resumable ARS training needs constant hyperparameters, not schedules.")
    paths = expert_checkpoints.CheckpointPaths.of(folder, recipe.env)
    seconds = 0.0
    if paths.exists():
        # The schedules are rebuilt from the recipe instead of unpickled.
        schedules = {
            key: value for key, value in _hyperparams(recipe).items() if key == "learning_rate"
        }
        model = algorithm_class(recipe.algo).load(
            paths.model, env=venv, device="cpu", custom_objects=schedules
        )
        seconds = expert_checkpoints.restore(model, paths, venv)["train_seconds"]
        model.set_random_seed(recipe.seed + model.num_timesteps)
        venv.seed(recipe.seed + model.num_timesteps)
    target = recipe.n_timesteps if stop_at is None else min(stop_at, recipe.n_timesteps)
    while model.num_timesteps < target:
        steps = min(every, target - model.num_timesteps)
        start = time.perf_counter()
        if off_policy:
            # Counting against the recipe's total keeps the learning-rate schedule
            # on the whole run; the callback ends this chunk after `steps` steps.
            model.learn(
                total_timesteps=recipe.n_timesteps - model.num_timesteps,
                reset_num_timesteps=False,
                callback=expert_checkpoints.StopAfter(steps),
            )
        else:
            model.learn(total_timesteps=steps, reset_num_timesteps=False)
        seconds += time.perf_counter() - start
        # The stopping step was not stored: restart at a fresh episode (the
        # interrupted one stays in the buffer as a truncated episode).
        model._last_obs = None
        expert_checkpoints.save(model, paths, seconds, venv)
    return model, seconds
