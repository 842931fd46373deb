"""Bounded link under attack (docs/security-bounds.md): 100 datagrams of 64 KB packed with
PARAM_REQUEST_LISTs and a churn of 2,000 source ports, all on loopback, while a legitimate
pymavlink client keeps its telemetry and still fetches the whole parameter list, and the SITL's
memory stays flat."""

import socket
import threading
import time

import pytest

from conftest import mav

UDP_MAX = 65_507  # largest UDP payload over IPv4
FLOOD_DATAGRAMS = 100
CHURN_PORTS = 2_000
RSS_GROWTH_MAX_KB = 10 * 1024


def vm_rss_kb(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS line")


def packer(src_system: int):
    return mav.MAVLink(None, srcSystem=src_system, srcComponent=1)


def packed_param_request_lists(target_system: int) -> bytes:
    one = mav.MAVLink_param_request_list_message(target_system, 1).pack(packer(200))
    return one * (UDP_MAX // len(one))


def fetch_all(api, timeout=15.0):
    """PARAM_REQUEST_LIST, then every PARAM_VALUE of the list; returns {index: name}, count."""
    got = {}
    api.drain()
    api.mav.param_request_list_send(api.target_system, api.target_component)
    first = api.recv("PARAM_VALUE", 5.0, what="first PARAM_VALUE after PARAM_REQUEST_LIST")
    count = first.param_count
    if first.param_id != "_HASH_CHECK":  # PX4's list starts with the hash (index -1)
        got[first.param_index] = first.param_id
    deadline = time.monotonic() + timeout
    while len(got) < count and time.monotonic() < deadline:
        m = api.recv("PARAM_VALUE", max(0.05, deadline - time.monotonic()))
        if m.param_count == count and m.param_id != "_HASH_CHECK":
            got[m.param_index] = m.param_id
    return got, count


def max_gap(times):
    return max((b - a for a, b in zip(times, times[1:])), default=float("inf"))


@pytest.mark.timeout(120)
def test_flood_and_churn_leave_the_link_usable_and_memory_flat(sitl, api):
    pid = sitl.proc.pid
    got, count = fetch_all(api)
    assert len(got) == count, f"before the attack: {len(got)} of {count}"
    api.pump(1.0)
    rss_before = vm_rss_kb(pid)

    # The legitimate client keeps receiving (and heart-beating) on its own thread while the
    # attack runs from other sockets on the main thread.
    attitude_times = []
    stop = threading.Event()
    api.hooks.append(lambda m: attitude_times.append(m._t) if m.get_type() == "ATTITUDE" else None)
    hb_from = len(api.heartbeats)

    def monitor():
        while not stop.is_set():
            api.pump(0.05)

    th = threading.Thread(target=monitor, daemon=True)
    t_attack = time.monotonic()
    th.start()
    try:
        flood = packed_param_request_lists(api.target_system)
        targets = [("127.0.0.1", sitl.api_port), ("127.0.0.1", sitl.gcs_port)]
        attacker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            deadline = time.monotonic() + 20.0
            for k in range(FLOOD_DATAGRAMS):
                if time.monotonic() > deadline:
                    break
                attacker.sendto(flood, targets[k % 2])
                time.sleep(0.002)
        finally:
            attacker.close()
        # The churn: each new source port says HEARTBEAT and asks for the parameter list.
        p = packer(201)
        hb = mav.MAVLink_heartbeat_message(
            mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE, 3
        ).pack(p)
        req = mav.MAVLink_param_request_list_message(api.target_system, 1).pack(p)
        deadline = time.monotonic() + 20.0
        for k in range(CHURN_PORTS):
            if time.monotonic() > deadline:
                break
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                s.sendto(hb + req, targets[k % 2])
            finally:
                s.close()
        # Let the vehicle work through what was accepted.
        time.sleep(2.0)
    finally:
        stop.set()
        th.join(timeout=5.0)
    assert not th.is_alive()
    attack_s = time.monotonic() - t_attack

    assert sitl.alive(), "SITL died under the attack"
    hb_times = [t for t, _ in api.heartbeats[hb_from:]]
    assert len(hb_times) >= int(attack_s) - 1, f"{len(hb_times)} heartbeats in {attack_s:.1f} s"
    # HEARTBEAT is 1 Hz (PX4): none may come more than 0.5 s late.
    assert max_gap(hb_times) < 1.5, f"HEARTBEAT gap {max_gap(hb_times):.2f} s"
    # ATTITUDE is 50 Hz: no gap of half a second.
    assert max_gap(attitude_times) < 0.5, f"ATTITUDE gap {max_gap(attitude_times):.2f} s"

    got, count = fetch_all(api)
    missing = sorted(set(range(count)) - set(got))
    assert not missing, f"after the attack, indices never received: {missing}"

    rss_after = vm_rss_kb(pid)
    grew = rss_after - rss_before
    print(f"VmRSS before {rss_before} kB, after {rss_after} kB, grew {grew} kB; attack {attack_s:.1f} s")
    assert grew < RSS_GROWTH_MAX_KB, f"RSS grew {grew} kB"
