//! The bridge driven directly: messages in, outbound out (no sockets). Commands here; the
//! parameter protocol in [`params`], setpoints in [`setpoints`], a mission round trip in
//! [`mission`], telemetry through the bridge in [`telemetry`], hostile input off the wire in
//! [`hostile`].

mod failure;
mod files;
mod hostile;
mod mission;
mod params;
mod per_peer;
mod per_peer_mission;
mod setpoints;
mod storage;
mod telemetry;

use super::*;
use crate::mavlink::context::SnapExtra;
use crate::mavlink::wire::OutMsg;
use crate::physics::battery::Battery;
use crate::physics::core::CoreVehicle;
use ::mavlink::dialects::common::PARAM_VALUE_DATA;
use ::mavlink::dialects::common::{MavCmd, COMMAND_LONG_DATA, HEARTBEAT_DATA};
use ::mavlink::MavHeader;
use firmware::airframe::Airframe;
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::{Mat3, Vec3};

/// The GCS every `Rig::send` comes from: GCS link, 127.0.0.1:14550, sys 255, comp 190.
pub(super) const GCS: PeerId = PeerId {
    endpoint: 0,
    addr: std::net::SocketAddr::V4(std::net::SocketAddrV4::new(
        std::net::Ipv4Addr::LOCALHOST,
        14550,
    )),
    sysid: 255,
    compid: 190,
};

pub(super) const ACCEPTED: u8 = MavResult::MAV_RESULT_ACCEPTED as u8;
const TEMPORARILY_REJECTED: u8 = MavResult::MAV_RESULT_TEMPORARILY_REJECTED as u8;
pub(super) const DENIED: u8 = MavResult::MAV_RESULT_DENIED as u8;
pub(super) const FAILED: u8 = MavResult::MAV_RESULT_FAILED as u8;
const UNSUPPORTED: u8 = MavResult::MAV_RESULT_UNSUPPORTED as u8;

/// A bridge, a vehicle at rest on the ground at the origin, and its inputs.
pub(super) struct Rig {
    pub bridge: Bridge,
    pub vehicle: CoreVehicle,
    pub state: VehicleState,
    pub sensors: Sensors,
    pub extra: SnapExtra,
    pub now_s: f64,
    /// What the link says of signing (a key is active and verified every frame).
    pub link_is_signed: bool,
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
            vehicle: CoreVehicle::F64(Vehicle::new(model, Params::new())),
            state: VehicleState::at_rest(Vec3::zeros()),
            sensors: Sensors {
                alt_above_ground_m: Some(0.0),
                battery_remaining: Some(1.0),
                gcs_heartbeat_s: Some(0.0),
                mission_valid: false,
                rotor_speed_rad_s: None,
                raw: Default::default(),
            },
            extra: SnapExtra {
                battery: Battery::default(),
                origin,
                mav_type: 2,
                system_id: 1,
                accel_ned_m_s2: [0.0; 3],
                ftp: false,
                omega_cmd_rad_s: [0.0; firmware::airframe::MAX_ROTORS],
                raw: Default::default(),
                gps_last_s: None,
            },
            now_s: 1.0,
            link_is_signed: false,
        }
    }

    /// Step the flight software once (so that it sees the state: home, land detector).
    pub fn step(&mut self) {
        self.vehicle.step(self.now_s, &self.state, &self.sensors);
    }

    /// Handle `msg` from the GCS (sys 255, comp 190) and return what the bridge queued.
    pub fn send(&mut self, msg: InMsg) -> Vec<Outbound> {
        self.send_as(&GCS, msg)
    }

    /// Handle `msg` from `peer` and return what the bridge queued.
    pub fn send_as(&mut self, peer: &PeerId, msg: InMsg) -> Vec<Outbound> {
        let inb = Inbound {
            endpoint: peer.endpoint,
            peer: peer.addr,
            header: MavHeader {
                system_id: u32::from(peer.sysid),
                component_id: peer.compid,
                sequence: 0,
            },
            msg,
        };
        self.handle(&inb);
        self.bridge.out.drain(..).collect()
    }

    /// Hand `inb` to the bridge in this rig's context (replies stay in `bridge.out`).
    pub fn handle(&mut self, inb: &Inbound) {
        let mut ctx = LinkCtx {
            now_s: self.now_s,
            vehicle: &mut self.vehicle,
            state: &self.state,
            sensors: &self.sensors,
            extra: &self.extra,
            link_is_signed: self.link_is_signed,
        };
        self.bridge.handle(inb, &mut ctx);
    }

    pub fn command(&mut self, command: MavCmd, p: [f32; 7], confirmation: u8) -> Vec<Outbound> {
        self.command_as(&GCS, command, p, confirmation)
    }

    /// COMMAND_LONG `command` with params `p` from `peer`, retransmission counter `confirmation`.
    pub fn command_as(
        &mut self,
        peer: &PeerId,
        command: MavCmd,
        p: [f32; 7],
        confirmation: u8,
    ) -> Vec<Outbound> {
        self.send_as(
            peer,
            InMsg::Msg(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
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
            })),
        )
    }
}

/// The (command, result) of every COMMAND_ACK in `out`, checking they go back to the sender.
pub(super) fn acks(out: &[Outbound]) -> Vec<(u16, u8)> {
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

pub(super) fn texts(out: &[Outbound]) -> Vec<(MavSeverity, String)> {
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

pub(super) fn param_values(out: &[Outbound]) -> Vec<(Dest, PARAM_VALUE_DATA)> {
    out.iter()
        .filter_map(|o| match &o.msg {
            OutMsg::Msg(MavMessage::PARAM_VALUE(p)) => Some((o.dest, p.clone())),
            _ => None,
        })
        .collect()
}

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
            MavSeverity::MAV_SEVERITY_CRITICAL,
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
    // Addressed to another component: FAILED, as PX4's mavlink_receiver (evaluate_target_ok).
    let out = r.send(InMsg::UnknownCommand {
        command: 31999,
        target_system: 1,
        target_component: 42,
    });
    assert_eq!(acks(&out), vec![(31999, FAILED)]);
}

#[test]
fn nan_and_out_of_range_params_are_denied_and_change_nothing() {
    let mut r = Rig::new();
    r.step();
    let mode = r.vehicle.commander().mode();
    let cases: [(MavCmd, [f32; 7]); 7] = [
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
    // SET_MESSAGE_INTERVAL with NaN fails as PX4's set_message_interval does: FAILED.
    let out = r.command(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [30.0, NAN, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(511, FAILED)]);
    // DO_SET_MODE with base-mode flags PX4 maps to nothing: ACCEPTED, nothing changes (PX4:
    // TRANSITION_NOT_CHANGED); an unknown AUTO sub mode: TEMPORARILY_REJECTED.
    let out = r.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(176, ACCEPTED)]);
    let out = r.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 4.0, 42.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(176, TEMPORARILY_REJECTED)]);
    // DO_REPOSITION as COMMAND_LONG, all NaN (keep everything) and no CHANGE_MODE flag, while
    // disarmed: ACCEPTED and nothing happens (PX4's navigator ignores it disarmed).
    let out = r.command(MavCmd::MAV_CMD_DO_REPOSITION, [NAN; 7], 0);
    assert_eq!(acks(&out), vec![(192, ACCEPTED)]);
    assert_eq!(r.vehicle.commander().mode(), mode);
    // The interval of ATTITUDE is unchanged (15 Hz on the GCS link, PX4 Normal).
    assert_eq!(
        r.bridge.scheduler(0).unwrap().interval_s(30),
        Some(1.0 / 15.0)
    );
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
    // A message Octolink never produces: DENIED, as PX4 handle_request_message_command.
    let out = r.command(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(512, DENIED)]);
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

#[test]
fn home_requests_without_a_home_are_denied() {
    // PX4: the HOME_POSITION stream cannot send without a home, so the request is DENIED.
    let mut r = Rig::new();
    assert!(r.vehicle.commander().home_ned_m().is_none());
    let out = r.command(MavCmd::MAV_CMD_GET_HOME_POSITION, [0.0; 7], 0);
    assert_eq!(acks(&out), vec![(410, DENIED)]);
    let out = r.command(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [242.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(512, DENIED)]);
    r.step();
    let out = r.command(MavCmd::MAV_CMD_GET_HOME_POSITION, [0.0; 7], 0);
    assert_eq!(acks(&out), vec![(410, ACCEPTED)]);
    assert!(out
        .iter()
        .any(|o| matches!(o.msg, OutMsg::Msg(MavMessage::HOME_POSITION(_)))));
}

#[test]
fn reboot_is_refused_while_armed_and_requested_on_the_ground() {
    let mut r = Rig::new();
    r.step();
    let reboot = MavCmd::MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN;
    let out = r.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        0,
    );
    assert_eq!(acks(&out), vec![(400, ACCEPTED)]);
    let out = r.command(reboot, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(246, DENIED)]);
    assert!(r.bridge.power_request.is_none() && r.vehicle.commander().armed());
    let out = r.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7], 0);
    assert_eq!(acks(&out), vec![(400, ACCEPTED)]);
    let out = r.command(reboot, [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], 0);
    assert_eq!(acks(&out), vec![(246, ACCEPTED)]);
    assert_eq!(
        r.bridge.power_request,
        Some(super::commands_sys::PowerRequest::Reboot)
    );
}
