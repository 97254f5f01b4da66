"""``python -m hsv_env.compare``: the command [`hsv_env.cli.compare`][hsv_env.cli.compare]."""

from .cli.compare import main

if __name__ == "__main__":
    raise SystemExit(main())
