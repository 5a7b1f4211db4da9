"""Test-wide settings: property tests draw the same examples on every run (same seed, same
result), so a CI run can neither pass nor fail by luck."""

from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, print_blob=True)
settings.load_profile("deterministic")
