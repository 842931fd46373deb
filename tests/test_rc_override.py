"""RC_CHANNELS_OVERRIDE is RC input, as PX4 (MAVProxy `rc`, DroneKit-style overrides): POSCTL flies
from it (centred sticks hold, the pitch channel flies forward), RC_CHANNELS echoes it, COM_RC_IN_MODE
1 (joystick only) ignores it, and when it stops RC loss applies (NAV_RCL_ACT 2: Return)."""

import math

from conftest import mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED
SPEED = 2.0


def rc(api, roll=1500, pitch=1500, thr=1500, yaw=1500):
    """Stream RC_CHANNELS_OVERRIDE at 20 Hz with channels 1-4 (PWM µs), 5-8 at 1000."""
    api.start_stream(
        "rc",
        lambda: api.mav.rc_channels_override_encode(api.target_system, api.target_component,
                                                    roll, pitch, thr, yaw, 1000, 1000, 1000, 1000),
        20.0,
    )


def test_rc_override_flies_posctl_and_rc_loss_applies(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    api = client_factory(s.api_pymavlink, name="api")
    api.wait_heartbeat()
    api.arm_and_takeoff()
    # Joystick-only input: the override is not a manual source, POSCTL is refused without one.
    api.param_set("COM_RC_IN_MODE", 1, param_type=mav.MAV_PARAM_TYPE_INT32)
    rc(api)
    api.pump(0.5)
    assert api.set_mode("POSCTL").result != ACCEPTED
    # RC and joystick: POSCTL from the override alone.
    api.param_set("COM_RC_IN_MODE", 3, param_type=mav.MAV_PARAM_TYPE_INT32)
    api.pump(0.3)
    ack = api.set_mode("POSCTL")
    assert ack.result == ACCEPTED, ack
    api.wait_mode("POSCTL", 3.0)
    hb = api.heartbeat()
    assert hb.base_mode == 128 | 81, hb.base_mode  # PX4: armed | manual input | stabilize | custom
    # RC_CHANNELS echoes the override (API link: 20 Hz, Onboard).
    ch = api.recv("RC_CHANNELS", 2.0)
    assert (ch.chan1_raw, ch.chan3_raw, ch.chan5_raw, ch.chancount) == (1500, 1500, 1000, 8), ch
    p0 = api.local_position()
    api.pump(1.5)
    p1 = api.local_position()
    assert math.dist((p0.x, p0.y, p0.z), (p1.x, p1.y, p1.z)) < 0.15, "centred RC does not hold"
    # Pitch channel 1650 (30 % forward) for 1.5 s: moves forward along the heading.
    yaw = api.yaw_rad()
    rc(api, pitch=1650)
    api.pump(1.5)
    rc(api)
    api.wait_until(lambda: math.hypot(api.local_position().vx, api.local_position().vy) < 0.15, 8.0, "stopped")
    p2 = api.local_position()
    fwd = (p2.x - p1.x) * math.cos(yaw) + (p2.y - p1.y) * math.sin(yaw)
    print(f"RC pitch 1650 for 1.5 s: {fwd:.2f} m forward, dz {p2.z - p1.z:+.2f} m")
    assert fwd > 0.5, f"moved {fwd:.2f} m forward"
    assert abs(p2.z - p1.z) < 0.3
    # The override stops: RC loss after COM_RC_LOSS_T, NAV_RCL_ACT 2 = Return.
    api.stop_stream("rc")
    api.wait_mode("RTL", 5.0)
