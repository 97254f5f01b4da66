"""``python -m hsv_env.faults_grid``: the command [`hsv_env.cli.faults_grid`][hsv_env.cli.faults_grid]."""

from .cli.faults_grid import main

if __name__ == "__main__":
    raise SystemExit(main())
