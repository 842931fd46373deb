"""Failure injection and the SITL parameters over real UDP with pymavlink, on a quad-x:

- the SITL's own parameters (SIM_*, SYS_FAILURE_EN) are in the one parameter list, after the
  firmware's, with stable indices; SIM_PAYLOAD_KG -5, OCT_EST_ORDER 0 and 9 are refused with the
  value unchanged;
- MAV_CMD_INJECT_FAILURE is DENIED while SYS_FAILURE_EN = 0; DO_FLIGHTTERMINATION is DENIED while
  disarmed;
- in flight: OCT_CTRL is refused with a STATUSTEXT saying why; INJECT_FAILURE with an unknown
  unit, an instance out of range or NaN is DENIED and the hover goes on unchanged;
- quad-x, rotor 1 OFF at 10 m (CBRK_FLIGHTTERM 0: the failure detector may terminate): the
  failure detector reports the motor within FD_ACT_MOT_TOUT plus the spin-down; what follows
  (attitude failure and termination, or a fall that stays under FD_FAIL_R/P for less than their
  trigger time, then ground contact) is printed with its delays in simulated ms (ATTITUDE
  time_boot_ms, +-20 ms) for docs/flight-stack.md, with whether it is still armed 6 s later; it
  must be down on the ground by then (a quad minus one rotor cannot hover).
"""

import math

from conftest import TRUE_STATE, int32_to_param_float, mav

SPEED = 3.0
INJECT = 420  # MAV_CMD_INJECT_FAILURE
TERMINATE = 185  # MAV_CMD_DO_FLIGHTTERMINATION
MOTOR, OFF = 101, 1
INT32 = mav.MAV_PARAM_TYPE_INT32


def refused(c, name, value, ptype=9):
    """PARAM_SET name = value is refused: the echo carries the old value and a STATUSTEXT names it."""
    before = c.param_value(name)
    n0 = len(c.statustexts)
    echo = c.param_set(name, value, ptype)
    c.pump(0.2)
    assert c.param_value(name) == before, f"{name} changed to {c.param_value(name)}"
    texts = c.statustexts[n0:]
    assert any(name in t for t in texts), f"no STATUSTEXT for {name}: {texts}"
    return echo, texts


def test_failure_injection_refusals_and_the_quad_rotor_failure(sitl_factory, client_factory):
    # On the true state: the crash's "on the ground" check reads LOCAL_POSITION_NED to 0.3 m.
    s = sitl_factory(speed_factor=SPEED, params=TRUE_STATE)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()

    # One list: SIM_* after the firmware's table, read back by index.
    first = c.param_read("MIS_TAKEOFF_ALT")
    count = first.param_count
    names = {}
    for n in ("SIM_WIND_N", "SIM_PAYLOAD_KG", "SIM_EXT_TZ", "SYS_FAILURE_EN", "SIM_MAG_OFFSET_Z"):
        v = c.param_read(n)
        assert v.param_count == count and v.param_index < count, (n, v.param_index, count)
        names[n] = v.param_index
        assert c.param_read_index(v.param_index).param_id == n
    # 18 SITL parameters: the 12 of the world and SYS_FAILURE_EN, then the 6 of the sensor models.
    assert names["SIM_WIND_N"] == count - 18 and names["SYS_FAILURE_EN"] == count - 7, names
    assert names["SIM_MAG_OFFSET_Z"] == count - 1, names
    assert c.param_value("SYS_FAILURE_EN") == 0 and c.param_value("SIM_PAYLOAD_KG") == 0.0

    # Bad values refused, nothing changed.
    refused(c, "SIM_PAYLOAD_KG", -5.0)
    refused(c, "OCT_EST_ORDER", 0, INT32)
    refused(c, "OCT_EST_ORDER", 9, INT32)

    # Failure injection disabled by default (PX4): DENIED with a reason.
    n0 = len(c.statustexts)
    ack = c.command_long(INJECT, MOTOR, OFF, 1)
    assert ack.result == mav.MAV_RESULT_DENIED, ack
    c.pump(0.2)
    assert any("SYS_FAILURE_EN" in t for t in c.statustexts[n0:]), c.statustexts[n0:]
    # Termination while disarmed: DENIED.
    assert c.command_long(TERMINATE, 1).result == mav.MAV_RESULT_DENIED

    c.param_set("SYS_FAILURE_EN", 1, INT32)
    assert c.param_value("SYS_FAILURE_EN") == 1
    c.param_set("CBRK_FLIGHTTERM", 0, INT32)  # let the failure detector terminate (PX4: 121212 off)
    c.param_set("MIS_TAKEOFF_ALT", 10.0)
    c.arm_and_takeoff(expect_alt=10.0, tol=0.3, timeout=40.0)

    # OCT_CTRL only on the ground.
    _, texts = refused(c, "OCT_CTRL", 1, INT32)
    assert any("in flight" in t for t in texts), texts

    # Bad injections: DENIED, and the hover goes on as before (no failure, same place).
    lp0 = c.local_position()
    n0 = len(c.statustexts)
    for p in ((50, OFF, 1), (MOTOR, OFF, 5), (MOTOR, OFF, math.nan), (math.nan, OFF, 1), (MOTOR, math.nan, 1),
              (MOTOR, 9, 1), (4, OFF, 2)):  # (4, OFF, 2): a second GPS (issue 18: GPS OFF works)
        ack = c.command_long(INJECT, *p)
        assert ack.result == mav.MAV_RESULT_DENIED, (p, ack)
    c.pump(2.0 / SPEED)
    lp1 = c.local_position()
    assert math.dist((lp0.x, lp0.y, lp0.z), (lp1.x, lp1.y, lp1.z)) < 0.05, (lp0, lp1)
    assert not any("failure detected" in t.lower() for t in c.statustexts[n0:]), c.statustexts[n0:]
    assert c.armed()

    # Rotor 1 OFF: what the failure detector does, and when (simulated ms).
    events = []

    def hook(m):
        if m.get_type() == "STATUSTEXT":
            att = c.last.get("ATTITUDE")
            events.append((m.text, att.time_boot_ms if att else None))

    c.hooks.append(hook)
    ack = c.command_long(INJECT, MOTOR, OFF, 1)
    t_fail = c.last["ATTITUDE"].time_boot_ms
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    max_tilt = [0.0]
    c.hooks.append(lambda m: m.get_type() == "ATTITUDE" and max_tilt.__setitem__(
        0, max(max_tilt[0], math.degrees(max(abs(m.roll), abs(m.pitch))))))
    c.pump(6.0 / SPEED)
    delay = {}
    for text, t in events:
        for key in ("Motor failure detected: motor 1", "attitude", "termination", "Disarmed", "Landing"):
            if key in text and key not in delay:
                delay[key] = t - t_fail
    lp = c.local_position()
    print(f"quad-x rotor 1 OFF at 10 m: STATUSTEXTs {[(txt, t - t_fail) for txt, t in events]}; "
          f"first of each (ms after the failure, +-20 ms) {delay}; max tilt {max_tilt[0]:.0f} deg; "
          f"6 s later z = {lp.z:.2f} m, armed {c.armed()}")
    assert "Motor failure detected: motor 1" in delay, events
    assert delay["Motor failure detected: motor 1"] <= 300, delay
    assert abs(lp.z) < 0.3, f"not on the ground 6 s after losing a rotor: z = {lp.z}"
    if c.armed():
        c.disarm(force=True)


def test_battery_and_mavlink_signal_failures_fire_the_failsafes(sitl_factory, client_factory):
    """SYSTEM_BATTERY OFF: the battery reads empty (BATTERY_STATUS, SYS_STATUS) and the battery
    failsafe acts (COM_LOW_BAT_ACT 2: Land); SYSTEM_MAVLINK_SIGNAL OFF: inbound is dropped, the
    data-link-loss failsafe fires after COM_DL_LOSS_T (NAV_DLL_ACT 2: Return); OK restores both.
    Then DO_FLIGHTTERMINATION in the air: ACCEPTED, motors off, the vehicle falls, arming refused."""
    s = sitl_factory(speed_factor=SPEED)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    for name, v in (("SYS_FAILURE_EN", 1), ("COM_DL_LOSS_T", 5), ("NAV_DLL_ACT", 2)):
        c.param_set(name, v, INT32)
    c.arm_and_takeoff(expect_alt=2.5, tol=0.3)
    assert c.recv("BATTERY_STATUS", 3.0).battery_remaining > 90

    # MAVLink signal lost: nothing the client sends arrives (heartbeats included).
    ack = c.command_long(INJECT, 105, OFF, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    # Dropped: no echo, and the action stays Return.
    c.mav.param_set_send(c.target_system, c.target_component, b"NAV_DLL_ACT", int32_to_param_float(3), INT32)
    c.wait_mode("RTL", timeout=(5.0 + 2.0) / SPEED + 3.0)
    assert any("ground station lost" in t for t in c.statustexts), c.statustexts
    ack = c.command_long(INJECT, 105, 0, 0)  # the one message that gets through
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    assert c.param_value("NAV_DLL_ACT") == 2, "the PARAM_SET sent while the signal was off was dropped"

    # Battery off: reads empty, the battery failsafe lands.
    c.param_set("COM_LOW_BAT_ACT", 2, INT32)
    ack = c.command_long(INJECT, 100, OFF, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    b = c.fresh("BATTERY_STATUS", 3.0)
    assert b.battery_remaining == 0, b
    assert c.fresh("SYS_STATUS", 2.0).battery_remaining == 0
    c.wait_mode("LAND", timeout=3.0)
    ack = c.command_long(INJECT, 100, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert c.fresh("BATTERY_STATUS", 3.0).battery_remaining > 90

    # Still descending in Land: DO_FLIGHTTERMINATION cuts the motors, the plant falls.
    alt = c.relative_alt_m()
    assert alt > 0.8, alt
    ack = c.command_long(TERMINATE, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    c.wait_armed(False, timeout=2.0)
    c.wait_until(lambda: c.relative_alt_m() < 0.05, timeout=3.0, what="on the ground after termination")
    assert c.arm().result != mav.MAV_RESULT_ACCEPTED, "arming refused until a restart"
