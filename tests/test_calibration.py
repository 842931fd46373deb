"""PREFLIGHT_CALIBRATION: MAVSDK `Calibration` (gyro, accelerometer) completes against the simulated
calibration, which speaks PX4's `[cal]` STATUSTEXT protocol; pymavlink sees the IN_PROGRESS ACKs
with progress, the orientation prompts, and the CAL_* parameters written; refused while armed."""

import math
import queue
import time

import pytest

from conftest import ack_str, decode_param_value, mav


def run_mavsdk_calibration(start, timeout):
    """Run one MAVSDK calibration; return (final result, progress values, instruction texts)."""
    from mavsdk.plugins.calibration import CalibrationResult

    q = queue.Queue()
    start(lambda result, data, _ud: q.put((result, data.has_progress, data.progress, data.has_status_text,
                                            data.status_text)))
    progress, texts = [], []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            result, has_p, p, has_t, t = q.get(timeout=0.5)
        except queue.Empty:
            continue
        if has_p:
            progress.append(p)
        if has_t:
            texts.append(t)
        if result != CalibrationResult.NEXT:
            return result, progress, texts
    raise AssertionError(f"calibration did not finish in {timeout} s; progress {progress[-3:]}, texts {texts[-3:]}")


def test_mavsdk_calibrate_gyro_and_accelerometer(sitl, client_factory):
    pytest.importorskip("mavsdk")
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.calibration import Calibration, CalibrationResult

    obs = client_factory(sitl.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        m.add_any_connection(sitl.api_mavsdk)
        system = m.first_autopilot(15.0)
        assert system is not None
        cal = Calibration(system)
        t0 = time.monotonic()
        result, progress, _ = run_mavsdk_calibration(cal.calibrate_gyro_async, 10.0)
        dt = time.monotonic() - t0
        print(f"gyro calibration: {dt:.2f} s, {len(progress)} progress updates, last {progress[-1:]}")
        assert result == CalibrationResult.SUCCESS, result
        assert progress and progress == sorted(progress) and progress[-1] >= 0.9, progress

        result, progress, texts = run_mavsdk_calibration(cal.calibrate_accelerometer_async, 15.0)
        print(f"accel calibration: {len(texts)} instructions, e.g. {texts[:3]}")
        assert result == CalibrationResult.SUCCESS, result
        assert any("orientation detected" in t for t in texts), texts
        assert any("side done, rotate to a different side" in t for t in texts), texts
    finally:
        m.destroy()

    # What was written, as PX4 names it (SUCCESS above means MAVSDK parsed "[cal] calibration done").
    assert decode_param_value(obs.param_read("CAL_GYRO0_ID")) == 1310988
    assert decode_param_value(obs.param_read("CAL_ACC0_ID")) == 1310988
    assert decode_param_value(obs.param_read("CAL_MAG0_ID")) == 0  # not calibrated


def test_pymavlink_level_mag_progress_refusals(sitl, client_factory):
    gcs = client_factory(sitl.gcs_pymavlink, name="qgc")
    gcs.wait_heartbeat()
    gcs.wait_position_valid()
    cmd = mav.MAV_CMD_PREFLIGHT_CALIBRATION

    # Level horizon (p5 = 2): IN_PROGRESS with rising progress, then ACCEPTED; SENS_BOARD_* written.
    t0 = time.monotonic()
    ack = gcs.command_long(cmd, 0, 0, 0, 0, 2, 0, 0)
    assert ack.result == mav.MAV_RESULT_IN_PROGRESS, ack_str(ack)
    acks = []
    while True:
        a = gcs.recv("COMMAND_ACK", 5.0, cond=lambda m: m.command == cmd and m._t > ack._t)
        acks.append(a)
        ack = a
        if a.result != mav.MAV_RESULT_IN_PROGRESS:
            break
    progress = [a.progress for a in acks if a.result == mav.MAV_RESULT_IN_PROGRESS]
    print(f"level: {len(progress)} IN_PROGRESS ACKs {progress}, final after {time.monotonic() - t0:.2f} s")
    assert acks[-1].result == mav.MAV_RESULT_ACCEPTED and acks[-1].progress == 100, ack_str(acks[-1])
    assert len(progress) >= 3 and progress == sorted(progress) and progress[-1] > 50, progress
    assert "[cal] calibration done: level" in gcs.statustexts
    gcs.param_read("SENS_BOARD_X_OFF")

    # A second calibration while one runs: TEMPORARILY_REJECTED; all-zero cancels.
    ack = gcs.command_long(cmd, 0, 1, 0, 0, 0, 0, 0)  # mag
    assert ack.result == mav.MAV_RESULT_IN_PROGRESS, ack_str(ack)
    ack = gcs.command_long(cmd, 1, 0, 0, 0, 0, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack_str(ack)
    ack = gcs.command_long(cmd, 0, 0, 0, 0, 0, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack_str(ack)
    gcs.pump(0.2)
    assert "[cal] calibration cancelled" in gcs.statustexts
    assert decode_param_value(gcs.param_read("CAL_MAG0_ID")) == 0  # cancelled: not written

    # NaN, nonsense and unsupported sensors.
    for params, want in [
        ((math.inf, 0, 0, 0, 0, 0, 0), mav.MAV_RESULT_DENIED),
        ((math.nan,) * 7, mav.MAV_RESULT_DENIED),  # nothing selected, nothing to cancel
        ((7, 0, 0, 0, 0, 0, 0), mav.MAV_RESULT_DENIED),
        ((1, 1, 0, 0, 0, 0, 0), mav.MAV_RESULT_DENIED),
        ((0, 0, 0, 1, 0, 0, 0), mav.MAV_RESULT_UNSUPPORTED),  # RC: no RC in the sim
    ]:
        ack = gcs.command_long(cmd, *params)
        assert ack.result == want, f"{params}: {ack_str(ack)}"

    # Refused while armed, nothing started.
    assert gcs.arm().result == mav.MAV_RESULT_ACCEPTED
    ack = gcs.command_long(cmd, 1, 0, 0, 0, 0, 0, 0)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack_str(ack)
    gcs.pump(0.3)
    assert "[cal] calibration started: 2 gyro" not in gcs.statustexts
