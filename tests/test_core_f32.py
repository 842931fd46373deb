"""`octolink sitl --core f32`: the same flight software built with single-precision arithmetic (what
a Cortex-M4F flies, docs/scalar.md) flies the real-time SITL over MAVLink. pymavlink arms, takes off,
holds, lands, reads and sets parameters (exact at f32, INT32 too) and flies a mission on the f32
core; both flights are flown on both cores with the same commands, and their figures are printed
next to each other (docs/scalar.md). A bad --core value exits 2 before anything is bound."""

import math
import subprocess

import pytest

from conftest import OCTOLINK_BIN, TRUE_STATE, f32, mav
from missionlib import (
    MISSION_ACCEPTED,
    STATE_COMPLETE,
    download,
    rtl_item,
    same_item,
    upload,
    waypoint,
)

SPEED = 3.0
TAKEOFF_ALT_M = 3.3  # not a float32: the PARAM_VALUE echo must be float32(3.3) exactly
HOLD_S = 5.0
# A hold on the f64 core (docs/scalar.md) stays within millimetres of where it settled; both cores
# must stay within this of the takeoff point and altitude (the figures printed are the finding).
HOLD_TOL_M = 0.05


def _start(octolink_sitl, core: str, client_factory, params=None):
    s = octolink_sitl(speed_factor=SPEED, extra_args=["--core", core], params=params)
    assert s.ready.get("core") == core, f"ready file core {s.ready.get('core')!r}"
    c = client_factory(s.pymavlink_url, name=f"api-{core}")
    c.wait_heartbeat()
    c.wait_position_valid()
    return s, c


@pytest.mark.parametrize("core", ["f32", "f64"])
def test_takeoff_hold_land_and_params(octolink_sitl, client_factory, core):
    # The cores' hold is compared within HOLD_TOL_M, below the EKF's noise: on the true state.
    _, c = _start(octolink_sitl, core, client_factory, params=TRUE_STATE)

    # PARAM_SET / PARAM_VALUE round trip, exact at f32: FLOAT and an INT32 beyond 2^24 (which an
    # f32 store would round), echoed and read back unchanged.
    echo = c.param_set("MIS_TAKEOFF_ALT", TAKEOFF_ALT_M)
    assert echo.param_value == f32(TAKEOFF_ALT_M), f"echo {echo.param_value!r}"
    assert c.param_value("MIS_TAKEOFF_ALT") == f32(TAKEOFF_ALT_M)
    big = 2**24 + 1  # 16777217: the nearest float32 is 16777216
    echo = c.param_set("CAL_ACC0_ID", big, param_type=mav.MAV_PARAM_TYPE_INT32)
    assert echo.param_type == mav.MAV_PARAM_TYPE_INT32
    assert c.param_value("CAL_ACC0_ID") == big, "INT32 parameter not exact"
    # A value out of range is refused: the echo carries the old value.
    echo = c.param_set("MIS_TAKEOFF_ALT", -50.0)
    assert echo.param_value == f32(TAKEOFF_ALT_M), f"out-of-range echo {echo.param_value!r}"

    # Arm, take off to MIS_TAKEOFF_ALT, hold.
    c.arm_and_takeoff(expect_alt=f32(TAKEOFF_ALT_M), tol=0.15)
    lp0 = c.fresh("LOCAL_POSITION_NED", 2.0)
    worst_xy = worst_z = 0.0
    samples = []

    def track(m):
        if m.get_type() == "LOCAL_POSITION_NED":
            samples.append((m.x, m.y, m.z))

    c.hooks.append(track)
    c.pump(HOLD_S)
    c.hooks.remove(track)
    assert len(samples) > 10 * HOLD_S, f"{len(samples)} LOCAL_POSITION_NED in {HOLD_S} s"
    for x, y, z in samples:
        worst_xy = max(worst_xy, math.hypot(x - lp0.x, y - lp0.y))
        worst_z = max(worst_z, abs(-z - f32(TAKEOFF_ALT_M)))
    print(f"core {core}: hold {HOLD_S} s at {TAKEOFF_ALT_M} m: max horizontal drift {worst_xy * 1000:.2f} mm, "
          f"max altitude error {worst_z * 1000:.2f} mm ({len(samples)} samples)")
    assert worst_xy < HOLD_TOL_M, f"drifted {worst_xy:.3f} m in Hold"
    assert worst_z < 0.15, f"altitude error {worst_z:.3f} m in Hold"
    assert c.custom_mode() is not None and c.mode_name() == "LOITER", c.mode_name()

    # Land and auto-disarm.
    ack = c.land()
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    c.wait_armed(False, timeout=40.0)
    assert c.landed_state() == mav.MAV_LANDED_STATE_ON_GROUND
    lp = c.fresh("LOCAL_POSITION_NED", 2.0)
    assert math.hypot(lp.x - lp0.x, lp.y - lp0.y) < 0.5, "landed away from the hold point"


@pytest.mark.parametrize("core", ["f32", "f64"])
def test_mission(octolink_sitl, client_factory, core):
    _, c = _start(octolink_sitl, core, client_factory)
    wps = [(8.0, 0.0, 5.0), (8.0, 6.0, 6.0)]
    items = [waypoint(n, e, a, hold_s=0.5) for n, e, a in wps] + [rtl_item()]
    res = upload(c, items)
    assert res.ack.type == MISSION_ACCEPTED, res.ack.to_dict()
    _, got = download(c)
    assert len(got) == 3 and all(same_item(g, w) for g, w in zip(got, items)), "download differs"

    reached = []

    def hook(m):
        if m.get_type() == "MISSION_ITEM_REACHED":
            lp = c.last.get("LOCAL_POSITION_NED")
            reached.append((m.seq, (lp.x, lp.y, lp.z) if lp else None))

    c.hooks.append(hook)
    assert c.arm().result == mav.MAV_RESULT_ACCEPTED
    ack = c.command_long(mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    c.wait_mode("MISSION", timeout=3.0)
    c.wait_until(lambda: len(reached) >= 2, timeout=60.0, what="2 MISSION_ITEM_REACHED")
    c.wait_mode("RTL", timeout=5.0)
    c.wait_armed(False, timeout=60.0)
    assert [k for k, _ in reached[:2]] == [0, 1], reached
    for (k, pos), (n, e, _) in zip(reached, wps):
        d = math.hypot(pos[0] - n, pos[1] - e)
        assert d <= 2.0, f"waypoint {k} reached {d:.2f} m away (NAV_ACC_RAD 2 m)"
    lp = c.fresh("LOCAL_POSITION_NED", 2.0)
    print(f"core {core} mission: reached at {[round(math.hypot(p[0] - n, p[1] - e), 2) for (_, p), (n, e, _) in zip(reached, wps)]} m, "
          f"landed {math.hypot(lp.x, lp.y):.3f} m from home")
    assert math.hypot(lp.x, lp.y) < 1.0, f"landed {math.hypot(lp.x, lp.y):.2f} m from home"
    mc = c.fresh("MISSION_CURRENT", 3.0)
    assert (mc.seq, mc.total, mc.mission_state) == (2, 3, STATE_COMPLETE), mc.to_dict()


def test_bad_core_value_exits_2(tmp_path):
    r = subprocess.run(
        [OCTOLINK_BIN, "sitl", "--core", "f16", "--gcs-port", "0", "--api-port", "0",
         "--data-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=30,
    )
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "--core" in r.stderr and "f64, f32" in r.stderr and "f16" in r.stderr, r.stderr
    assert not any(tmp_path.iterdir()), "nothing is written for a refused option"
