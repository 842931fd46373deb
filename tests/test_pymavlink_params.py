"""The MAVLink parameter protocol with pymavlink: the full list, reads, sets (echoed, range-checked,
used live), INT32 values bytewise in the float field as PX4 does."""

import math
import socket
import time

from conftest import f32, mav, param_float_to_int32

REAL32 = mav.MAV_PARAM_TYPE_REAL32  # 9
INT32 = mav.MAV_PARAM_TYPE_INT32  # 6

# Parameters the issue and the clients rely on, with their wire type.
REQUIRED = {
    "MIS_TAKEOFF_ALT": REAL32,
    "MPC_XY_CRUISE": REAL32,
    "MPC_Z_VEL_MAX_UP": REAL32,
    "MPC_Z_VEL_MAX_DN": REAL32,
    "COM_OF_LOSS_T": REAL32,
    "COM_DISARM_LAND": REAL32,
    "RTL_RETURN_ALT": REAL32,
    "NAV_ACC_RAD": REAL32,
    "MAV_SYS_ID": INT32,
    "MAV_TYPE": INT32,
    "NAV_DLL_ACT": INT32,
    "OCT_KP_XY": REAL32,
}


def fetch_all(api, timeout=15.0):
    """PARAM_REQUEST_LIST, then the PARAM_VALUEs; re-request missing indices by index (as QGC does).
    Returns (by_index, counts seen, number re-requested)."""
    by_index = {}
    counts = set()

    def on_msg(m):
        if m.get_type() == "PARAM_VALUE" and m.param_id != "_HASH_CHECK":  # the list's hash, index -1
            counts.add(m.param_count)
            if m.param_index in by_index:
                prev = by_index[m.param_index]
                assert prev.param_id == m.param_id, (
                    f"index {m.param_index} named {prev.param_id!r} and {m.param_id!r}"
                )
            by_index[m.param_index] = m

    api.hooks.append(on_msg)
    try:
        api.mav.param_request_list_send(api.target_system, api.target_component)
        first = api.recv("PARAM_VALUE", 5.0, what="first PARAM_VALUE after PARAM_REQUEST_LIST")
        count = first.param_count
        deadline = time.monotonic() + timeout
        last_new = time.monotonic()
        n_seen = len(by_index)
        while len(by_index) < count and time.monotonic() < deadline:
            api.pump(0.1)
            if len(by_index) != n_seen:
                n_seen, last_new = len(by_index), time.monotonic()
            elif time.monotonic() - last_new > 1.0:
                break
        missing = [i for i in range(count) if i not in by_index]
        rerequested = len(missing)
        for i in missing:
            api.param_read_index(i)
        return by_index, counts, rerequested, count
    finally:
        api.hooks.remove(on_msg)


def test_param_list_complete_and_consistent(sitl, api):
    by_index, counts, rerequested, count = fetch_all(api)
    assert counts == {count}, f"param_count not consistent: {counts}"
    assert count >= len(REQUIRED), count
    missing = [i for i in range(count) if i not in by_index]
    assert not missing, f"indices never answered: {missing}"
    assert set(by_index) == set(range(count)), f"indices outside 0..{count - 1}: {set(by_index) - set(range(count))}"
    assert rerequested == 0, f"{rerequested} of {count} PARAM_VALUEs lost from the list on localhost"

    names = [by_index[i].param_id for i in range(count)]
    assert len(set(names)) == count, "duplicate names in the list"
    for n in names:
        assert 1 <= len(n) <= 16 and n == n.strip() and n.isascii(), repr(n)
    by_name = {m.param_id: m for m in by_index.values()}
    for name, ptype in REQUIRED.items():
        assert name in by_name, f"{name} missing from the list"
        assert by_name[name].param_type == ptype, f"{name} type {by_name[name].param_type}, want {ptype}"
    for m in by_index.values():
        assert m.param_type in (REAL32, INT32), f"{m.param_id} type {m.param_type}"
        if m.param_type == REAL32:
            assert math.isfinite(m.param_value), f"{m.param_id} = {m.param_value}"

    # Defaults the clients expect (PX4's), INT32 decoded bytewise.
    assert abs(by_name["MIS_TAKEOFF_ALT"].param_value - 2.5) < 1e-6
    assert param_float_to_int32(by_name["MAV_SYS_ID"].param_value) == 1
    assert param_float_to_int32(by_name["MAV_TYPE"].param_value) == 2

    # A read by name and by index give the same entry.
    m = api.param_read("MPC_XY_CRUISE")
    assert m.param_count == count and by_index[m.param_index].param_id == "MPC_XY_CRUISE"
    m2 = api.param_read_index(m.param_index)
    assert m2.param_id == "MPC_XY_CRUISE" and m2.param_value == m.param_value


def test_int32_params_are_bytewise(sitl, api):
    m = api.param_read("MAV_SYS_ID")
    assert m.param_type == INT32
    assert param_float_to_int32(m.param_value) == 1, (
        f"MAV_SYS_ID param_value {m.param_value!r} is not int32 1 bytewise "
        f"(as float: 1.0 would be a PX4-incompatible cast encoding)"
    )
    m = api.param_read("MAV_TYPE")
    assert param_float_to_int32(m.param_value) == 2

    # Set an INT32 bytewise; echoed bytewise with its type.
    m = api.param_set("NAV_DLL_ACT", 2, INT32)
    assert m.param_type == INT32 and param_float_to_int32(m.param_value) == 2, m
    assert param_float_to_int32(api.param_read("NAV_DLL_ACT").param_value) == 2
    m = api.param_set("NAV_DLL_ACT", 0, INT32)
    assert param_float_to_int32(m.param_value) == 0

    m = api.param_set("COM_DL_LOSS_T", 30, INT32)
    assert param_float_to_int32(m.param_value) == 30, m

    # Out of range INT32 (MAV_SYS_ID 1..255): refused, echoed unchanged.
    m = api.param_set("MAV_SYS_ID", 0, INT32)
    assert param_float_to_int32(m.param_value) == 1 and m.param_type == INT32, m
    m = api.param_set("MAV_SYS_ID", 256, INT32)
    assert param_float_to_int32(m.param_value) == 1, m
    # A REAL32-typed PARAM_SET of an INT32 parameter (type mismatch) is refused, echoed unchanged.
    m = api.param_set("MAV_SYS_ID", 7.0, REAL32)
    assert param_float_to_int32(m.param_value) == 1 and m.param_type == INT32, m


def test_param_set_gain_echoed_and_read_back(sitl, api):
    m = api.param_read("OCT_KP_XY")
    default = m.param_value
    index = m.param_index
    assert m.param_type == REAL32 and default > 0

    new = f32(default * 0.5)
    echo = api.param_set("OCT_KP_XY", new)
    assert echo.param_id == "OCT_KP_XY" and echo.param_type == REAL32
    assert echo.param_value == new, f"echo {echo.param_value} != set {new}"
    assert echo.param_index == index, f"echo index {echo.param_index}, list index {index}"
    assert api.param_read("OCT_KP_XY").param_value == new
    assert api.param_read_index(index).param_value == new

    # Out of range (OCT_KP_XY 0.01..1000): refused, echoed unchanged.
    for bad in (5000.0, 0.0, -1.0, math.inf, math.nan):
        echo = api.param_set("OCT_KP_XY", bad)
        assert echo.param_value == new, f"PARAM_SET OCT_KP_XY={bad}: echoed {echo.param_value}, want unchanged {new}"
    assert api.param_read("OCT_KP_XY").param_value == new

    # PX4 names too: MIS_TAKEOFF_ALT above its maximum is refused.
    echo = api.param_set("MIS_TAKEOFF_ALT", 1000.0)
    assert abs(echo.param_value - 2.5) < 1e-6, echo
    echo = api.param_set("MIS_TAKEOFF_ALT", 3.5)
    assert echo.param_value == 3.5

    # Setting the same value again echoes it (a client retry).
    echo = api.param_set("MIS_TAKEOFF_ALT", 3.5)
    assert echo.param_value == 3.5


def test_param_set_used_live_in_flight(sitl, api):
    """A new MIS_TAKEOFF_ALT sets the takeoff altitude; attitude gains changed in the air change
    the response to the same attitude step (SET_ATTITUDE_TARGET in OFFBOARD)."""
    echo = api.param_set("MIS_TAKEOFF_ALT", 4.0)
    assert echo.param_value == 4.0
    api.arm_and_takeoff(expect_alt=4.0, tol=0.2)
    rel = api.relative_alt_m()
    assert abs(rel - 4.0) <= 0.2, f"took off to {rel:.2f} m after MIS_TAKEOFF_ALT=4"

    lp = api.local_position()
    yaw = api.yaw_rad()
    hold = (lp.x, lp.y, lp.z, yaw)
    api.stream_position(*hold)
    api.pump(0.5)
    ack = api.set_mode("OFFBOARD")
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    api.wait_mode("OFFBOARD")
    api.pump(1.0)

    hover = hover_thrust_estimate(sitl)

    def roll_step(label):
        """Roll +10 deg for 0.4 s at hover thrust, then back to position hold; roll after 0.25 s."""
        q = quat_from_euler(math.radians(10.0), 0.0, yaw)
        msg = lambda: api.mav.set_attitude_target_encode(  # noqa: E731
            api.ms(), api.target_system, api.target_component, 0b00000111, q, 0.0, 0.0, 0.0, hover
        )
        api.start_stream("setpoint", msg, 50.0)
        t0 = time.monotonic()
        rolls = []
        while time.monotonic() - t0 < 0.4:
            m = api.recv("ATTITUDE", 1.0)
            rolls.append((m._t - t0, m.roll))
        api.stream_position(*hold)
        api.wait_reach(hold[0], hold[1], hold[2], tol=0.3, timeout=15.0, what=f"hold after {label} step")
        api.pump(2.0)
        at = [r for t, r in rolls if 0.23 <= t <= 0.27]
        assert at, f"no ATTITUDE around 0.25 s after the {label} step: {rolls}"
        return sum(at) / len(at), max(r for _, r in rolls)

    r_default, _ = roll_step("default-gain")
    kr = api.param_read("OCT_KR_XY").param_value
    kw = api.param_read("OCT_KW_XY").param_value
    assert api.param_set("OCT_KR_XY", f32(kr * 0.1)).param_value == f32(kr * 0.1)
    assert api.param_set("OCT_KW_XY", f32(kw * 0.3)).param_value == f32(kw * 0.3)
    r_soft, _ = roll_step("soft-gain")
    api.param_set("OCT_KR_XY", kr)
    api.param_set("OCT_KW_XY", kw)
    print(f"roll 0.25 s after a 10 deg step: default gains {math.degrees(r_default):.2f} deg, "
          f"soft gains {math.degrees(r_soft):.2f} deg")

    assert r_default > math.radians(4.0), f"default gains: roll {math.degrees(r_default):.2f} deg at 0.25 s"
    assert r_soft < 0.6 * r_default, (
        f"OCT_KR_XY x0.1 / OCT_KW_XY x0.3 in flight did not slow the attitude response: roll at 0.25 s "
        f"{math.degrees(r_soft):.2f} deg vs {math.degrees(r_default):.2f} deg with the default gains"
    )


def test_param_protocol_over_mavlink1(sitl, api):
    """pymavlink sends MAVLink 1 until it has seen MAVLink 2: a v1 PARAM_REQUEST_READ from a new
    peer is answered."""
    from pymavlink.dialects.v10 import common as v1
    from pymavlink.dialects.v20 import common as v2

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(0.2)
    try:
        enc = v1.MAVLink(None, srcSystem=255, srcComponent=0)
        frame = enc.param_request_read_encode(1, 0, b"MIS_TAKEOFF_ALT", -1).pack(enc)
        assert frame[0] == 0xFE
        dec = v2.MAVLink(None)
        dec.robust_parsing = True
        deadline = time.monotonic() + 5.0
        next_send = 0.0
        while time.monotonic() < deadline:
            if time.monotonic() >= next_send:
                sock.sendto(frame, ("127.0.0.1", sitl.api_port))
                next_send = time.monotonic() + 1.0
            try:
                data = sock.recv(65535)
            except socket.timeout:
                continue
            for m in dec.parse_buffer(data) or []:
                if m.get_type() == "PARAM_VALUE" and m.param_id == "MIS_TAKEOFF_ALT":
                    assert abs(m.param_value - 2.5) < 1e-6
                    return
        raise AssertionError("no PARAM_VALUE answer to a MAVLink 1 PARAM_REQUEST_READ")
    finally:
        sock.close()


def test_unknown_param_does_not_break_the_link(sitl, api):
    """PX4 ignores PARAM_SET / READ of unknown names; whatever the answer, the link keeps working."""
    api.mav.param_set_send(api.target_system, api.target_component, b"NO_SUCH_PARAM", 1.0, REAL32)
    api.mav.param_request_read_send(api.target_system, api.target_component, b"NO_SUCH_PARAM", -1)
    api.mav.param_request_read_send(api.target_system, api.target_component, b"", 30000)
    seen = []
    api.hooks.append(lambda m: m.get_type() == "PARAM_VALUE" and seen.append(m))
    api.pump(1.0)
    assert not any(m.param_id == "NO_SUCH_PARAM" for m in seen), "an unknown parameter was created or echoed"
    assert api.param_read("MAV_TYPE").param_id == "MAV_TYPE"


# ------------------------------------------------------------------------------------------------


def quat_from_euler(roll, pitch, yaw):
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def hover_thrust_estimate(sitl) -> float:
    """Normalized hover thrust of the default 1.5 kg quad-x: weight / max thrust from
    `octolink airframe quad-x`."""
    import json
    import subprocess

    from conftest import OCTOLINK_BIN

    out = subprocess.run([OCTOLINK_BIN, "airframe", "quad-x"], capture_output=True, text=True, timeout=10)
    max_thrust = json.loads(out.stdout)["max_thrust_n"]
    return min(0.9, 1.5 * 9.81 / max_thrust)
