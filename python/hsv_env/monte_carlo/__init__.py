"""Monte-Carlo campaigns on Ray (docs/benchmark.md §4–§5); the command is ``python -m hsv_env.campaign``.

    python -m hsv_env.campaign --controllers tsmc,tsmc_smdo,ppo --episodes 10000 \\
        --severity all --conditions realistic --seed 0 --out campaigns/c0 [--address auto]

**Episodes.** Episode i (0 ≤ i < N) of a campaign with seed S has the severity
``severities[i % len(severities)]`` and the scenario that HSVCentroid-v0 (that severity, the
campaign's conditions) draws when reset with ``seed = S + i``: its fully resolved
``info["scenario"]``, stored with every result so that the episode replays bit for bit
([`replay`][hsv_env.monte_carlo.replay]). Every controller flies the same N episodes (a paired comparison). Episode i
depends on (S, i) only, so any chunk can be rerun alone and the result does not depend on how the
campaign is split or on the number of workers.

**Batches.** Inside a chunk the evaluator flies episodes in lockstep batches fixed by the episode
index, [k·batch, (k+1)·batch), and a chunk is a whole number of batches. A learned policy's
batched forward pass (torch) rounds differently for different batch sizes (about 1e-8 °/s in the
RMS error), so fixing the batches by the index is what makes every result bit-identical for any
chunk size and any number of workers (the sliding-mode controllers are row-independent anyway).

**Chunks.** The campaign is split into chunks of ``chunk`` consecutive episodes of one
controller (a multiple of ``batch``). A chunk runs the batched Rust evaluator ([`hsv_env.evaluation.run_batched`][hsv_env.evaluation.run_batched], the
one the bench uses) and returns one row per episode (the metrics of docs/benchmark.md §4). On the
``ray`` backend a chunk is a Ray task (one CPU, retried by Ray when its worker dies:
``max_retries``); on the ``local`` backend the same function runs in this process. Each finished
chunk is written by the driver to ``<out>/chunks/<controller>-<start>-<stop>.parquet`` (write to a
temporary name, then an atomic rename), so a rerun with the same ``--out`` skips finished chunks.
Policies are built once per worker process (a per-process cache): the PPO policy is loaded once
per worker, not once per episode or chunk.

**Outputs** in ``<out>``: ``campaign.json`` (the campaign's specification; a rerun must match it),
``chunks/*.parquet``, ``summary.md`` / ``summary.csv`` / ``summary.json`` (per controller and
severity: success rate, mean, IQM and p95 of every metric with 95 % bootstrap intervals of the mean
and IQM, [`hsv_env.analysis.statistics`][hsv_env.analysis.statistics]), ``worst_cases.json`` / ``worst_cases.md`` (per controller the
worst episodes: failures first, then the largest RMS error, each with its options) and
``timing.json`` (the speed of the run that flew the chunks; a resume that flies the rest records
the former runs under ``previous``, and a resume with nothing left to fly leaves it as it was).
"""

from __future__ import annotations

from ..errors import InvalidInputError as InvalidInputError  # the one error of bad input
from .chunks import (
    ROW_KEYS,
    policy_loads,
    run_chunk,
)
from .driver import (
    chunk_problem,
    run_campaign,
)
from .results import (
    aggregate,
    entry_labels,
    load_results,
    replay,
    report,
    to_markdown,
    worst_cases,
    worst_markdown,
)
from .spec import (
    CONDITIONS,
    DEFAULT_BATCH,
    DEFAULT_CHUNK,
    ENV_IDS,
    MAX_CHUNKS,
    MAX_EPISODES,
    MAX_RETRIES,
    PEAKS,
    POLICY_ENTRY,
    SEED_LIMIT,
    SPEC_VERSION,
    WORST_CASES,
    WORST_METRIC,
    CampaignSpec,
    campaign_episodes,
    conditions_kwargs,
    episode_options,
    episode_severity,
    parse_controllers,
    parse_severities,
)
from .store import (
    DIGESTS,
    OUT_FILES,
    SPEC_KEYS,
    chunk_digests,
    chunk_name,
)
from .throughput import (
    throughput,
)

__all__ = [
    "CONDITIONS",
    "CampaignSpec",
    "DEFAULT_BATCH",
    "DEFAULT_CHUNK",
    "DIGESTS",
    "ENV_IDS",
    "MAX_CHUNKS",
    "MAX_EPISODES",
    "MAX_RETRIES",
    "OUT_FILES",
    "PEAKS",
    "POLICY_ENTRY",
    "ROW_KEYS",
    "SEED_LIMIT",
    "SPEC_KEYS",
    "SPEC_VERSION",
    "WORST_CASES",
    "WORST_METRIC",
    "aggregate",
    "campaign_episodes",
    "chunk_digests",
    "chunk_name",
    "chunk_problem",
    "conditions_kwargs",
    "entry_labels",
    "episode_options",
    "episode_severity",
    "load_results",
    "parse_controllers",
    "parse_severities",
    "policy_loads",
    "replay",
    "report",
    "run_campaign",
    "run_chunk",
    "throughput",
    "to_markdown",
    "worst_cases",
    "worst_markdown",
]
