"""``python -m hsv_env.suites.generate``: the command [`hsv_env.cli.suites`][hsv_env.cli.suites]."""

from ..cli.suites import main

if __name__ == "__main__":
    raise SystemExit(main())
