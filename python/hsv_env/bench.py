"""``python -m hsv_env.bench``: the command [`hsv_env.cli.bench`][hsv_env.cli.bench]."""

from .cli.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
