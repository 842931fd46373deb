"""Geofence and rally points over the MAVLink mission protocol, by hand with pymavlink as
QGroundControl does it (MISSION_TYPE_FENCE 1 / RALLY 2): upload (polygon vertices with param1 = the
vertex count, circles with param1 = the radius, the return point), download of the same items,
MISSION_CLEAR_ALL, SYS_STATUS geofence bits, arming
refused outside the inclusion fence; and hostile input, none of which changes what is stored:
a 10,000-item COUNT (NO_SPACE at once, capacity 64), NaN and latitude-91 positions, fewer than 3
vertices, a vertex count mismatch, a self-intersecting polygon, a negative radius, an upload
abandoned midway (given up after the retries, OPERATION_CANCELLED) and 9 rally points (capacity 8).
docs/geofence.md has the codes."""

import math

import pytest

from conftest import mav
from missionlib import (
    MISSION_ACCEPTED,
    MISSION_ERROR,
    MISSION_INVALID_PARAM1,
    MISSION_INVALID_PARAM5_X,
    MISSION_INVALID_PARAM7,
    MISSION_NO_SPACE,
    MISSION_OPERATION_CANCELLED,
    Item,
    download,
    ned_to_geodetic,
    same_item,
    upload,
)

FENCE = mav.MAV_MISSION_TYPE_FENCE
RALLY = mav.MAV_MISSION_TYPE_RALLY
GLOBAL = mav.MAV_FRAME_GLOBAL  # QGC sends fence items in frame 0
SYS_STATUS_GEOFENCE = mav.MAV_SYS_STATUS_GEOFENCE  # 0x100000


def geo_item(command: int, n: float, e: float, param1: float = 0.0, frame: int = GLOBAL, z: float = 0.0,
             mission_type: int = FENCE) -> Item:
    lat, lon = ned_to_geodetic(n, e)
    return Item(command, frame=frame, params=(param1, 0.0, 0.0, 0.0), x=round(lat * 1e7), y=round(lon * 1e7),
                z=z, mission_type=mission_type)


def polygon(corners, inclusion: bool = True) -> list[Item]:
    """QGC's polygon: one vertex item per corner, param1 = the vertex count."""
    cmd = (mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if inclusion
           else mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
    return [geo_item(cmd, n, e, float(len(corners))) for n, e in corners]


def circle(n: float, e: float, radius_m: float, inclusion: bool = False) -> Item:
    cmd = mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if inclusion else mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
    return geo_item(cmd, n, e, radius_m)


def rally(n: float, e: float, alt_m: float = 10.0) -> Item:
    return geo_item(mav.MAV_CMD_NAV_RALLY_POINT, n, e, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, z=alt_m,
                    mission_type=RALLY)


def square(cn: float, ce: float, half: float) -> list[tuple[float, float]]:
    return [(cn - half, ce - half), (cn + half, ce - half), (cn + half, ce + half), (cn - half, ce + half)]


def good_fence() -> list[Item]:
    return [*polygon(square(0, 0, 60)), circle(25.0, 0.0, 6.0),
            geo_item(mav.MAV_CMD_NAV_FENCE_RETURN_POINT, 1.0, 1.0)]


def assert_stored(c, mission_type: int, want: list[Item]):
    cnt, got = download(c, mission_type)
    assert cnt.count == len(want), f"{cnt.count} items stored, want {len(want)}"
    for k, (g, w) in enumerate(zip(got, want)):
        assert g.mission_type == mission_type and same_item(g, w), (k, g.to_dict())
    return cnt


def test_qgc_fence_and_rally_upload_download_clear(api):
    c = api
    fence = good_fence()
    r = upload(c, fence, FENCE)
    assert r.ack.type == MISSION_ACCEPTED and r.ack.mission_type == FENCE, r.ack.to_dict()
    assert all(m[0] == "MISSION_REQUEST_INT" for m in r.requests), r.requests
    assert [s for _, s, _ in r.requests] == list(range(len(fence)))
    assert_stored(c, FENCE, fence)
    # Float download (MISSION_REQUEST -> MISSION_ITEM in degrees).
    _, items = download(c, FENCE, use_int=False)
    lat0, _ = ned_to_geodetic(-60.0, -60.0)
    assert abs(items[0].x - lat0) < 1e-6 and items[0].param1 == 4.0, items[0].to_dict()
    st = c.fresh("SYS_STATUS")
    for f in ("present", "enabled", "health"):
        assert getattr(st, f"onboard_control_sensors_{f}") & SYS_STATUS_GEOFENCE, f

    points = [rally(30.0, 0.0), rally(-40.0, 10.0, 15.0)]
    r = upload(c, points, RALLY)
    assert r.ack.type == MISSION_ACCEPTED and r.ack.mission_type == RALLY, r.ack.to_dict()
    assert_stored(c, RALLY, points)
    assert_stored(c, FENCE, fence)  # untouched by the rally upload
    assert_stored(c, 0, [])

    # MISSION_CLEAR_ALL per type.
    c.mav.mission_clear_all_send(c.target_system, c.target_component, FENCE)
    a = c.recv("MISSION_ACK", 3.0, cond=lambda m: m.mission_type == FENCE)
    assert a.type == MISSION_ACCEPTED
    assert_stored(c, FENCE, [])
    assert_stored(c, RALLY, points)
    c.mav.mission_clear_all_send(c.target_system, c.target_component, mav.MAV_MISSION_TYPE_ALL)
    a = c.recv("MISSION_ACK", 3.0, cond=lambda m: m.mission_type == mav.MAV_MISSION_TYPE_ALL)
    assert a.type == MISSION_ACCEPTED
    assert_stored(c, RALLY, [])


def test_hostile_fence_and_rally_input_changes_nothing(sitl_factory, client_factory):
    # Fast simulated time: the abandoned upload's retries (0.5 s simulated each) pass quickly.
    s = sitl_factory(speed_factor=4.0)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    fence = good_fence()
    assert upload(c, fence, FENCE).ack.type == MISSION_ACCEPTED
    points = [rally(30.0, 0.0)]
    assert upload(c, points, RALLY).ack.type == MISSION_ACCEPTED

    # 10,000 vertices: refused at the COUNT, before any request.
    c.drain()
    r = upload(c, [], FENCE, count=10_000)
    assert r.ack.type == MISSION_NO_SPACE and not r.requests, (r.ack.to_dict(), r.requests[:3])
    assert any("max 64" in t for t in r.statustexts), r.statustexts
    # Exactly at capacity + 1 too; 64 is accepted (below).
    assert upload(c, [], FENCE, count=65).ack.type == MISSION_NO_SPACE

    sq = square(0, 0, 60)
    nan_vertex = polygon(sq)
    nan_vertex[2] = Item(nan_vertex[2].command, frame=GLOBAL, params=(4.0, 0, 0, 0), x=0, y=0, mission_type=FENCE)
    bow_tie = polygon([sq[0], sq[2], sq[1], sq[3]])
    lat91 = polygon(sq)
    lat91[1].x = 910_000_000
    cases = {
        "lat 0/lon 0 (no position)": (nan_vertex, MISSION_INVALID_PARAM5_X),
        "latitude 91": (lat91, MISSION_INVALID_PARAM5_X),
        "two vertices": (polygon(sq[:2]), MISSION_ERROR),
        "count mismatch": (polygon(sq)[:2] + polygon(sq + [(0.0, 70.0)])[2:], MISSION_ERROR),
        "open polygon": (polygon(sq)[:3] + [circle(0, 0, 5)], MISSION_ERROR),
        "open at the end": (polygon(sq)[:3], MISSION_ERROR),
        "self-intersecting": (bow_tie, MISSION_ERROR),
        "negative radius": ([circle(0, 0, -5.0)], MISSION_INVALID_PARAM1),
        "NaN radius": ([circle(0, 0, math.nan)], MISSION_INVALID_PARAM1),
        "a waypoint": ([geo_item(mav.MAV_CMD_NAV_WAYPOINT, 0, 0)], mav.MAV_MISSION_UNSUPPORTED),
    }
    # "open at the end": COUNT 3, all three sent, the fourth never exists -> refused at the last item.
    for name, (items, code) in cases.items():
        r = upload(c, items, FENCE)
        assert r.ack is not None and r.ack.type == code, f"{name}: {r.ack.to_dict() if r.ack else None}"
        assert r.ack.mission_type == FENCE, name
        assert_stored(c, FENCE, fence)

    # NaN latitude in a float MISSION_ITEM.
    c.drain()
    c.mav.mission_count_send(c.target_system, c.target_component, 3, FENCE)
    c.recv("MISSION_REQUEST_INT", 3.0, cond=lambda m: m.seq == 0 and m.mission_type == FENCE)
    c.mav.mission_item_send(c.target_system, c.target_component, 0, GLOBAL,
                            mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, 0, 1, 3.0, 0, 0, 0,
                            math.nan, 8.5, 0.0, FENCE)
    a = c.recv("MISSION_ACK", 3.0, cond=lambda m: m.mission_type == FENCE)
    assert a.type == MISSION_INVALID_PARAM5_X, a.to_dict()
    assert_stored(c, FENCE, fence)

    # Abandoned midway: answer two requests, then go silent -> retried, then OPERATION_CANCELLED.
    r = upload(c, polygon(sq), FENCE, timeout=15.0, on_request=lambda seq, m: "skip" if seq >= 2 else None)
    assert r.ack.type == MISSION_OPERATION_CANCELLED, r.ack.to_dict()
    assert sum(1 for _, s, _ in r.requests if s == 2) == 6, "first request + 5 retries"
    assert_stored(c, FENCE, fence)
    # Cancelled by the client midway.
    r = upload(c, polygon(sq), FENCE, on_request=lambda seq, m: "cancel" if seq == 2 else None)
    assert_stored(c, FENCE, fence)

    # Rally: latitude 91, NaN altitude, 9 points.
    bad = rally(10.0, 0.0)
    bad.x = 910_000_000
    assert upload(c, [rally(5.0, 0.0), bad], RALLY).ack.type == MISSION_INVALID_PARAM5_X
    nan_alt = rally(10.0, 0.0, math.nan)
    assert upload(c, [nan_alt], RALLY).ack.type == MISSION_INVALID_PARAM7
    assert upload(c, [rally(k, 0.0) for k in range(9)], RALLY).ack.type == MISSION_NO_SPACE
    assert_stored(c, RALLY, points)

    # Capacity is 64 items: 16 exclusion squares of 4 vertices fit.
    big = [it for k in range(16) for it in polygon(square(200.0 + 20 * k, 0.0, 5.0), inclusion=False)]
    r = upload(c, big, FENCE, timeout=15.0)
    assert r.ack.type == MISSION_ACCEPTED, r.ack.to_dict()
    assert assert_stored(c, FENCE, big).count == 64
    assert s.alive()


def test_arming_refused_outside_the_inclusion_fence(api):
    c = api
    c.wait_position_valid()
    # An inclusion square 100 m north: home is outside it.
    assert upload(c, polygon(square(100.0, 0.0, 20.0)), FENCE).ack.type == MISSION_ACCEPTED
    n0 = len(c.statustexts)
    ack = c.arm()
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack  # PX4: arming checks failed
    assert any("outside geofence" in t for t in c.statustexts[n0:]), c.statustexts[n0:]
    st = c.fresh("SYS_STATUS")
    assert not st.onboard_control_sensors_health & SYS_STATUS_GEOFENCE, "unhealthy while outside"
    # Inside an exclusion zone: also outside the fence.
    assert upload(c, [circle(0.0, 0.0, 10.0)], FENCE).ack.type == MISSION_ACCEPTED
    assert c.arm().result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    # Home inside the inclusion fence: arming works.
    assert upload(c, polygon(square(0.0, 0.0, 20.0)), FENCE).ack.type == MISSION_ACCEPTED
    ack = c.arm()
    assert ack.result == mav.MAV_RESULT_ACCEPTED, (ack, c.statustexts[-3:])
    c.wait_armed(True)
    assert c.disarm().result == mav.MAV_RESULT_ACCEPTED
