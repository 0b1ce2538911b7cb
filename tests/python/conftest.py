import os
import sys
from pathlib import Path

from hypothesis import settings

sys.path.insert(0, str(Path(__file__).parent))

# Reproducible by default (CI); IJ_HYPOTHESIS=explore for fresh random examples.
settings.register_profile("ci", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, deadline=None)
settings.load_profile(os.environ.get("IJ_HYPOTHESIS", "ci"))
