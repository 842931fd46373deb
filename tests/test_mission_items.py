"""Mission items beyond waypoints, flown by pymavlink over UDP (docs/mission-items.md), one SITL
for the module:

- refused at upload with PX4's code: NAV_LOITER_TURNS, CONDITION_YAW (PX4 parses neither),
  DO_VTOL_TRANSITION on a multicopter (MAV_MISSION_UNSUPPORTED), bad parameters (INVALID_PARAMn);
- flown: NAV_TAKEOFF, NAV_LOITER_TO_ALT, DO_SET_CAM_TRIGG_DIST (CAMERA_TRIGGER every 4 m), a
  waypoint with its own acceptance radius (param2) and yaw (param4), DO_SET_HOME (HOME_POSITION
  moves), IMAGE_START_CAPTURE (3 pictures 0.5 s apart), then Return with RTL_TYPE 1 jumps to
  DO_LAND_START and lands at the mission's NAV_LAND, not at home.
"""

import math
import time

import pytest

from conftest import HOME, MavClient, Sitl, mav
from missionlib import (
    MISSION_ACCEPTED,
    MISSION_INVALID_PARAM1,
    MISSION_INVALID_PARAM5_X,
    MISSION_UNSUPPORTED,
    Item,
    download,
    geodetic_to_ned,
    ned_to_geodetic,
    upload,
    waypoint,
)

SPEED = 5.0
MISSION = mav.MAV_FRAME_MISSION
MISSION_INVALID_PARAM3 = 8


@pytest.fixture(scope="module")
def sitl_mod(tmp_path_factory):
    s = Sitl(tmp_path_factory.mktemp("items"), "items", (), SPEED).start()
    yield s
    s.stop()
    assert "panicked" not in s.log_text(), s.log_tail()


@pytest.fixture(scope="module")
def c(sitl_mod):
    c = MavClient(sitl_mod.api_pymavlink, name="api")
    c.wait_heartbeat()
    c.wait_position_valid()
    yield c
    c.close()


def do(command, *params, x=0, y=0, z=0.0):
    p = (list(params) + [0.0] * 4)[:4]
    return Item(command, frame=MISSION, params=tuple(p), x=x, y=y, z=z)


def at(command, n, e, alt, params=(0.0, 0.0, 0.0, math.nan)):
    lat, lon = ned_to_geodetic(n, e)
    return Item(command, params=params, x=round(lat * 1e7), y=round(lon * 1e7), z=alt)


@pytest.mark.parametrize(
    "bad,code",
    [
        (at(mav.MAV_CMD_NAV_LOITER_TURNS, 5, 5, 10, (2.0, 0.0, 5.0, 0.0)), MISSION_UNSUPPORTED),
        (do(mav.MAV_CMD_CONDITION_YAW, 90.0, 10.0, 1.0, 0.0), MISSION_UNSUPPORTED),
        (do(mav.MAV_CMD_DO_VTOL_TRANSITION, 4.0), MISSION_UNSUPPORTED),
        (do(mav.MAV_CMD_DO_SET_ROI, 7.0), MISSION_INVALID_PARAM1),
        (do(mav.MAV_CMD_CONDITION_DELAY, -1.0), MISSION_INVALID_PARAM1),
        (do(mav.MAV_CMD_IMAGE_START_CAPTURE, 0.0, 1.0, 2.5), MISSION_INVALID_PARAM3),
        (do(mav.MAV_CMD_DO_SET_HOME, 0.0, x=910_000_000, y=85455940, z=488.0), MISSION_INVALID_PARAM5_X),
    ],
    ids=["loiter-turns", "condition-yaw", "vtol-transition", "roi-mode", "negative-delay", "photo-count",
         "set-home-lat-91"],
)
def test_refused_with_px4_code(c, bad, code):
    assert upload(c, [waypoint(1, 1, 5)]).ack.type == MISSION_ACCEPTED
    res = upload(c, [waypoint(5, 5, 5), bad])
    assert res.ack.type == code, f"ACK {res.ack.to_dict()}; texts {res.statustexts}"
    assert any("Mission item 1 refused" in t for t in res.statustexts), res.statustexts
    _, stored = download(c)
    assert len(stored) == 1 and stored[0].x == waypoint(1, 1, 5).x, "the old mission is kept"


LAND_NE = (6.0, 6.0)
NEW_HOME_NE = (12.0, 0.0)


def mission():
    lat_h, lon_h = ned_to_geodetic(*NEW_HOME_NE)
    return [
        Item(mav.MAV_CMD_NAV_TAKEOFF, params=(0.0, 0.0, 0.0, math.nan), z=6.0),  # 0, here
        Item(mav.MAV_CMD_NAV_LOITER_TO_ALT, params=(0.0, 0.0, 0.0, 0.0), z=10.0),  # 1, here
        do(mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 4.0, 0.0, 1.0),  # 2
        at(mav.MAV_CMD_NAV_WAYPOINT, 12, 0, 10, (0.0, 0.4, 0.0, 90.0)),  # 3: radius 0.4 m, yaw 90
        do(mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 0.0),  # 4
        do(mav.MAV_CMD_DO_SET_HOME, 0.0, x=round(lat_h * 1e7), y=round(lon_h * 1e7), z=HOME[2]),  # 5
        do(mav.MAV_CMD_IMAGE_START_CAPTURE, 0.0, 0.5, 3.0),  # 6
        at(mav.MAV_CMD_NAV_WAYPOINT, 12, 12, 10, (1.0, 0.0, 0.0, math.nan)),  # 7: hold 1 s
        at(mav.MAV_CMD_NAV_WAYPOINT, 0, 12, 10),  # 8: skipped by RTL_TYPE 1
        do(mav.MAV_CMD_DO_LAND_START),  # 9
        at(mav.MAV_CMD_NAV_WAYPOINT, *LAND_NE, 8),  # 10
        at(mav.MAV_CMD_NAV_LAND, *LAND_NE, 0.0),  # 11
    ]


def test_items_flown_and_rtl_type_1_lands_via_the_mission(c):
    assert c.param_set("RTL_TYPE", 1, mav.MAV_PARAM_TYPE_INT32) is not None
    items = mission()
    res = upload(c, items)
    assert res.ack.type == MISSION_ACCEPTED, (res.ack.to_dict(), res.statustexts)

    reached, triggers, currents = {}, [], []

    def hook(m):
        t = m.get_type()
        if t == "MISSION_ITEM_REACHED" and m.seq not in reached:
            lp, att = c.last.get("LOCAL_POSITION_NED"), c.last.get("ATTITUDE")
            reached[m.seq] = (lp.x, lp.y, lp.z, att.yaw if att else None)
        elif t == "CAMERA_TRIGGER":
            lp = c.last.get("LOCAL_POSITION_NED")
            triggers.append((m.seq, m.time_usec, (lp.x, lp.y)))
        elif t == "MISSION_CURRENT" and (not currents or currents[-1] != m.seq):
            currents.append(m.seq)

    c.hooks.append(hook)
    try:
        for msg_id in (mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, mav.MAVLINK_MSG_ID_ATTITUDE):
            c.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 20_000)
        assert c.arm().result == mav.MAV_RESULT_ACCEPTED
        assert c.command_long(mav.MAV_CMD_MISSION_START, 0, 0).result == mav.MAV_RESULT_ACCEPTED
        c.wait_until(lambda: 7 in reached, 60.0, "item 7 reached")
        ack = c.command_long(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
        c.wait_mode("MISSION", 3.0)  # RTL_TYPE 1: the mission landing is flown
        c.wait_until(lambda: not c.armed(), 60.0, "landed and disarmed")
        lp = c.local_position()
    finally:
        c.hooks.remove(hook)

    # Loiter to altitude: climbed from the 6 m takeoff to 10 m where it was (reached within
    # NAV_MC_ALT_RAD 0.8 m; the position sample lags by up to one 50 Hz message, 0.1 s simulated).
    x, y, z, _ = reached[1]
    assert -z >= 10.0 - 0.8 - 0.3 and math.hypot(x, y) < 1.0, reached[1]
    assert abs(-reached[3][2] - 10.0) < 0.5, reached[3]
    # Waypoint 3: within its own 0.4 m radius (NAV_ACC_RAD is 2 m; the sample taken before the
    # MISSION_ITEM_REACHED lags by up to 0.1 s simulated, < 0.1 m at the arrival speed), heading
    # 90 deg there.
    x, y, z, yaw = reached[3]
    assert math.hypot(x - 12.0, y) <= 0.4 + 0.1, f"waypoint 3 reached {math.hypot(x - 12.0, y):.2f} m away"
    assert abs(math.remainder(yaw - math.pi / 2, 2 * math.pi)) < 0.15, f"yaw {math.degrees(yaw):.1f} deg"
    # Home moved to the DO_SET_HOME point.
    c.send_command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    hp = c.recv("HOME_POSITION", 3.0)
    hn, he = geodetic_to_ned(hp.latitude * 1e-7, hp.longitude * 1e-7)
    assert math.hypot(hn - NEW_HOME_NE[0], he - NEW_HOME_NE[1]) < 0.5, (hn, he)
    # RTL_TYPE 1: item 8 skipped, the landing sequence flown, landed at the mission's NAV_LAND.
    assert 8 not in reached and 10 in reached and 11 in reached, sorted(reached)
    # (DO_LAND_START 9 is done in the same step it becomes current: MISSION_CURRENT goes 8 -> 10)
    assert currents[currents.index(8) + 1] == 10, currents
    d_land = math.hypot(lp.x - LAND_NE[0], lp.y - LAND_NE[1])
    assert d_land < 1.0, f"landed {d_land:.2f} m from the mission landing point"
    # CAMERA_TRIGGER: consecutive seq from 0; distance mode every 4 m on the 12 m leg (0, 4, 8,
    # and 12 only if reached beyond 12 m), then 3 interval pictures 0.5 s (simulated) apart.
    seqs = [s for s, _, _ in triggers]
    assert seqs == list(range(len(seqs))), seqs
    dist = [p for _, _, p in triggers[:-3]]
    assert len(dist) in (3, 4), triggers
    # (positions are the last LOCAL_POSITION_NED before each CAMERA_TRIGGER: up to 0.1 s simulated
    # old, up to 0.5 m at cruise speed; the first picture is taken at rest, so only the spacing of
    # the later ones, sampled with the same lag, is checked tightly)
    gaps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(dist, dist[1:])]
    assert 4.0 - 0.5 <= gaps[0] < 4.6 and all(4.0 - 0.1 <= g < 4.6 for g in gaps[1:]), dist
    assert all(abs(p[1]) < 0.5 for p in dist), dist
    dt = [(b - a) * 1e-6 for (_, a, _), (_, b, _) in zip(triggers[-3:], triggers[-2:])]
    assert all(abs(d - 0.5) < 0.03 for d in dt), dt
    print(f"items: waypoint 3 at {math.hypot(reached[3][0] - 12.0, reached[3][1]):.2f} m (radius 0.4), "
          f"yaw {math.degrees(reached[3][3]):.1f} deg; landed {d_land:.2f} m from the mission landing; "
          f"{len(triggers)} CAMERA_TRIGGER")
