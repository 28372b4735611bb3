"""With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST a node binds its DDS ports on loopback only (ros/dds.py applies
config/dds/fastdds_loopback.xml): read from the node process's own sockets (/proc/<pid>/fd and /proc/net/udp)."""

from __future__ import annotations

import os
import socket
import struct
import sys
import time

import pytest

from ros import helpers as H
from vistamp_ros.ros.dds import PROFILE_VARIABLE, stay_on_machine
from vistamp_ros.ros.processes import LoggedProcess

pytestmark = pytest.mark.ros


def udp_sockets(pid: int) -> list[tuple[str, int]]:
    """(local address, port) of every UDP socket the process holds."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for line in open(f"/proc/{pid}/net/udp").readlines()[1:]:
        fields = line.split()
        if fields[9] in inodes:
            addr, port = fields[1].split(":")
            out.append((socket.inet_ntoa(struct.pack("<I", int(addr, 16))), int(port, 16)))
    return sorted(set(out))


def _domain_ports(sockets, domain_id: int):
    """The sockets on the domain's RTPS ports (7400 + 250 d + [0, 250): discovery and user traffic)."""
    base = 7400 + 250 * domain_id
    return [(a, p) for a, p in sockets if base <= p < base + 250]


def _node_sockets(ros, tmp_path, env, name):
    proc = LoggedProcess([sys.executable, "-m", "vistamp_ros.ros.static_tf", "--parent", "world", "--child", name,
                          "--xyz", "0", "0", "0", "--rpy", "0", "0", "0"], env, tmp_path / f"{name}.log")
    try:
        assert H.wait_until(lambda: "publishing on /tf_static" in proc.output(), 30.0), proc.output()
        time.sleep(0.5)
        return udp_sockets(proc.proc.pid)
    finally:
        proc.proc.terminate()
        proc.proc.wait(timeout=20)


def test_the_domain_ports_listen_on_loopback_only(ros, tmp_path):
    env = {k: v for k, v in ros.env.items() if k != PROFILE_VARIABLE}
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    ours = _domain_ports(_node_sockets(ros, tmp_path, env, "loopback_probe"), ros.domain_id)
    assert ours and all(addr == "127.0.0.1" for addr, _port in ours), ours
    # the same node with Fast DDS's defaults (a profile of the user's own that names no transports) listens on
    # every interface: what the profile prevents
    (tmp_path / "defaults.xml").write_text('<?xml version="1.0" encoding="UTF-8" ?>\n'
                                           '<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">'
                                           '<profiles/></dds>\n')
    plain = _domain_ports(_node_sockets(ros, tmp_path, {**env, PROFILE_VARIABLE: str(tmp_path / "defaults.xml")},
                                        "default_probe"), ros.domain_id)
    assert any(addr == "0.0.0.0" for addr, _port in plain), plain


def test_the_profile_is_applied_only_when_discovery_stays_local():
    local = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert stay_on_machine(local).endswith("config/dds/fastdds_loopback.xml") and local[PROFILE_VARIABLE]
    users = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", PROFILE_VARIABLE: "/etc/cell/fastdds.xml"}
    assert stay_on_machine(users) == "/etc/cell/fastdds.xml"  # a profile of the user's own wins
    subnet = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert stay_on_machine(subnet) is None and PROFILE_VARIABLE not in subnet
    cyclone = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}
    assert stay_on_machine(cyclone) is None and PROFILE_VARIABLE not in cyclone
