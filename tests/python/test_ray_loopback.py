"""A local Ray started by the project listens on the loopback interface only (Ray has no
authentication: a server on every interface lets anyone on the network submit work)."""

from __future__ import annotations

import ipaddress
import os
import sys

import pytest

ray = pytest.importorskip("ray")

from hsv_env import cluster  # noqa: E402

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")


def _listening_sockets() -> list[tuple[int, str, str, int]]:
    """(pid, process name, address, port) of every listening TCP socket of this process and its
    descendants (the local Ray's GCS, raylet and workers), from /proc."""
    inodes: dict[str, tuple[str, int]] = {}
    for table, v6 in (("/proc/net/tcp", False), ("/proc/net/tcp6", True)):
        try:
            rows = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            f = row.split()
            if f[3] != "0A":  # TCP_LISTEN
                continue
            ip_hex, port_hex = f[1].split(":")
            raw = bytes.fromhex(ip_hex)
            if v6:  # four little-endian 32-bit words
                ip = str(
                    ipaddress.IPv6Address(b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4)))
                )
            else:
                ip = str(ipaddress.IPv4Address(raw[::-1]))
            inodes[f[9]] = (ip, int(port_hex, 16))
    children: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = open(f"/proc/{d}/stat").read()
            except OSError:
                continue
            children.setdefault(int(stat.rsplit(")", 1)[1].split()[1]), []).append(int(d))
    todo, out = [os.getpid()], []
    while todo:
        pid = todo.pop()
        todo += children.get(pid, [])
        try:
            name = open(f"/proc/{pid}/comm").read().strip()
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith("socket:[") and target[8:-1] in inodes:
                out.append((pid, name, *inodes[target[8:-1]]))
    return sorted(set(out))


def _loopback(ip: str) -> bool:
    a = ipaddress.ip_address(ip)
    if isinstance(a, ipaddress.IPv6Address) and a.ipv4_mapped is not None:
        a = a.ipv4_mapped
    return a.is_loopback


def test_local_ray_listens_on_loopback_only():
    if ray.is_initialized():
        pytest.fail("a Ray instance is already running in this process")
    before = {s[3] for s in _listening_sockets()}
    env_before = os.environ.get(cluster.LOCAL_ONLY_ENV)
    assert cluster.init(num_cpus=1)
    try:

        @ray.remote
        def one() -> int:
            return 1

        assert ray.get(one.remote()) == 1  # a worker is up and listening too
        socks = [s for s in _listening_sockets() if s[3] not in before]
        names = {s[1] for s in socks}
        assert "gcs_server" in names and "raylet" in names, socks  # the test sees Ray's servers
        exposed = [s for s in socks if not _loopback(s[2])]
        assert not exposed, f"listening beyond the loopback interface: {exposed}"
    finally:
        cluster.shutdown()
    assert os.environ.get(cluster.LOCAL_ONLY_ENV) == env_before  # the setting is undone
