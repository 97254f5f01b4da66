"""``python -m hsv_env.campaign``: the command [`hsv_env.cli.campaign`][hsv_env.cli.campaign]."""

from .cli.campaign import main

if __name__ == "__main__":
    raise SystemExit(main())
