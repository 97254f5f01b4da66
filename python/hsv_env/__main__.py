"""``python -m hsv_env``: lists the commands; ``python -m hsv_env COMMAND ...`` runs one."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
