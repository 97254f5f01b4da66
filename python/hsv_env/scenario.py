"""``python -m hsv_env.scenario``: the command :mod:`hsv_env.cli.scenario`."""

from .cli.scenario import main

if __name__ == "__main__":
    raise SystemExit(main())
