"""``python -m hsv_env.corridor``: the command [`hsv_env.cli.corridor`][hsv_env.cli.corridor]."""

from .cli.corridor import main

if __name__ == "__main__":
    raise SystemExit(main())
