"""The MAVLink mission protocol by hand with pymavlink, on the ground (no flight): upload with
MISSION_REQUEST_INT only, download, atomic refusal (NaN, lat/lon 0, unsupported frame or command,
bad jump target, too many items), cancel and timeout with retries leaving the old mission, clear,
set current, MISSION_CURRENT contents, and fence/rally answers that let QGroundControl's connect
sequence finish."""

import math

import pytest

from conftest import HOME, mav
from missionlib import (
    MISSION_ACCEPTED,
    MISSION_INVALID_PARAM1,
    MISSION_INVALID_PARAM5_X,
    MISSION_INVALID_PARAM7,
    MISSION_INVALID_SEQUENCE,
    MISSION_NO_SPACE,
    MISSION_OPERATION_CANCELLED,
    MISSION_UNSUPPORTED,
    MISSION_UNSUPPORTED_FRAME,
    STATE_NO_MISSION,
    STATE_NOT_STARTED,
    Item,
    download,
    rtl_item,
    same_item,
    send_item,
    upload,
    waypoint,
)

SPEED = 4.0  # the protocol's timeouts are in simulated time, like PX4 SITL's lockstep clock


@pytest.fixture
def gcs(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    return c


def mission_a():
    # A camera item as MAVSDK's TAKE_PHOTO sends it: accepted, no effect in the SITL (as PX4 SITL).
    photo = Item(mav.MAV_CMD_IMAGE_START_CAPTURE, frame=mav.MAV_FRAME_MISSION, params=(0.0, 0.0, 1.0, math.nan),
                 z=math.nan)
    return [waypoint(10, 0, 10), waypoint(10, 10, 12, hold_s=1.0, radius_m=1.5), photo, rtl_item()]


def assert_stored(c, items):
    cnt, got = download(c)
    assert cnt.count == len(items), f"stored count {cnt.count}, want {len(items)}"
    for k, (g, w) in enumerate(zip(got, items)):
        assert same_item(g, w), f"item {k}: got {g.to_dict()}, want {w}"
    return cnt


def test_upload_download_round_trip_and_mission_current(gcs):
    c = gcs
    mc = c.recv("MISSION_CURRENT", 5.0)
    assert mc.total == 65535 and mc.mission_state == STATE_NO_MISSION, mc.to_dict()

    items = mission_a()
    res = upload(c, items)
    assert res.ack.type == MISSION_ACCEPTED, res.ack.to_dict()
    # (pymavlink 2.4's common.xml predates opaque_id / mission_id; MAVSDK reads them.)
    assert [r[0] for r in res.requests] == ["MISSION_REQUEST_INT"] * 4, "never the old MISSION_REQUEST"
    assert [r[1] for r in res.requests] == [0, 1, 2, 3]

    assert_stored(c, items)
    mc = c.fresh("MISSION_CURRENT", 3.0)
    assert (mc.seq, mc.total, mc.mission_state) == (0, 4, STATE_NOT_STARTED), mc.to_dict()
    assert mc.mission_mode == 2, "not in mission mode"

    # Float download (MISSION_REQUEST -> MISSION_ITEM in degrees, frame 6 -> 3).
    cnt, fl = download(c, use_int=False)
    assert [i.get_type() for i in fl] == ["MISSION_ITEM"] * 4
    assert fl[0].frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert abs(fl[0].x - items[0].x * 1e-7) < 1e-6 and abs(fl[0].y - items[0].y * 1e-7) < 1e-6

    # Set current -> MISSION_CURRENT at once.
    c.drain()
    c.mav.mission_set_current_send(c.target_system, c.target_component, 2)
    mc = c.recv("MISSION_CURRENT", 2.0, cond=lambda m: m.seq == 2, what="MISSION_CURRENT seq 2")
    assert mc.total == 4
    ack = c.command_long(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 1, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    c.recv("MISSION_CURRENT", 2.0, cond=lambda m: m.seq == 1, what="MISSION_CURRENT seq 1")
    ack = c.command_long(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 7, 0)
    assert ack.result == mav.MAV_RESULT_FAILED, "out of range: FAILED, as PX4's navigator"

    # A request beyond the list.
    c.drain()
    c.mav.mission_request_int_send(c.target_system, c.target_component, 9, 0)
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == MISSION_INVALID_SEQUENCE

    # Clear.
    c.drain()
    c.mav.mission_clear_all_send(c.target_system, c.target_component, 0)
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == MISSION_ACCEPTED
    cnt, _ = download(c)
    assert cnt.count == 0
    mc = c.fresh("MISSION_CURRENT", 3.0)
    assert mc.total == 65535 and mc.mission_state == STATE_NO_MISSION

    # MISSION_START without a mission: DENIED, as PX4's Commander.
    ack = c.command_long(mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_DENIED


@pytest.mark.parametrize(
    "bad,code",
    [
        (Item(mav.MAV_CMD_NAV_WAYPOINT, x=473977420, y=85455940, z=math.nan), MISSION_INVALID_PARAM7),
        (Item(mav.MAV_CMD_NAV_WAYPOINT, x=0, y=0, z=10.0), MISSION_INVALID_PARAM5_X),
        (Item(mav.MAV_CMD_NAV_WAYPOINT, frame=mav.MAV_FRAME_LOCAL_ENU, x=1, y=1, z=10.0), MISSION_UNSUPPORTED_FRAME),
        (Item(mav.MAV_CMD_NAV_LOITER_TURNS, x=473977420, y=85455940, z=10.0), MISSION_UNSUPPORTED),
        (Item(31999, frame=mav.MAV_FRAME_MISSION), MISSION_UNSUPPORTED),  # unknown to the dialect
        (Item(mav.MAV_CMD_DO_JUMP, frame=mav.MAV_FRAME_MISSION, params=(9.0, 1.0, 0.0, 0.0)), MISSION_INVALID_PARAM1),
    ],
    ids=["nan-altitude", "lat-lon-zero", "local-enu-frame", "loiter-turns", "unknown-command", "jump-out-of-range"],
)
def test_refused_upload_leaves_the_old_mission(gcs, bad, code):
    c = gcs
    old = mission_a()
    assert upload(c, old).ack.type == MISSION_ACCEPTED
    new = [waypoint(5, 5, 5), bad, waypoint(0, 5, 5)]
    res = upload(c, new)
    assert res.ack.type == code, f"ACK {res.ack.to_dict()}; texts {res.statustexts}"
    assert any("Mission item 1 refused" in t for t in res.statustexts), res.statustexts
    # The upload stopped at the bad item.
    assert [r[1] for r in res.requests] == [0, 1]
    assert_stored(c, old)


def test_cancel_timeout_busy_and_no_space(gcs):
    c = gcs
    old = mission_a()
    assert upload(c, old).ack.type == MISSION_ACCEPTED

    # The client cancels half-way.
    res = upload(c, [waypoint(1, 1, 5)] * 4, on_request=lambda seq, m: "cancel" if seq == 2 else None)
    assert any("cancelled" in t for t in res.statustexts), res.statustexts
    assert_stored(c, old)

    # The client stops answering at item 1: the vehicle re-requests every 0.5 s (simulated),
    # 5 times, then gives up with OPERATION_CANCELLED.
    res = upload(c, [waypoint(1, 1, 5)] * 3, on_request=lambda seq, m: "skip" if seq == 1 else None, timeout=10)
    assert res.ack.type == MISSION_OPERATION_CANCELLED, res.ack.to_dict()
    seqs = [r[1] for r in res.requests]
    assert seqs == [0, 1, 1, 1, 1, 1, 1], f"1 request + 5 retries of item 1: {seqs}"
    gaps = [b[2] - a[2] for a, b in zip(res.requests[1:], res.requests[2:])]
    assert all(abs(g * SPEED - 0.5) < 0.2 for g in gaps), f"retry period 0.5 s simulated: {gaps}"
    assert any("timed out" in t for t in res.statustexts), res.statustexts
    assert_stored(c, old)

    # A lost request: the client repeats its previous item, the vehicle asks again at once.
    sent = []

    def dup(seq, m):
        sent.append(seq)
        if seq == 1 and sent.count(1) == 1:
            send_item(c, 0, waypoint(1, 1, 5))  # a stale repeat before answering
        return None

    res = upload(c, [waypoint(1, 1, 5), waypoint(2, 2, 5)], on_request=dup)
    assert res.ack.type == MISSION_ACCEPTED
    assert_stored(c, [waypoint(1, 1, 5), waypoint(2, 2, 5)])

    # The final ACK got lost: the client sends its last item again and gets the ACK again.
    c.drain()
    send_item(c, 1, waypoint(2, 2, 5))
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == MISSION_ACCEPTED

    # A second client's upload during an upload: MAV_MISSION_DENIED, the first goes on.
    c.drain()
    c.mav.mission_count_send(c.target_system, c.target_component, 2, 0)
    c.recv("MISSION_REQUEST_INT", 2.0, cond=lambda m: m.seq == 0)
    c.mav.srcSystem = 254
    c.mav.mission_count_send(c.target_system, c.target_component, 1, 0)
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == mav.MAV_MISSION_DENIED and ack.target_system == 254
    c.mav.srcSystem = 255
    send_item(c, 0, waypoint(3, 3, 5))
    c.recv("MISSION_REQUEST_INT", 2.0, cond=lambda m: m.seq == 1)
    send_item(c, 1, waypoint(4, 4, 5))
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == MISSION_ACCEPTED

    # Too many items.
    c.drain()
    c.mav.mission_count_send(c.target_system, c.target_component, 129, 0)
    ack = c.recv("MISSION_ACK", 2.0)
    assert ack.type == MISSION_NO_SPACE
    assert_stored(c, [waypoint(3, 3, 5), waypoint(4, 4, 5)])

    # COUNT 0 clears.
    res = upload(c, [])
    assert res.ack.type == MISSION_ACCEPTED
    assert download(c)[0].count == 0


def test_fence_and_rally_answer_like_qgroundcontrol_expects(gcs):
    c = gcs
    # QGroundControl's connect sequence: mission, fence, rally lists.
    for t in (0, 1, 2):
        cnt, items = download(c, mission_type=t, timeout=2.0)
        assert cnt.count == 0 and cnt.mission_type == t, cnt.to_dict()
    # Empty fence/rally uploads and clears are accepted; a fence circle is a fence item, not a
    # rally point (fence and rally in depth: test_geofence_protocol.py).
    for t in (1, 2):
        res = upload(c, [], mission_type=t, timeout=2.0)
        assert res.ack.type == MISSION_ACCEPTED and res.ack.mission_type == t
        fence_point = Item(mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, params=(50.0, 0, 0, 0),
                           x=round(HOME[0] * 1e7), y=round(HOME[1] * 1e7), mission_type=t)
        res = upload(c, [fence_point], mission_type=t, timeout=2.0)
        want = MISSION_ACCEPTED if t == 1 else MISSION_UNSUPPORTED
        assert res.ack.type == want and res.ack.mission_type == t, res.ack.to_dict()
        c.drain()
        c.mav.mission_clear_all_send(c.target_system, c.target_component, t)
        ack = c.recv("MISSION_ACK", 2.0)
        assert ack.type == MISSION_ACCEPTED and ack.mission_type == t
    # The autopilot advertises MISSION_INT (MAVSDK needs it), fence and rally.
    ack = c.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    av = c.recv("AUTOPILOT_VERSION", 2.0)
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
