"""Leaderboards: tables, plots and a README per suite, made from result rows by pure functions.

* :mod:`harness.leaderboard.rows`: reading rows from a results store or its CSV export.
* :mod:`harness.leaderboard.stats`: IQM, stratified-bootstrap intervals, the
  robustness score and the probability of improvement (rliable's methods).
* :mod:`harness.leaderboard.boards`: what a leaderboard holds (boards, cells,
  controls, costs), as frozen dataclasses.
* :mod:`harness.leaderboard.aggregate`: rows to boards (environment x corruption),
  cells, scores, detection, cost.
* :mod:`harness.leaderboard.across`: each learner's scores averaged over environments.
* :mod:`harness.leaderboard.tables`: Markdown tables, for people.
* :mod:`harness.leaderboard.records`: CSV files and the JSON document, for programs.
* :mod:`harness.leaderboard.plots`: return-vs-corruption PNGs.
* :mod:`harness.leaderboard.report`: a suite's leaderboard directory, rendered.
* :mod:`harness.leaderboard.output`: writing it, replacing only what an earlier write made.
"""
