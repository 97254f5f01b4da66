"""``python -m hsv_env.oracle``: the command [`hsv_env.cli.oracle`][hsv_env.cli.oracle]."""

from .cli.oracle import main

if __name__ == "__main__":
    raise SystemExit(main())
