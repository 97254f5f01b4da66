"""What the benchmark's results are read with: the suite statistics
([`hsv_env.analysis.statistics`][hsv_env.analysis.statistics]: intervals, paired differences, the
tables' formatter) and the figures ([`hsv_env.analysis.figures`][hsv_env.analysis.figures]).

The package imports none of its modules: ``import hsv_env.analysis.statistics`` needs neither the
envs nor matplotlib.
"""
