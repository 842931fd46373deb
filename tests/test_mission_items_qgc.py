"""A QGroundControl-style plan flown by MAVSDK 4 unchanged (MissionRaw.import_qgroundcontrol_
mission_from_string + upload_mission), observed by pymavlink on the GCS link: takeoff, an ROI
location, a waypoint flown facing the ROI, payload items (photo, gimbal, video), an unlimited
loiter held until MissionRaw.set_current_mission_item moves it on, ROI none, CONDITION_DELAY 2 s,
and a landing pattern (DO_LAND_START, approach waypoint, NAV_LAND) that lands at the plan's
landing point and disarms."""

import json
import math
import time

import pytest

from conftest import HOME, mav
from missionlib import MavsdkDrone as Drone
from missionlib import geodetic_to_ned, ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.mission_raw import MissionRaw  # noqa: E402

SPEED = 5.0
ROI_NE = (30.0, -10.0)
LOITER_NE = (10.0, 10.0)
LAND_NE = (0.0, 8.0)
LOITER_SEQ = 7  # index of NAV_LOITER_UNLIM in the uploaded mission (see plan())


def simple(command, frame, params, n_e=None, alt=0.0):
    lat, lon = ned_to_geodetic(*n_e) if n_e else (0.0, 0.0)
    return {"type": "SimpleItem", "autoContinue": True, "command": command, "frame": frame,
            "params": [None if (isinstance(p, float) and math.isnan(p)) else p for p in params] + [lat, lon, alt],
            "doJumpId": 0, "AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": 1}


def plan() -> str:
    rel, msn, nan = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, mav.MAV_FRAME_MISSION, math.nan
    items = [
        simple(mav.MAV_CMD_NAV_TAKEOFF, rel, [0, 0, 0, nan], (0.0, 0.0), 6.0),  # 0
        simple(mav.MAV_CMD_DO_SET_ROI_LOCATION, rel, [0, 0, 0, 0], ROI_NE, 0.0),  # 1
        simple(mav.MAV_CMD_NAV_WAYPOINT, rel, [1.0, 0, 0, nan], (10.0, 0.0), 8.0),  # 2 (hold 1 s)
        simple(mav.MAV_CMD_IMAGE_START_CAPTURE, msn, [0, 0, 1, 0]),  # 3: one photo
        simple(mav.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, msn, [-45, 0, nan, nan], None, 0.0),  # 4
        simple(mav.MAV_CMD_DO_MOUNT_CONTROL, msn, [-90, 0, 0, 0], None, 2.0),  # 5
        simple(mav.MAV_CMD_VIDEO_START_CAPTURE, msn, [0, 0, 0, 0]),  # 6
        simple(mav.MAV_CMD_NAV_LOITER_UNLIM, rel, [0, 0, 0, nan], LOITER_NE, 8.0),  # 7
        simple(mav.MAV_CMD_VIDEO_STOP_CAPTURE, msn, [0, 0, 0, 0]),  # 8
        simple(mav.MAV_CMD_DO_SET_ROI_NONE, msn, [0, 0, 0, 0]),  # 9
        simple(mav.MAV_CMD_CONDITION_DELAY, msn, [2.0, 0, 0, 0]),  # 10
        simple(mav.MAV_CMD_DO_LAND_START, msn, [0, 0, 0, 0]),  # 11
        simple(mav.MAV_CMD_NAV_WAYPOINT, rel, [0, 0, 0, nan], LAND_NE, 5.0),  # 12: approach
        simple(mav.MAV_CMD_NAV_LAND, rel, [0, 0, 0, nan], LAND_NE, 0.0),  # 13
    ]
    for k, it in enumerate(items):
        it["doJumpId"] = k + 1
    return json.dumps({
        "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "mission": {"version": 2, "firmwareType": 12, "vehicleType": 2, "cruiseSpeed": 15, "hoverSpeed": 5,
                    "plannedHomePosition": list(HOME), "items": items},
    })


def test_qgc_plan_with_roi_loiter_delay_and_landing_pattern(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    drone = Drone(s.api_mavsdk)
    reached, triggers = {}, []

    def hook(m):
        t = m.get_type()
        if t == "MISSION_ITEM_REACHED" and m.seq not in reached:
            att, lp = obs.last.get("ATTITUDE"), obs.last.get("LOCAL_POSITION_NED")
            reached[m.seq] = (att.time_boot_ms * 1e-3 if att else None, (lp.x, lp.y) if lp else None,
                              att.yaw if att else None)
        elif t == "CAMERA_TRIGGER":
            triggers.append(m.seq)

    obs.hooks.append(hook)
    try:
        raw = MissionRaw(drone.system)
        wait_for(drone.telemetry.health_all_ok, 20.0, "health_all_ok")
        imported = raw.import_qgroundcontrol_mission_from_string(plan())
        items = imported.mission_items
        assert len(items) == 14, [i.command for i in items]
        raw.upload_mission(items)
        down = raw.download_mission()
        assert [(i.command, i.frame) for i in down] == [(i.command, i.frame) for i in items]

        drone.action.arm()
        raw.start_mission()
        # At the unlimited loiter: it stays there (15 s simulated) until moved on.
        obs.wait_until(lambda: obs.last.get("MISSION_CURRENT") and obs.last["MISSION_CURRENT"].seq == LOITER_SEQ,
                       60.0, "loiter item current")
        obs.wait_until(lambda: math.hypot(obs.last["LOCAL_POSITION_NED"].x - LOITER_NE[0],
                                          obs.last["LOCAL_POSITION_NED"].y - LOITER_NE[1]) < 0.5,
                       30.0, "at the loiter point")
        obs.pump(15.0 / SPEED)
        lp = obs.local_position()
        assert obs.last["MISSION_CURRENT"].seq == LOITER_SEQ and LOITER_SEQ not in reached
        d_loiter = math.hypot(lp.x - LOITER_NE[0], lp.y - LOITER_NE[1])
        assert d_loiter < 0.5, f"drifted {d_loiter:.2f} m from the loiter point"
        raw.set_current_mission_item(LOITER_SEQ + 1)
        deadline = time.monotonic() + 60.0
        while drone.telemetry.armed():
            obs.pump(0.1)
            assert time.monotonic() < deadline, f"not landed; reached {sorted(reached)}"
        obs.pump(0.5)
        lp = obs.local_position()
    finally:
        obs.hooks.remove(hook)
        drone.close()

    # Every item but the unlimited loiter reported reached.
    assert sorted(reached) == [k for k in range(14) if k != LOITER_SEQ], sorted(reached)
    # The waypoint was flown facing the ROI.
    _, (x, y), yaw = reached[2]
    want = math.atan2(ROI_NE[1] - y, ROI_NE[0] - x)
    assert abs(math.remainder(yaw - want, 2 * math.pi)) < 0.15, (math.degrees(yaw), math.degrees(want))
    # CONDITION_DELAY: 2 s (simulated) after ROI none.
    delay = reached[10][0] - reached[9][0]
    assert 2.0 - 0.1 <= delay <= 2.0 + 0.2, f"delay {delay:.2f} s"
    # One photo: one CAMERA_TRIGGER.
    assert triggers == [0], triggers
    d_land = math.hypot(lp.x - LAND_NE[0], lp.y - LAND_NE[1])
    assert d_land < 1.0, f"landed {d_land:.2f} m from the plan's landing point"
    print(f"QGC plan: loiter held within {d_loiter:.2f} m, delay {delay:.2f} s, landed {d_land:.2f} m "
          f"from the landing point")
