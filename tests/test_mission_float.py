"""Float MISSION_ITEM clients (docs/mission-items.md, "Float clients"), real pymavlink over UDP:

- a client that answers only MISSION_REQUEST, with MISSION_ITEM (lat/lon in degrees), uploads a
  mission: its first MISSION_REQUEST_INT goes unanswered, the retry asks with MISSION_REQUEST, and
  every later request is a MISSION_REQUEST (PX4 requests items the way the client uploads them);
  its next upload is asked with MISSION_REQUEST from the first item;
- a client that answers MISSION_REQUEST_INT with MISSION_ACK MAV_MISSION_UNSUPPORTED (PX4's
  switch) is asked again at once with MISSION_REQUEST;
- the float download (MISSION_REQUEST -> MISSION_ITEM) gives lat/lon in degrees and the float
  frame numbers; an INT download of the same mission gives the 1e-7 deg of the float values.
"""

import math
import struct
import time

from conftest import MavClient, mav
from missionlib import MISSION_ACCEPTED, download, ned_to_geodetic

POINTS = [(10.0, 0.0, 10.0), (10.0, 10.0, 12.0), (0.0, 10.0, 8.0)]
RETRY_S = 0.5  # sitl/src/mavlink/mission RETRY_S


def f32(x: float) -> float:
    return struct.unpack("f", struct.pack("f", x))[0]


def float_items():
    items = []
    for n, e, alt in POINTS:
        lat, lon = ned_to_geodetic(n, e)
        items.append((mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, (0.0, 1.5, 0.0, math.nan),
                      lat, lon, alt))
    items.append((mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, mav.MAV_FRAME_MISSION, (0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0))
    return items


def float_upload(c: MavClient, items, ack_unsupported: bool = False, timeout: float = 8.0):
    """MISSION_COUNT, then answer MISSION_REQUEST with MISSION_ITEM only; MISSION_REQUEST_INT is
    ignored (or answered MISSION_ACK UNSUPPORTED). Returns (ack, [(type, seq, time)])."""
    c.drain()
    seen = []
    c.mav.mission_count_send(c.target_system, c.target_component, len(items), 0)
    deadline = time.monotonic() + timeout
    while True:
        m = c.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], max(0.05, deadline - time.monotonic()),
                   what="request or ack")
        if m.get_type() == "MISSION_ACK":
            return m, seen
        seen.append((m.get_type(), m.seq, time.monotonic()))
        if m.get_type() == "MISSION_REQUEST_INT":
            if ack_unsupported:
                c.mav.mission_ack_send(c.target_system, c.target_component, mav.MAV_MISSION_UNSUPPORTED, 0)
            continue
        cmd, frame, p, lat, lon, alt = items[m.seq]
        c.mav.mission_item_send(c.target_system, c.target_component, m.seq, frame, cmd, 0, 1, *p, lat, lon, alt, 0)


def test_float_only_clients_upload_and_download(sitl, client_factory):
    c = client_factory(sitl.gcs_pymavlink, name="float-gcs")
    c.wait_heartbeat()
    items = float_items()

    ack, seen = float_upload(c, items)
    assert ack.type == MISSION_ACCEPTED, (ack.to_dict(), seen)
    kinds = [k for k, _, _ in seen]
    assert kinds == ["MISSION_REQUEST_INT"] + ["MISSION_REQUEST"] * len(items), seen
    assert [s for _, s, _ in seen] == [0] + list(range(len(items))), seen
    wait = seen[1][2] - seen[0][2]
    assert 0.8 * RETRY_S <= wait < 3 * RETRY_S, f"retry after {wait:.2f} s"

    # The client is now known to upload float: asked with MISSION_REQUEST from the first item.
    ack, seen = float_upload(c, items)
    assert ack.type == MISSION_ACCEPTED, (ack.to_dict(), seen)
    assert [k for k, _, _ in seen] == ["MISSION_REQUEST"] * len(items), seen

    # Float download: MISSION_ITEM, degrees, float frames.
    cnt, got = download(c, use_int=False)
    assert cnt.count == len(items)
    for k, (g, w) in enumerate(zip(got, items)):
        cmd, frame, p, lat, lon, alt = w
        assert (g.command, g.frame, g.seq) == (cmd, frame, k), g.to_dict()
        if cmd == mav.MAV_CMD_NAV_WAYPOINT:
            assert abs(g.x - lat) < 1e-5 and abs(g.y - lon) < 1e-5, (g.x, g.y, lat, lon)
            assert g.z == f32(alt) and g.param2 == f32(1.5), g.to_dict()
    # INT download of the same mission: 1e-7 deg of the float32 values sent.
    cnt, got_int = download(c, use_int=True)
    for g, w in zip(got_int, items):
        if w[0] == mav.MAV_CMD_NAV_WAYPOINT:
            assert g.frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, g.to_dict()
            assert g.x == round(f32(w[3]) * 1e7) and g.y == round(f32(w[4]) * 1e7), (g.x, g.y, w)


def test_ack_unsupported_switches_to_float_requests(sitl, client_factory):
    c = client_factory(sitl.api_pymavlink, name="api-float", source_system=250)
    c.wait_heartbeat()
    ack, seen = float_upload(c, float_items(), ack_unsupported=True)
    assert ack.type == MISSION_ACCEPTED, (ack.to_dict(), seen)
    assert seen[0][0] == "MISSION_REQUEST_INT" and seen[1][:2] == ("MISSION_REQUEST", 0), seen
    assert seen[1][2] - seen[0][2] < 0.8 * RETRY_S, "asked again at once, not after the retry time"
    assert all(k == "MISSION_REQUEST" for k, _, _ in seen[1:]), seen
