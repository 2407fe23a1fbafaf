"""The built-in corruptions: ways to make demonstrations wrong, each with exact ground truth.

Each is registered in the entry-point group ``harness.corruptions`` (see
``pyproject.toml``) and loaded by name through :mod:`harness.plugins`:

* ``action-flip`` (:mod:`~harness.corruptions.action_flip`): expert states,
  actions mapped through a fixed permutation.
* ``random`` (:mod:`~harness.corruptions.random_rollouts`): rollouts of a
  uniformly random policy.
* ``structured-adversary`` (:mod:`~harness.corruptions.adversary`): rollouts
  of the expert composed with a permutation, a coherent wrong policy.
* ``random-label`` (:mod:`~harness.corruptions.random_label`): expert states,
  uniformly random actions.
* ``step-noise`` (:mod:`~harness.corruptions.step_noise`): expert states, each
  action wrong with probability ``p``.

Each is defined for ``Discrete`` actions and for bounded ``Box`` actions
(mirror within the bounds, uniform over the box, clipped Gaussian noise;
see each module).

The add and replace mechanics, input immutability and the labels live in
:class:`harness.corruption.Corruption`; :mod:`~harness.corruptions.kinds` holds
the two kinds (relabel expert states, roll out a wrong policy) and
:mod:`~harness.corruptions.policies` the wrong policies rolled out.
"""
