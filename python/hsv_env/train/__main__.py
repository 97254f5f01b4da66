"""``python -m hsv_env.train``: one training run (:func:`hsv_env.train.ppo.main`)."""

from .ppo import main

if __name__ == "__main__":
    raise SystemExit(main())
