"""``python -m hsv_env.train.gains``: the command [`hsv_env.cli.gains`][hsv_env.cli.gains]."""

from ..cli.gains import main

if __name__ == "__main__":
    raise SystemExit(main())
