"""``python -m hsv_env.train``: the command [`hsv_env.cli.train`][hsv_env.cli.train]."""

from ..cli.train import main

if __name__ == "__main__":
    raise SystemExit(main())
