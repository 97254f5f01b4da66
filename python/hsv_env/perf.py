"""``python -m hsv_env.perf``: the command [`hsv_env.cli.perf`][hsv_env.cli.perf]."""

from .cli.perf import main

if __name__ == "__main__":
    raise SystemExit(main())
