"""Scenario suites: fixed lists of fully specified episodes (BENCHMARK.md §2).

``public.json`` ships with the package; rebuild it with ``python -m hsv_env.suites.generate``.
"""
