"""Ray for the campaign and tuning commands: a local instance bound to the loopback interface, or
a cluster the user runs.

Ray has no authentication: anyone who reaches its ports can submit work. [`init`][hsv_env.cluster.init] without an
address therefore starts a local Ray whose every server (GCS, raylet, workers, runtime-env agent)
listens on 127.0.0.1 only, with no dashboard. Ray binds its servers to the node IP address, and
on Linux it replaces a loopback ``_node_ip_address`` by the machine's routable address unless
``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` (Ray's switch for single-machine instances); [`init`][hsv_env.cluster.init]
sets both, for the Ray versions that ``pyproject.toml`` allows. A cluster joined with an address
(``--address``) is the user's: its network exposure and access control are theirs to secure
(docs/security.md).
"""

from __future__ import annotations

import os
from typing import Any

#: the only interface a local Ray listens on
LOOPBACK = "127.0.0.1"
#: Ray's switch: with "0" the node IP of a local instance stays the loopback address
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"

_saved: list[tuple[str | None, Any]] = []


def start_local(num_cpus: int | None = None, **kwargs: Any) -> None:
    """Starts a local Ray of ``num_cpus`` CPUs (default: all) listening on [`LOOPBACK`][hsv_env.cluster.LOOPBACK] only."""
    previous = os.environ.get(LOCAL_ONLY_ENV)
    os.environ[LOCAL_ONLY_ENV] = "0"  # inherited by the GCS, the raylet and every worker
    import ray
    from ray._private import ray_constants

    _saved.append((previous, ray_constants.ENABLE_RAY_CLUSTER))
    ray_constants.ENABLE_RAY_CLUSTER = (
        False  # read when the node IP is resolved (ray imported earlier)
    )
    try:
        ray.init(num_cpus=num_cpus or os.cpu_count() or 1, include_dashboard=False,
                 log_to_driver=False, _node_ip_address=LOOPBACK, **kwargs)  # fmt: skip
    except BaseException:
        _restore()
        raise


def _restore() -> None:
    if not _saved:
        return
    previous, flag = _saved.pop()
    from ray._private import ray_constants

    ray_constants.ENABLE_RAY_CLUSTER = flag
    if previous is None:
        os.environ.pop(LOCAL_ONLY_ENV, None)
    else:
        os.environ[LOCAL_ONLY_ENV] = previous


def init(address: str | None = None, num_cpus: int | None = None, **kwargs: Any) -> bool:
    """Connects to Ray: to the cluster at ``address``, or a new local instance on the loopback
    interface ([`start_local`][hsv_env.cluster.start_local]). Returns whether this call started Ray (and [`shutdown`][hsv_env.cluster.shutdown]
    should stop it); an instance already running is used as it is."""
    import ray

    if ray.is_initialized():
        return False
    if address is None:
        start_local(num_cpus, **kwargs)
    else:
        ray.init(address=address, log_to_driver=False, **kwargs)
    return True


def shutdown() -> None:
    """Stops Ray and undoes [`start_local`][hsv_env.cluster.start_local]'s settings."""
    import ray

    ray.shutdown()
    _restore()


__all__ = ["LOCAL_ONLY_ENV", "LOOPBACK", "init", "shutdown", "start_local"]
