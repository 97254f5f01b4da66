"""``python -m hsv_env.zero_input``: the command [`hsv_env.cli.zero_input`][hsv_env.cli.zero_input]."""

from .cli.zero_input import main

if __name__ == "__main__":
    raise SystemExit(main())
