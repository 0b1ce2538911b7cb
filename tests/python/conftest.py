import os
import sys

from hypothesis import settings

sys.path.insert(0, os.path.dirname(__file__))

# Reproducible by default (CI); IJ_HYPOTHESIS=explore for fresh random examples.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None)
settings.load_profile(os.environ.get("IJ_HYPOTHESIS", "ci"))
