//! Failure injection and flight termination through the bridge: PX4's answers, and refusals that
//! change nothing.

use super::{acks, texts, Rig, ACCEPTED, DENIED};
use crate::mavlink::bridge::failure::{InjectedFailures, DISABLED_TEXT, SENSOR_TEXT};
use crate::mavlink::bridge::sim_params::SimParamId;
use crate::mavlink::px4::{failure_type as ty, failure_unit as unit};
use crate::mavlink::wire::InMsg;
use crate::physics::plant::RotorFault;
use ::mavlink::dialects::common::{
    MavAutopilot, MavCmd, MavMessage, MavResult, MavType, HEARTBEAT_DATA, MANUAL_CONTROL_DATA,
    RC_CHANNELS_OVERRIDE_DATA,
};

const INJECT: MavCmd = MavCmd::MAV_CMD_INJECT_FAILURE;
const UNSUPPORTED: u8 = MavResult::MAV_RESULT_UNSUPPORTED as u8;

fn inject(r: &mut Rig, u: f32, t: f32, instance: f32) -> u8 {
    let out = r.command(INJECT, [u, t, instance, 0.0, 0.0, 0.0, 0.0], 0);
    let a = acks(&out);
    assert_eq!(a.len(), 1, "{a:?}");
    assert_eq!(a[0].0, 420);
    a[0].1
}

fn enabled() -> Rig {
    let mut r = Rig::new();
    r.bridge
        .sim_params
        .set_id(SimParamId::FailureEn, 1.0)
        .unwrap();
    r
}

#[test]
fn denied_while_sys_failure_en_is_0_with_a_reason() {
    let mut r = Rig::new();
    let out = r.command(INJECT, [101.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(420, DENIED)]);
    assert!(texts(&out).iter().any(|(_, t)| t == DISABLED_TEXT));
    assert_eq!(r.bridge.failures, InjectedFailures::default());
}

#[test]
fn motor_off_stuck_slow_ok_by_instance() {
    let mut r = enabled();
    let m = f32::from(unit::SYSTEM_MOTOR);
    assert_eq!(inject(&mut r, m, f32::from(ty::OFF), 3.0), ACCEPTED);
    assert_eq!(r.bridge.failures.motors[2], RotorFault::Off);
    assert!(r.bridge.failures.motors[..2]
        .iter()
        .chain(&r.bridge.failures.motors[3..])
        .all(|f| *f == RotorFault::Healthy));
    assert_eq!(inject(&mut r, m, f32::from(ty::SLOW), 1.0), ACCEPTED);
    assert_eq!(r.bridge.failures.motors[0], RotorFault::Slow);
    assert_eq!(inject(&mut r, m, f32::from(ty::STUCK), 4.0), ACCEPTED);
    assert_eq!(r.bridge.failures.motors[3], RotorFault::Stuck);
    // 0 = all (of the quad's 4); OK restores all.
    assert_eq!(inject(&mut r, m, f32::from(ty::OFF), 0.0), ACCEPTED);
    assert!(r.bridge.failures.motors[..4]
        .iter()
        .all(|f| *f == RotorFault::Off));
    assert_eq!(r.bridge.failures.motors[4], RotorFault::Healthy);
    assert_eq!(inject(&mut r, m, f32::from(ty::OK), 0.0), ACCEPTED);
    assert_eq!(r.bridge.failures.motors, InjectedFailures::default().motors);
    // A type the motor does not simulate: UNSUPPORTED (as PX4), no change.
    let before = r.bridge.failures;
    assert_eq!(inject(&mut r, m, f32::from(ty::GARBAGE), 1.0), UNSUPPORTED);
    assert_eq!(r.bridge.failures, before);
}

#[test]
fn bad_unit_instance_type_or_nan_is_denied_and_changes_nothing() {
    let mut r = enabled();
    let before = r.bridge.failures;
    let m = f32::from(unit::SYSTEM_MOTOR);
    for (u, t, i) in [
        (m, 1.0, 5.0),                               // a quad has 4 rotors
        (m, 1.0, 13.0),                              // beyond MAX_ROTORS
        (m, 1.0, -1.0),                              // negative
        (m, 1.0, 1.5),                               // not an integer
        (m, 1.0, f32::NAN),                          // NaN instance
        (f32::NAN, 1.0, 1.0),                        // NaN unit
        (m, f32::NAN, 1.0),                          // NaN type
        (m, f32::INFINITY, 1.0),                     // infinite
        (50.0, 1.0, 1.0),                            // unknown unit
        (255.0, 1.0, 1.0),                           // unknown unit
        (1e9, 1.0, 1.0),                             // way out of range
        (m, 9.0, 1.0),                               // unknown type
        (f32::from(unit::SYSTEM_BATTERY), 1.0, 2.0), // one battery
    ] {
        assert_eq!(inject(&mut r, u, t, i), DENIED, "{u} {t} {i}");
        assert_eq!(r.bridge.failures, before, "{u} {t} {i}");
    }
    // A second GPS does not exist: DENIED.
    assert_eq!(inject(&mut r, 4.0, 1.0, 2.0), DENIED);
    assert_eq!(r.bridge.failures, before);
    // Sensor units that are not simulated (optical flow): UNSUPPORTED with the reason.
    let out = r.command(INJECT, [5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(420, UNSUPPORTED)]);
    assert!(texts(&out).iter().any(|(_, t)| t == SENSOR_TEXT));
    assert_eq!(r.bridge.failures, before);
}

#[test]
fn sensor_units_take_every_simulated_failure_type() {
    use crate::physics::sensors::faults::SensorFault as F;
    let mut r = enabled();
    for (u, t, want) in [
        (4.0, 1.0, F::Off),
        (3.0, 2.0, F::Stuck),
        (2.0, 3.0, F::Garbage),
        (1.0, 4.0, F::Wrong),
        (0.0, 5.0, F::Slow),
        (7.0, 1.0, F::Off),
    ] {
        assert_eq!(inject(&mut r, u, t, 0.0), ACCEPTED, "{u} {t}");
        let unit = crate::physics::sensors::faults::SensorUnit::from_failure_unit(u as u8).unwrap();
        assert_eq!(r.bridge.failures.sensors.get(unit), want);
    }
    // DELAYED is not simulated; OK restores.
    let before = r.bridge.failures;
    assert_eq!(inject(&mut r, 4.0, 6.0, 0.0), UNSUPPORTED);
    assert_eq!(r.bridge.failures, before);
    assert_eq!(inject(&mut r, 4.0, 0.0, 1.0), ACCEPTED);
    assert_eq!(r.bridge.failures.sensors.gps, F::Ok);
}

fn heartbeat() -> InMsg {
    InMsg::Msg(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..Default::default()
    }))
}

#[test]
fn mavlink_signal_off_drops_inbound_until_restored() {
    let mut r = enabled();
    let s = f32::from(unit::SYSTEM_MAVLINK_SIGNAL);
    assert_eq!(inject(&mut r, s, f32::from(ty::OFF), 0.0), ACCEPTED);
    r.bridge.gcs_heartbeat_s = None;
    r.now_s += 1.0;
    assert!(r.send(heartbeat()).is_empty());
    assert_eq!(r.bridge.gcs_heartbeat_s, None, "the heartbeat was dropped");
    // Commands too: no ACK at all.
    let out = r.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0; 7], 0);
    assert!(acks(&out).is_empty());
    assert_eq!(r.bridge.failures.dropped, 2);
    // Only the restore gets through.
    assert_eq!(inject(&mut r, s, f32::from(ty::OK), 0.0), ACCEPTED);
    r.send(heartbeat());
    assert_eq!(r.bridge.gcs_heartbeat_s, Some(r.now_s));
}

#[test]
fn rc_signal_off_drops_rc_input_only() {
    let mut r = enabled();
    let u = f32::from(unit::SYSTEM_RC_SIGNAL);
    assert_eq!(inject(&mut r, u, f32::from(ty::OFF), 0.0), ACCEPTED);
    r.send(InMsg::Msg(MavMessage::MANUAL_CONTROL(
        MANUAL_CONTROL_DATA {
            target: 1,
            z: 500,
            ..Default::default()
        },
    )));
    assert_eq!(r.bridge.failures.dropped, 1);
    // RC_CHANNELS_OVERRIDE is RC input too (bridge::link).
    r.send(InMsg::Msg(MavMessage::RC_CHANNELS_OVERRIDE(
        RC_CHANNELS_OVERRIDE_DATA {
            target_system: 1,
            chan1_raw: 1500,
            ..Default::default()
        },
    )));
    assert_eq!(r.bridge.failures.dropped, 2);
    r.send(heartbeat());
    assert_eq!(r.bridge.failures.dropped, 2);
    assert_eq!(inject(&mut r, u, f32::from(ty::OK), 0.0), ACCEPTED);
    assert!(!r.bridge.failures.rc_signal_off);
}

#[test]
fn battery_off_and_back() {
    let mut r = enabled();
    let b = f32::from(unit::SYSTEM_BATTERY);
    assert_eq!(inject(&mut r, b, f32::from(ty::OFF), 0.0), ACCEPTED);
    assert!(r.bridge.failures.battery_off);
    assert_eq!(inject(&mut r, b, f32::from(ty::OK), 1.0), ACCEPTED);
    assert!(!r.bridge.failures.battery_off);
}

#[test]
fn flight_termination_denied_when_disarmed_or_nan_accepted_when_armed() {
    let mut r = Rig::new();
    r.step();
    let term = MavCmd::MAV_CMD_DO_FLIGHTTERMINATION;
    let out = r.command(term, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(185, DENIED)]);
    assert!(!r.vehicle.is_terminated());
    let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
    assert_eq!(
        acks(&r.command(arm, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)),
        vec![(400, ACCEPTED)]
    );
    for p1 in [f32::NAN, 0.0, 0.5] {
        let out = r.command(term, [p1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
        assert_eq!(acks(&out), vec![(185, DENIED)], "{p1}");
        assert!(!r.vehicle.is_terminated());
    }
    let out = r.command(term, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(185, ACCEPTED)]);
    assert!(r.vehicle.is_terminated());
    assert!(!r.vehicle.commander().armed());
}
