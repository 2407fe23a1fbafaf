"""Settings shared by every test directory."""

from hypothesis import settings

# Property tests draw the same examples on every run, so a CI result can be
# reproduced; `pytest --hypothesis-profile=explore --hypothesis-seed=N` draws others.
settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile("reproducible")
