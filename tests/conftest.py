"""Shared pytest configuration: hypothesis profiles (HYPOTHESIS_PROFILE=deep for long runs)."""

import os

from hypothesis import settings

settings.register_profile("default150", max_examples=150)
settings.register_profile("deep", max_examples=3000)
settings.load_profile("default150")
if os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])
