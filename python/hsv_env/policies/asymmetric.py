"""An asymmetric actor-critic for SB3 PPO: the critic sees privileged inputs, the actor does not.

The observation the network receives is the pipeline's (stacked) feature vector
([`hsv_env.policies.pipeline`][hsv_env.policies.pipeline]), whose ``privileged`` block (the true shift and the true
rate error) is filled during training only. `AsymmetricActorCriticPolicy` is SB3's
``ActorCriticPolicy`` with separate feature extractors, the actor's multiplying its input by a
fixed 0/1 mask (``actor_mask``, a buffer saved with the weights) that zeroes every privileged
entry. The action therefore does not depend on those entries in any way (their gradient into
the actor is zero too), while the value function uses them: the critic's better value estimate
under a hidden shift is what the asymmetry buys (Pinto et al., "Asymmetric Actor Critic for
Image-Based Robot Learning", 2018). At evaluation the pipeline fills the block with zeros.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor


class MaskedFlattenExtractor(BaseFeaturesExtractor):
    """Flattens the observation and multiplies it by a fixed 0/1 mask."""

    def __init__(self, observation_space: spaces.Box, mask: Any) -> None:
        keep = torch.as_tensor(np.asarray(mask, dtype=np.float32))
        dim = int(np.prod(observation_space.shape))
        if keep.shape != (dim,):
            raise ValueError(f"actor_mask: expected {dim} entries, got {tuple(keep.shape)}")
        if not bool(torch.all((keep == 0) | (keep == 1))):
            raise ValueError("actor_mask: entries must be 0 or 1")
        super().__init__(observation_space, dim)
        self.flatten = torch.nn.Flatten()
        self.register_buffer("mask", keep)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.flatten(observations) * self.mask


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` whose actor sees ``obs * actor_mask`` and whose critic sees ``obs``."""

    def __init__(self, *args: Any, actor_mask: Any, **kwargs: Any) -> None:
        kwargs["share_features_extractor"] = False
        self.actor_mask = [float(x) for x in np.asarray(actor_mask, dtype=np.float32).ravel()]
        super().__init__(*args, **kwargs)
        # The default extractor (a parameter-free flatten) is replaced by the masked one; the
        # optimizer built by the parent holds no extractor parameters, so nothing else changes.
        if not isinstance(self.observation_space, spaces.Box):
            raise TypeError(
                f"the asymmetric policy needs a Box observation space, got {self.observation_space}"
            )
        actor = MaskedFlattenExtractor(self.observation_space, self.actor_mask)
        self.features_extractor = actor
        self.pi_features_extractor = actor

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor_mask"] = self.actor_mask
        return data


__all__ = ["AsymmetricActorCriticPolicy", "MaskedFlattenExtractor"]
