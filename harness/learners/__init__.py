"""The built-in baseline learners of the RM-ENT paper.

* :mod:`harness.learners.bc` -- behavioural cloning (``bc``).
* :mod:`harness.learners.apprenticeship` -- apprenticeship learning with a
  linear cost and a policy-gradient inner loop: feature expectation matching
  (``fem``) and game-theoretic apprenticeship learning (``gtal``).
* :mod:`harness.learners.reward_classes` -- the adversary's weight updates
  (unit l2 ball, simplex best response, multiplicative weights).
* :mod:`harness.learners.linear_cost` -- the features ``phi(s, a)``, feature
  expectations and the shifted linear reward.
* :mod:`harness.learners.inner_loop` -- the reinforcement-learning step
  (sb3-contrib TRPO or stable-baselines3 PPO).
* :mod:`harness.learners.policies` -- the shared softmax policy over
  standardized observations.
* :mod:`harness.learners.transitions` -- demonstrations as (observation,
  action) arrays.

The learners are registered through entry points and found by the harness
registry; importing this package imports none of them.
"""
