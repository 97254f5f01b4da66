"""``python -m hsv_env.scenario``: the command [`hsv_env.cli.scenario`][hsv_env.cli.scenario]."""

from .cli.scenario import main

if __name__ == "__main__":
    raise SystemExit(main())
