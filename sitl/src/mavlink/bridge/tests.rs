//! The bridge driven directly: messages in, outbound out (no sockets).

use super::*;
use crate::mavlink::context::SnapExtra;
use crate::mavlink::wire::OutMsg;
use crate::physics::battery::Battery;
use ::mavlink::dialects::common::{
    MavCmd, MavParamType, COMMAND_LONG_DATA, HEARTBEAT_DATA, PARAM_REQUEST_LIST_DATA,
    PARAM_REQUEST_READ_DATA, PARAM_SET_DATA,
};
use ::mavlink::MavHeader;
use firmware::airframe::Airframe;
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::{Mat3, Vec3};

const ACCEPTED: u8 = MavResult::MAV_RESULT_ACCEPTED as u8;
const TEMPORARILY_REJECTED: u8 = MavResult::MAV_RESULT_TEMPORARILY_REJECTED as u8;
const DENIED: u8 = MavResult::MAV_RESULT_DENIED as u8;
const UNSUPPORTED: u8 = MavResult::MAV_RESULT_UNSUPPORTED as u8;

/// A bridge, a vehicle at rest on the ground at the origin, and its inputs.
pub(crate) struct Rig {
    pub bridge: Bridge,
    pub vehicle: Vehicle,
    pub state: VehicleState,
    pub sensors: Sensors,
    pub extra: SnapExtra,
    pub now_s: f64,
}

impl Rig {
    pub fn new() -> Self {
        let origin = GeoOrigin::PX4_DEFAULT;
        let model = VehicleModel {
            airframe: Airframe::quad_x(),
            mass_kg: 1.5,
            inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225)),
        };
        Self {
            bridge: Bridge::new(1, origin),
            vehicle: Vehicle::new(model, Params::new()),
            state: VehicleState::at_rest(Vec3::zeros()),
            sensors: Sensors {
                alt_above_ground_m: Some(0.0),
                battery_remaining: Some(1.0),
                gcs_heartbeat_s: Some(0.0),
                mission_valid: false,
            },
            extra: SnapExtra {
                battery: Battery::default(),
                origin,
                mav_type: 2,
                system_id: 1,
                accel_ned_m_s2: [0.0; 3],
            },
            now_s: 1.0,
        }
    }

    /// Step the flight software once (so that it sees the state: home, land detector).
    pub fn step(&mut self) {
        self.vehicle.step(self.now_s, &self.state, &self.sensors);
    }

    /// Handle `msg` from the GCS (sys 255, comp 190) and return what the bridge queued.
    pub fn send(&mut self, msg: InMsg) -> Vec<Outbound> {
        let inb = Inbound {
            endpoint: 0,
            peer: ([127, 0, 0, 1], 14550).into(),
            header: MavHeader {
                system_id: 255,
                component_id: 190,
                sequence: 0,
            },
            msg,
        };
        let mut ctx = LinkCtx {
            now_s: self.now_s,
            vehicle: &mut self.vehicle,
            state: &self.state,
            sensors: &self.sensors,
            extra: &self.extra,
        };
        self.bridge.handle(&inb, &mut ctx);
        self.bridge.out.drain(..).collect()
    }

    pub fn command(&mut self, command: MavCmd, p: [f32; 7], confirmation: u8) -> Vec<Outbound> {
        self.send(InMsg::Msg(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command,
            target_system: 1,
            target_component: 1,
            confirmation,
        })))
    }
}

/// The (command, result) of every COMMAND_ACK in `out`, checking they go back to the sender.
fn acks(out: &[Outbound]) -> Vec<(u16, u8)> {
    out.iter()
        .filter_map(|o| match o.msg {
            OutMsg::Ack {
                command,
                result,
                target_system,
                target_component,
            } => {
                assert_eq!((target_system, target_component), (255, 190));
                assert_eq!(o.dest, Dest::Peer(0, ([127, 0, 0, 1], 14550).into()));
                Some((command, result))
            }
            _ => None,
        })
        .collect()
}

fn texts(out: &[Outbound]) -> Vec<(MavSeverity, String)> {
    out.iter()
        .filter_map(|o| match &o.msg {
            OutMsg::Msg(MavMessage::STATUSTEXT(t)) => {
                let b: [u8; 50] = t.text.into();
                let end = b.iter().position(|c| *c == 0).unwrap_or(50);
                Some((t.severity, String::from_utf8_lossy(&b[..end]).into_owned()))
            }
            _ => None,
        })
        .collect()
}

fn param_values(out: &[Outbound]) -> Vec<(Dest, PARAM_VALUE_DATA)> {
    out.iter()
        .filter_map(|o| match &o.msg {
            OutMsg::Msg(MavMessage::PARAM_VALUE(p)) => Some((o.dest, p.clone())),
            _ => None,
        })
        .collect()
}

use ::mavlink::dialects::common::PARAM_VALUE_DATA;

const ARM: MavCmd = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
const NAN: f32 = f32::NAN;

#[test]
fn arm_is_accepted_and_arms() {
    let mut r = Rig::new();
    r.step();
    let out = r.command(ARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(400, ACCEPTED)]);
    assert!(r.vehicle.commander().armed());
    // Arming again is a no-op PX4 accepts, without a STATUSTEXT.
    let out = r.command(ARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(400, ACCEPTED)]);
    assert!(texts(&out).is_empty());
}

#[test]
fn failed_prearm_check_is_temporarily_rejected_with_a_statustext() {
    let mut r = Rig::new();
    r.sensors.battery_remaining = Some(0.10); // below BAT_LOW_THR 0.15
    r.step();
    let out = r.command(ARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(400, TEMPORARILY_REJECTED)]);
    assert_eq!(
        texts(&out),
        vec![(
            MavSeverity::MAV_SEVERITY_WARNING,
            "Arming denied: low battery".to_string()
        )]
    );
    assert!(!r.vehicle.commander().armed());
}

#[test]
fn retransmission_gets_the_stored_result_without_executing_again() {
    let mut r = Rig::new();
    r.sensors.battery_remaining = Some(0.10);
    r.step();
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        acks(&r.command(ARM, arm, 0)),
        vec![(400, TEMPORARILY_REJECTED)]
    );
    // The battery is fine now, but a retransmission within 3 s is not executed again.
    r.sensors.battery_remaining = Some(1.0);
    r.now_s += 1.0;
    let out = r.command(ARM, arm, 1);
    assert_eq!(acks(&out), vec![(400, TEMPORARILY_REJECTED)]);
    assert!(texts(&out).is_empty());
    assert!(!r.vehicle.commander().armed());
    // A new command (confirmation 0) is executed.
    assert_eq!(acks(&r.command(ARM, arm, 0)), vec![(400, ACCEPTED)]);
    assert!(r.vehicle.commander().armed());
}

#[test]
fn unknown_commands_are_unsupported() {
    let mut r = Rig::new();
    // An id the dialect does not know (the transport hands it over undecoded).
    let out = r.send(InMsg::UnknownCommand {
        command: 31999,
        target_system: 1,
        target_component: 1,
    });
    assert_eq!(acks(&out), vec![(31999, UNSUPPORTED)]);
    // A known command Octolink does not implement.
    let out = r.command(MavCmd::MAV_CMD_DO_SET_SERVO, [0.0; 7], 0);
    assert_eq!(acks(&out), vec![(183, UNSUPPORTED)]);
    // Addressed to another component: no answer at all.
    let out = r.send(InMsg::UnknownCommand {
        command: 31999,
        target_system: 1,
        target_component: 42,
    });
    assert!(out.is_empty());
}

#[test]
fn nan_and_out_of_range_params_are_denied_and_change_nothing() {
    let mut r = Rig::new();
    r.step();
    let mode = r.vehicle.commander().mode();
    let cases: [(MavCmd, [f32; 7]); 9] = [
        (ARM, [NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        (ARM, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        (
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        (
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 300.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        // Base mode without CUSTOM_MODE_ENABLED.
        (
            MavCmd::MAV_CMD_DO_SET_MODE,
            [0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        (
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f32::INFINITY],
        ),
        // More than 1000 m above home.
        (
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2000.0],
        ),
        (
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        (
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
    ];
    for (cmd, p) in cases {
        let out = r.command(cmd, p, 0);
        assert_eq!(acks(&out), vec![(cmd as u16, DENIED)], "{cmd:?} {p:?}");
        assert!(!r.vehicle.commander().armed());
        assert_eq!(r.vehicle.commander().mode(), mode);
    }
    // DO_REPOSITION needs COMMAND_INT (lat/lon): as COMMAND_LONG it is denied.
    let out = r.command(MavCmd::MAV_CMD_DO_REPOSITION, [NAN; 7], 0);
    assert_eq!(acks(&out), vec![(192, DENIED)]);
    // The interval of ATTITUDE is unchanged.
    assert_eq!(r.bridge.scheduler.interval_s(30), Some(0.02));
}

#[test]
fn do_set_mode_uses_px4_main_and_sub_modes() {
    let mut r = Rig::new();
    r.step();
    // AUTO.LAND = main 4, sub 6 (NaN sub would mean 0 = Mission).
    let out = r.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 4.0, 6.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(176, ACCEPTED)]);
    assert_eq!(
        r.vehicle.commander().mode(),
        firmware::commander::FlightMode::Land
    );
}

#[test]
fn requested_message_follows_its_ack() {
    let mut r = Rig::new();
    let out = r.command(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(512, ACCEPTED)]);
    assert_eq!(out.len(), 2);
    assert!(matches!(
        out[1].msg,
        OutMsg::Msg(MavMessage::AUTOPILOT_VERSION(_))
    ));
    // A message Octolink never produces.
    let out = r.command(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(512, UNSUPPORTED)]);
}

#[test]
fn param_request_list_yields_every_parameter_with_consecutive_indices() {
    let mut r = Rig::new();
    let out = r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_LIST(
        PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        },
    )));
    let values = param_values(&out);
    let n = Params::count();
    assert!(n > 10);
    assert_eq!(values.len(), n);
    for (i, (dest, p)) in values.iter().enumerate() {
        assert_eq!(usize::from(p.param_index), i);
        assert_eq!(usize::from(p.param_count), n);
        assert_eq!(*dest, Dest::Peer(0, ([127, 0, 0, 1], 14550).into()));
    }
    let names: Vec<String> = values
        .iter()
        .map(|(_, p)| params::char16(&p.param_id))
        .collect();
    assert!(names.iter().any(|n| n == "MIS_TAKEOFF_ALT"));
}

fn param_set(r: &mut Rig, name: &str, value: f32, ty: MavParamType) -> Vec<Outbound> {
    r.send(InMsg::Msg(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_type: ty,
    })))
}

#[test]
fn param_set_of_a_known_parameter_echoes_the_new_value_to_all() {
    let mut r = Rig::new();
    let out = param_set(
        &mut r,
        "MIS_TAKEOFF_ALT",
        5.0,
        MavParamType::MAV_PARAM_TYPE_REAL32,
    );
    let v = param_values(&out);
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].0, Dest::All);
    assert_eq!(params::char16(&v[0].1.param_id), "MIS_TAKEOFF_ALT");
    assert_eq!(v[0].1.param_value, 5.0);
    assert_eq!(r.vehicle.params().mis_takeoff_alt_m(), 5.0);
    // INT32 values travel bytewise in the float.
    let bits = f32::from_bits(20);
    let out = param_set(
        &mut r,
        "COM_DL_LOSS_T",
        bits,
        MavParamType::MAV_PARAM_TYPE_INT32,
    );
    let v = param_values(&out);
    assert_eq!(v[0].1.param_value.to_bits(), 20);
    assert_eq!(v[0].1.param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    // Read back by name (index -1).
    let out = r.send(InMsg::Msg(MavMessage::PARAM_REQUEST_READ(
        PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: "MIS_TAKEOFF_ALT".into(),
        },
    )));
    let v = param_values(&out);
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].1.param_value, 5.0);
    assert_eq!(
        Some(usize::from(v[0].1.param_index)),
        Params::index_of("MIS_TAKEOFF_ALT")
    );
}

#[test]
fn param_set_refusals_leave_the_value_unchanged() {
    let mut r = Rig::new();
    let before = r.vehicle.params().mis_takeoff_alt_m();
    // Unknown name: a STATUSTEXT, no PARAM_VALUE.
    let out = param_set(
        &mut r,
        "NO_SUCH_PARAM",
        1.0,
        MavParamType::MAV_PARAM_TYPE_REAL32,
    );
    assert!(param_values(&out).is_empty());
    assert_eq!(
        texts(&out),
        vec![(
            MavSeverity::MAV_SEVERITY_WARNING,
            "unknown parameter NO_SUCH_PARAM".to_string()
        )]
    );
    // NaN, and out of range: STATUSTEXT + the unchanged value to the sender only.
    for bad in [f32::NAN, 1000.0] {
        let out = param_set(
            &mut r,
            "MIS_TAKEOFF_ALT",
            bad,
            MavParamType::MAV_PARAM_TYPE_REAL32,
        );
        let v = param_values(&out);
        assert_eq!(v.len(), 1, "{bad}");
        assert_eq!(v[0].0, Dest::Peer(0, ([127, 0, 0, 1], 14550).into()));
        assert_eq!(f64::from(v[0].1.param_value), before);
        assert_eq!(texts(&out).len(), 1);
        assert!(texts(&out)[0].1.starts_with("MIS_TAKEOFF_ALT: "));
        assert_eq!(r.vehicle.params().mis_takeoff_alt_m(), before);
    }
}

/// Count each message id the bridge streams over `seconds` at 1 kHz.
fn stream(r: &mut Rig, seconds: f64) -> std::collections::HashMap<u32, usize> {
    use ::mavlink::Message;
    let mut counts = std::collections::HashMap::new();
    let start = r.now_s;
    let ticks = (seconds * 1000.0).round() as u64;
    for k in 1..=ticks {
        r.now_s = start + k as f64 * 1e-3;
        let snap = r.extra.snapshot(r.now_s, &r.state, &r.vehicle);
        r.bridge.telemetry(&snap);
        for o in r.bridge.out.drain(..) {
            assert_eq!(o.dest, Dest::All);
            if let OutMsg::Msg(m) = o.msg {
                *counts.entry(m.message_id()).or_insert(0) += 1;
            }
        }
    }
    counts
}

#[test]
fn telemetry_follows_the_default_rates() {
    let mut r = Rig::new();
    r.step(); // home set: HOME_POSITION is streamed too
    let c = stream(&mut r, 10.0);
    let expect = |id: u32, interval_s: f64| {
        let n = c.get(&id).copied().unwrap_or(0) as f64;
        let want = 10.0 / interval_s;
        assert!(
            (n - want).abs() <= 1.0,
            "id {id}: {n} messages, want {want}"
        );
    };
    expect(0, 1.0); // HEARTBEAT
    expect(1, 0.2); // SYS_STATUS
    expect(30, 0.02); // ATTITUDE
    expect(31, 0.02); // ATTITUDE_QUATERNION
    expect(32, 0.033); // LOCAL_POSITION_NED
    expect(33, 0.02); // GLOBAL_POSITION_INT
    expect(74, 0.25); // VFR_HUD
    expect(147, 1.0); // BATTERY_STATUS
    expect(242, 2.0); // HOME_POSITION
    expect(245, 0.2); // EXTENDED_SYS_STATE
    assert_eq!(c.get(&0), Some(&10));
    assert_eq!(c.get(&30), Some(&500));
    // Only the default streams.
    assert_eq!(c.len(), telemetry::DEFAULT_STREAMS.len());
}

#[test]
fn set_message_interval_changes_the_rate() {
    let mut r = Rig::new();
    let interval = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    // ATTITUDE at 10 Hz (100 000 us).
    let out = r.command(interval, [30.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, ACCEPTED)]);
    let c = stream(&mut r, 10.0);
    assert!((c[&30] as i64 - 100).abs() <= 1, "{}", c[&30]);
    // -1 stops it.
    r.command(interval, [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(stream(&mut r, 2.0).get(&30), None);
    // 0 restores the default (50 Hz).
    r.command(interval, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    let c = stream(&mut r, 2.0);
    assert!((c[&30] as i64 - 100).abs() <= 1, "{}", c[&30]);
    // A message that cannot be streamed is denied.
    let out = r.command(interval, [9999.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(511, DENIED)]);
}

#[test]
fn gcs_heartbeat_is_recorded_but_not_another_autopilots() {
    let mut r = Rig::new();
    r.bridge.gcs_heartbeat_s = None;
    let hb = |mavtype, autopilot| {
        InMsg::Msg(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype,
            autopilot,
            ..Default::default()
        }))
    };
    r.send(hb(
        MavType::MAV_TYPE_QUADROTOR,
        MavAutopilot::MAV_AUTOPILOT_PX4,
    ));
    assert_eq!(r.bridge.gcs_heartbeat_s, None);
    r.send(hb(
        MavType::MAV_TYPE_GCS,
        MavAutopilot::MAV_AUTOPILOT_INVALID,
    ));
    assert_eq!(r.bridge.gcs_heartbeat_s, Some(r.now_s));
}
