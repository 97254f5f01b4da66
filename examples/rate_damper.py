"""A controller of one's own in 20 lines: a PI law on the rate error, from the trim.

Signs (docs/controllers.md "Control signs"): a positive δa gives a positive ṗ, a positive δe a
positive q̇, a positive δr a negative ṙ; so the law deflects against the error with those
signs. Gains chosen on drawn episodes of seeds 810000+ (tuning seeds, never a shipped suite).
Score it against TSMC, paired: ``hsv_env.evaluation.compare(RateDamper(), "public")``, or
``python -m hsv_env.bench --controllers tsmc --policy rate_damper:RateDamper`` from this folder.
"""

from __future__ import annotations

import numpy as np

SIGN = np.array([1.0, 1.0, -1.0])  # sign of [ṗ, q̇, ṙ] per positive [δa, δe, δr]


class RateDamper:
    """u_k = u_{k-1} − S (k_p Δe_k + k_i e_k Δt), u_0 the trim, e the observed rate error."""

    def __init__(self, kp: float = 1.0, ki: float = 20.0) -> None:
        self.kp, self.ki = kp, ki
        self.reset()

    def reset(self) -> None:
        self.u: np.ndarray | None = None
        self.e = np.zeros(3)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        e = SIGN * np.asarray(obs[9:12], dtype=np.float64)  # rate error / 10 °/s
        if self.u is None:
            self.u = np.asarray(obs[22:25], dtype=np.float64).copy()  # the trim at reset
            self.e = e
        self.u = np.clip(self.u - self.kp * (e - self.e) - self.ki * 0.01 * e, -1.0, 1.0)
        self.e = e
        return self.u


if __name__ == "__main__":
    import argparse

    from hsv_env import evaluation as ev

    p = argparse.ArgumentParser(description="RateDamper against TSMC, paired", allow_abbrev=False)
    p.add_argument("--per-severity", type=int, default=10, help="episodes per group (default: 10)")
    p.add_argument("--suite", default="public", help="suite (default: public)")
    a = p.parse_args()
    print(ev.compare(RateDamper(), a.suite, label="RateDamper", episodes=a.per_severity))
