"""``python -m hsv_env.train.tune``: the command [`hsv_env.cli.tune`][hsv_env.cli.tune]."""

from ..cli.tune import main

if __name__ == "__main__":
    raise SystemExit(main())
