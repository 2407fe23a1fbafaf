"""Behavioural cloning, with three candidate snapshot rules (development only, issue #19).

``selection``: ``pair-likelihood`` (Ho et al.: 70/30 random split of the pairs,
best held-out log-likelihood), ``demo-accuracy`` (whole demonstrations held
out, latest snapshot with the best held-out greedy accuracy) or ``final``
(every pair, the network after the last batch).
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
import torch

from harness.learner import FitResult, Learner
from harness.learners.policies import SoftmaxPolicy, Standardization, make_actor_critic
from harness.learners.transitions import demo_transitions, require_supported_spaces
from harness.task import Task

if TYPE_CHECKING:
    from imitation.data.types import Trajectory
    from stable_baselines3.common.policies import ActorCriticPolicy


@dataclass(frozen=True)
class BCOptions:
    """Options of behavioural cloning."""

    batch_size: int = 128
    n_batches: int = 1001
    learning_rate: float = 1e-3
    selection: Literal["final", "demo-accuracy", "pair-likelihood"] = "final"
    validation_share: float = 0.3
    check_every: int = 100
    hidden_sizes: tuple[int, ...] = (100, 100)
    ent_weight: float = 0.0
    l2_weight: float = 0.0
    subsample: int = 1


def _batches_with_replacement(
    obs: np.ndarray, acts: np.ndarray, batch_size: int, rng: np.random.Generator
) -> Iterator[dict[str, np.ndarray]]:
    while True:
        idx = rng.integers(len(acts), size=batch_size)
        yield {"obs": obs[idx], "acts": acts[idx]}


def _scores(policy: ActorCriticPolicy, obs: np.ndarray, acts: np.ndarray) -> tuple[float, float]:
    with torch.no_grad():
        obs_tensor, _ = policy.obs_to_tensor(obs)
        dist = policy.get_distribution(obs_tensor)
        log_prob = dist.log_prob(torch.as_tensor(acts))
        greedy = dist.distribution.probs.argmax(dim=1).numpy()
    return float(log_prob.mean()), float(np.mean(greedy == acts))


class BC(Learner):
    """Behavioural cloning (imitation's BC) with the paper's softmax policy."""

    Options = BCOptions

    def _fit(self, demos: Sequence[Trajectory], task: Task, *, seed: int) -> FitResult:
        from imitation.algorithms import bc
        from imitation.util.logger import HierarchicalLogger
        from stable_baselines3.common.logger import Logger

        opts = self.options
        require_supported_spaces(task, "BC")
        rng = np.random.default_rng(seed)
        if opts.selection == "final":
            obs, acts = demo_transitions(demos, task, subsample=opts.subsample, rng=rng)
            train_obs, train_acts, val_obs, val_acts = obs, acts, obs, acts
        elif opts.selection == "demo-accuracy":
            n_val = max(1, round(opts.validation_share * len(demos)))
            order = rng.permutation(len(demos))
            val_d = [demos[i] for i in order[:n_val]]
            train_d = [demos[i] for i in order[n_val:]]
            train_obs, train_acts = demo_transitions(train_d, task, subsample=opts.subsample, rng=rng)
            val_obs, val_acts = demo_transitions(val_d, task, subsample=opts.subsample, rng=rng)
            obs = train_obs
        else:
            obs, acts = demo_transitions(demos, task, subsample=opts.subsample, rng=rng)
            n_val = round(opts.validation_share * len(acts))
            order = rng.permutation(len(acts))
            val, train = order[:n_val], order[n_val:]
            train_obs, train_acts, val_obs, val_acts = obs[train], acts[train], obs[val], acts[val]

        standardization = Standardization.fit(obs, task.observation_space)
        policy = make_actor_critic(
            task.observation_space, task.action_space, standardization, opts.hidden_sizes
        )
        trainer = bc.BC(
            observation_space=task.observation_space,
            action_space=task.action_space,
            rng=rng,
            policy=policy,
            demonstrations=_batches_with_replacement(train_obs, train_acts, opts.batch_size, rng),
            batch_size=opts.batch_size,
            optimizer_kwargs={"lr": opts.learning_rate},
            ent_weight=opts.ent_weight,
            l2_weight=opts.l2_weight,
            device="cpu",
            custom_logger=HierarchicalLogger(Logger(None, []), []),
        )

        checks: list[int] = []
        lls: list[float] = []
        accs: list[float] = []
        best: dict[str, torch.Tensor] = {}
        steps = 0

        def check() -> None:
            nonlocal steps, best
            steps += 1
            if (steps - 1) % opts.check_every and steps != opts.n_batches:
                return
            ll, acc = _scores(trainer.policy, val_obs, val_acts)
            if opts.selection == "demo-accuracy":
                better = not accs or acc >= max(accs)
            else:
                better = not lls or ll > max(lls)
            if opts.selection == "final" or better:
                best = copy.deepcopy(trainer.policy.state_dict())
            checks.append(steps)
            lls.append(ll)
            accs.append(acc)

        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "Converting a tensor with requires_grad", UserWarning)
            trainer.train(n_batches=opts.n_batches, on_batch_end=check, progress_bar=False)
        trainer.policy.load_state_dict(best)
        if opts.selection == "final":
            best_index = len(checks) - 1
        elif opts.selection == "demo-accuracy":
            best_index = len(accs) - 1 - int(np.argmax(accs[::-1]))
        else:
            best_index = int(np.argmax(lls))
        return FitResult(
            policy=SoftmaxPolicy.from_actor_critic(trainer.policy, standardization, seed),
            diagnostics={
                "checks": checks,
                "log_likelihood": lls,
                "accuracy": accs,
                "best_batch": checks[best_index],
            },
        )
