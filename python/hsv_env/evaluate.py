"""``python -m hsv_env.evaluate``: the command [`hsv_env.cli.evaluate`][hsv_env.cli.evaluate]."""

from .cli.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
