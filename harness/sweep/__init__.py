"""Sweeps: many benchmark jobs, run resumably on local processes or Ray, stored in SQLite.

* :mod:`harness.sweep.spec`: suites (TOML files or flags) to a list of jobs.
* :mod:`harness.sweep.worker`: runs one job and returns its result row.
* :mod:`harness.sweep.row`: the columns of a result row.
* :mod:`harness.sweep.store`: the SQLite results store.
* :mod:`harness.sweep.executors`: a local process pool and Ray.
* :mod:`harness.sweep.runner`: drives a sweep with progress, timeouts and resume.
"""
