"""``python -m hsv_env.train.report``: the command [`hsv_env.cli.report`][hsv_env.cli.report]."""

from ..cli.report import main

if __name__ == "__main__":
    raise SystemExit(main())
