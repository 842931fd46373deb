//! The bridge: what inbound MAVLink messages mean for the vehicle, and the replies they get.
//!
//! It is the only place that maps MAVLink to firmware types (wire units, frames, NaN semantics).
//! Commands: every copy gets exactly one COMMAND_ACK; a retransmission (confirmation > 0) of a
//! command executed in the last 3 s is acknowledged with the stored result and not executed again.
//! NaN means "not set" where a parameter is optional (MAVSDK sends NaN for unused ones); NaN in a
//! required parameter, or a value out of range, is DENIED and changes nothing. A refusal of the
//! commander (pre-arm checks, wrong state) is TEMPORARILY_REJECTED with a STATUSTEXT giving the reason;
//! an unknown command is UNSUPPORTED.

// SET_MODE, PING and REQUEST_DATA_STREAM are deprecated in MAVLink but QGroundControl, MAVSDK and
// MAVProxy still send them.
#![allow(deprecated)]

use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::mission::MissionLink;
use crate::mavlink::telemetry::{self, Scheduler, Snapshot};
use crate::mavlink::transport::{Dest, InMsg, Inbound, OutMsg, Outbound};
use firmware::commander::{
    AttitudeSetpoint, FlightMode, LocalSetpoint, ManualInput, OffboardSetpoint, RatesSetpoint,
    Refusal, Request,
};
use firmware::params::{ParamType, Params};
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle};
use firmware::{Mat3, Vec3};
use mavlink::dialects::common::*;
use nalgebra::{Quaternion, UnitQuaternion};
use num_traits::FromPrimitive;
use std::collections::HashMap;

/// MAV_RESULT values.
pub mod result {
    /// Accepted and executed.
    pub const ACCEPTED: u8 = 0;
    /// Valid but not possible now (state).
    pub const TEMPORARILY_REJECTED: u8 = 1;
    /// Invalid parameters.
    pub const DENIED: u8 = 2;
    /// Unknown command.
    pub const UNSUPPORTED: u8 = 3;
}

/// PX4's magic value in ARM_DISARM p2 that forces arming/disarming.
const FORCE_MAGIC: f32 = 21196.0;
/// How long an executed command is remembered for retransmissions, s.
const DEDUPE_WINDOW_S: f64 = 3.0;

/// Bridge state of one vehicle.
pub struct Bridge {
    /// Our system id.
    pub system_id: u8,
    /// Geodetic origin of the local frame.
    pub origin: GeoOrigin,
    /// Telemetry rates.
    pub scheduler: Scheduler,
    /// Last GCS heartbeat time, s.
    pub gcs_heartbeat_s: Option<f64>,
    /// Setpoints ignored because a used field was not finite or the frame unsupported.
    pub setpoints_ignored: u64,
    executed: HashMap<(u32, u8, u16), (f64, u8)>,
    /// The mission protocol (`mission_link`).
    pub mission: MissionLink,
    /// Messages to send.
    pub out: Vec<Outbound>,
}

fn finite(v: f32) -> bool {
    v.is_finite()
}

impl Bridge {
    /// A bridge for `system_id` with local origin `origin`.
    pub fn new(system_id: u8, origin: GeoOrigin) -> Self {
        Self {
            system_id,
            origin,
            scheduler: Scheduler::default(),
            gcs_heartbeat_s: None,
            setpoints_ignored: 0,
            executed: HashMap::new(),
            mission: MissionLink::new(),
            out: Vec::new(),
        }
    }

    fn send(&mut self, dest: Dest, msg: MavMessage) {
        self.out.push(Outbound {
            dest,
            component_id: 1,
            msg: OutMsg::Msg(msg),
        });
    }

    fn statustext(&mut self, severity: u8, text: &str) {
        let sev = MavSeverity::from_u8(severity).unwrap_or(MavSeverity::MAV_SEVERITY_INFO);
        let mut t = text.to_string();
        t.truncate(50);
        self.send(
            Dest::All,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: sev,
                text: t.as_str().into(),
                id: 0,
                chunk_seq: 0,
            }),
        );
    }

    fn ack(&mut self, inb: &Inbound, command: u16, result: u8) {
        self.out.push(Outbound {
            dest: Dest::Peer(inb.endpoint, inb.peer),
            component_id: 1,
            msg: OutMsg::Ack {
                command,
                result,
                target_system: u8::try_from(inb.header.system_id).unwrap_or(0),
                target_component: inb.header.component_id,
            },
        });
    }

    /// Handle one inbound message at `now_s`.
    pub fn handle(
        &mut self,
        now_s: f64,
        inb: &Inbound,
        v: &mut Vehicle,
        st: &VehicleState,
        sn: &Sensors,
        snap_extra: &SnapExtra,
    ) {
        let msg = match &inb.msg {
            InMsg::Msg(m) => m,
            InMsg::UnknownCommand {
                command,
                target_component,
                ..
            } => {
                if *target_component == 0 || *target_component == 1 {
                    self.ack(inb, *command, result::UNSUPPORTED);
                }
                return;
            }
            InMsg::UndecodedMissionItem { item, .. } => {
                self.mission.undecoded_item(inb, item, &mut self.out);
                return;
            }
        };
        match msg {
            // Ground stations and APIs (not other autopilots) keep the data link alive.
            MavMessage::HEARTBEAT(h)
                if h.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID
                    || h.mavtype == MavType::MAV_TYPE_GCS =>
            {
                self.gcs_heartbeat_s = Some(now_s);
            }
            MavMessage::COMMAND_LONG(c) => {
                if c.target_component != 0 && c.target_component != 1 {
                    return;
                }
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command(
                    now_s,
                    inb,
                    c.command as u16,
                    c.confirmation,
                    p,
                    None,
                    v,
                    st,
                    sn,
                    snap_extra,
                );
            }
            MavMessage::COMMAND_INT(c) => {
                if c.target_component != 0 && c.target_component != 1 {
                    return;
                }
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command(
                    now_s,
                    inb,
                    c.command as u16,
                    0,
                    p,
                    Some((c.frame as u8, c.x, c.y)),
                    v,
                    st,
                    sn,
                    snap_extra,
                );
            }
            MavMessage::SET_MODE(m) => {
                let base = m.base_mode.bits();
                let mode = FlightMode::from_px4_custom_mode(m.custom_mode);
                match (base & 1 != 0, mode) {
                    (true, Some(mode)) => {
                        if let Err(r) = v.request(now_s, Request::SetMode(mode), st, sn) {
                            self.refused(r);
                        }
                    }
                    _ => self.statustext(4, "SET_MODE refused: unknown mode"),
                }
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => {
                let sp = self.local_setpoint(s, st);
                self.offboard(now_s, v, sp);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(s) => {
                let sp = self.global_setpoint(s, v);
                self.offboard(now_s, v, sp);
            }
            MavMessage::SET_ATTITUDE_TARGET(s) => {
                let sp = attitude_setpoint(s);
                self.offboard(now_s, v, sp);
            }
            MavMessage::MANUAL_CONTROL(m) => {
                if m.target != 0 && m.target != self.system_id {
                    return;
                }
                let axis = |a: i16| {
                    if a == i16::MAX {
                        0.0
                    } else {
                        f64::from(a) / 1000.0
                    }
                };
                let z = if m.z == i16::MAX {
                    0.5
                } else {
                    f64::from(m.z) / 1000.0
                };
                let input = ManualInput {
                    x: axis(m.x),
                    y: axis(m.y),
                    z,
                    r: axis(m.r),
                };
                if v.set_manual_input(now_s, input).is_err() {
                    self.setpoints_ignored += 1;
                }
            }
            MavMessage::PARAM_REQUEST_LIST(_) => {
                for i in 0..Params::count() {
                    if let Some(m) = param_value(v.params(), i) {
                        self.send(Dest::Peer(inb.endpoint, inb.peer), m);
                    }
                }
            }
            MavMessage::PARAM_REQUEST_READ(r) => {
                let idx = if r.param_index >= 0 {
                    Some(r.param_index as usize)
                } else {
                    Params::index_of(&char16(&r.param_id))
                };
                if let Some(m) = idx.and_then(|i| param_value(v.params(), i)) {
                    self.send(Dest::Peer(inb.endpoint, inb.peer), m);
                }
            }
            MavMessage::PARAM_SET(p) => self.param_set(inb, p, v),
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                let reply = TIMESYNC_DATA {
                    tc1: (now_s * 1e9) as i64,
                    ts1: t.ts1,
                    target_system: u8::try_from(inb.header.system_id).unwrap_or(0),
                    target_component: inb.header.component_id,
                };
                self.send(
                    Dest::Peer(inb.endpoint, inb.peer),
                    MavMessage::TIMESYNC(reply),
                );
            }
            MavMessage::PING(p) if p.target_system == 0 => {
                let reply = PING_DATA {
                    time_usec: p.time_usec,
                    seq: p.seq,
                    target_system: u8::try_from(inb.header.system_id).unwrap_or(0),
                    target_component: inb.header.component_id,
                };
                self.send(Dest::Peer(inb.endpoint, inb.peer), MavMessage::PING(reply));
            }
            MavMessage::REQUEST_DATA_STREAM(r) => {
                let ids: &[u32] = match r.req_stream_id as u8 {
                    0 => &[1, 24, 30, 31, 32, 33, 74, 141, 147, 245],
                    2 => &[1, 24, 245],
                    6 => &[32, 33],
                    10 => &[30, 31],
                    11 => &[74],
                    12 => &[147, 141],
                    _ => &[],
                };
                let interval_us = if r.start_stop == 0 || r.req_message_rate == 0 {
                    -1.0
                } else {
                    1e6 / f64::from(r.req_message_rate)
                };
                for id in ids {
                    self.scheduler.set_interval(*id, interval_us, now_s);
                }
            }
            MavMessage::MISSION_REQUEST_LIST(_)
            | MavMessage::MISSION_COUNT(_)
            | MavMessage::MISSION_ITEM(_)
            | MavMessage::MISSION_ITEM_INT(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::MISSION_CLEAR_ALL(_)
            | MavMessage::MISSION_SET_CURRENT(_) => {
                self.mission
                    .handle(now_s, inb, msg, v, &self.origin, &mut self.out);
            }
            _ => {}
        }
    }

    fn refused(&mut self, r: Refusal) {
        self.statustext(4, r.reason());
    }

    fn offboard(&mut self, now_s: f64, v: &mut Vehicle, sp: Option<OffboardSetpoint>) {
        match sp {
            Some(sp) if v.set_offboard_setpoint(now_s, sp).is_ok() => {}
            _ => self.setpoints_ignored += 1,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn command(
        &mut self,
        now_s: f64,
        inb: &Inbound,
        cmd: u16,
        confirmation: u8,
        p: [f32; 7],
        int: Option<(u8, i32, i32)>,
        v: &mut Vehicle,
        st: &VehicleState,
        sn: &Sensors,
        extra: &SnapExtra,
    ) {
        let key = (inb.header.system_id, inb.header.component_id, cmd);
        self.executed
            .retain(|_, (t, _)| now_s - *t < DEDUPE_WINDOW_S);
        if confirmation > 0 {
            if let Some((_, r)) = self.executed.get(&key) {
                let r = *r;
                self.ack(inb, cmd, r);
                return;
            }
        }
        let r = self.execute(now_s, inb, cmd, p, int, v, st, sn, extra);
        self.executed.insert(key, (now_s, r));
        self.ack(inb, cmd, r);
        // Requested messages follow their ACK.
        if r == result::ACCEPTED {
            let requested = match cmd {
                512 => Some(p[0] as u32),
                520 => Some(148),
                410 => Some(242),
                _ => None,
            };
            if let Some(id) = requested {
                let snap = extra.snapshot(now_s, st, v);
                if let Some(m) = telemetry::build(id, &snap) {
                    self.send(Dest::Peer(inb.endpoint, inb.peer), m);
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn execute(
        &mut self,
        now_s: f64,
        inb: &Inbound,
        cmd: u16,
        p: [f32; 7],
        int: Option<(u8, i32, i32)>,
        v: &mut Vehicle,
        st: &VehicleState,
        sn: &Sensors,
        extra: &SnapExtra,
    ) -> u8 {
        let _ = inb;
        let req = match cmd {
            400 => {
                let force = p[1] == FORCE_MAGIC;
                match p[0] {
                    1.0 => Request::Arm { force },
                    0.0 => Request::Disarm { force },
                    _ => return result::DENIED,
                }
            }
            22 => {
                let home_alt = extra.home_amsl_m(v);
                // As PX4: an altitude below home + MIS_TAKEOFF_ALT (e.g. the "p7 = 10" of
                // ArduPilot-style scripts, which is below the AMSL home) climbs to the minimum.
                let min_alt = v.params().mis_takeoff_alt_m();
                let alt = if p[6].is_nan() {
                    None
                } else if p[6].is_finite() {
                    let a = f64::from(p[6]) - home_alt;
                    if a > 1000.0 {
                        return result::DENIED;
                    }
                    if a < min_alt {
                        self.statustext(4, "Using minimum takeoff altitude");
                        None
                    } else {
                        Some(a)
                    }
                } else {
                    return result::DENIED;
                };
                Request::Takeoff {
                    altitude_above_home_m: alt,
                }
            }
            21 => Request::Land,
            20 => Request::ReturnToLaunch,
            176 => {
                if !finite(p[0]) || !finite(p[1]) || (p[0] as u32) & 1 == 0 {
                    return result::DENIED;
                }
                let sub = if p[2].is_nan() { 0.0 } else { p[2] };
                if !finite(sub) || p[1] < 0.0 || p[1] > 255.0 || !(0.0..=255.0).contains(&sub) {
                    return result::DENIED;
                }
                match FlightMode::from_px4(p[1] as u8, sub as u8) {
                    Some(m) => Request::SetMode(m),
                    None => return result::DENIED,
                }
            }
            192 => {
                // DO_REPOSITION (MAVSDK goto): COMMAND_INT with lat/lon 1e7 in x, y and z altitude.
                let Some((frame, x, y)) = int else {
                    return result::DENIED;
                };
                if !finite(p[6]) || x == 0 && y == 0 {
                    return result::DENIED;
                }
                let (n, e, d_amsl) =
                    self.origin
                        .to_local(f64::from(x) * 1e-7, f64::from(y) * 1e-7, f64::from(p[6]));
                let d = match frame {
                    0 | 5 => d_amsl,
                    3 | 6 => v.commander().home_ned_m().map_or(0.0, |h| h.z) - f64::from(p[6]),
                    _ => return result::DENIED,
                };
                // p4 yaw in radians, as PX4's navigator reads it and MAVSDK's goto_location sends it
                // (the MAVLink spec says degrees; PX4 and its clients use radians).
                let yaw = if p[3].is_finite() {
                    Some(f64::from(p[3]))
                } else {
                    None
                };
                let speed = if p[0].is_finite() && p[0] > 0.0 {
                    Some(f64::from(p[0]))
                } else {
                    None
                };
                Request::Reposition {
                    pos_ned_m: Vec3::new(n, e, d),
                    yaw_rad: yaw,
                    speed_m_s: speed,
                }
            }
            512 => {
                if !finite(p[0]) || p[0] < 0.0 {
                    return result::DENIED;
                }
                let id = p[0] as u32;
                return if self.scheduler.knows(id) || telemetry::ON_REQUEST.contains(&id) {
                    if id == 242 && v.commander().home_ned_m().is_none() {
                        result::TEMPORARILY_REJECTED
                    } else {
                        result::ACCEPTED
                    }
                } else {
                    result::UNSUPPORTED
                };
            }
            520 => {
                return if p[0] == 1.0 {
                    result::ACCEPTED
                } else {
                    result::DENIED
                };
            }
            410 => {
                return if v.commander().home_ned_m().is_some() {
                    result::ACCEPTED
                } else {
                    result::TEMPORARILY_REJECTED
                };
            }
            511 => {
                if !finite(p[0]) || !finite(p[1]) || p[0] < 0.0 || p[1] < -1.0 {
                    return result::DENIED;
                }
                return if self
                    .scheduler
                    .set_interval(p[0] as u32, f64::from(p[1]), now_s)
                {
                    result::ACCEPTED
                } else {
                    result::DENIED
                };
            }
            300 | 224 => {
                // MISSION_START, DO_SET_MISSION_CURRENT (`mission_link`).
                let (r, refusal) = self.mission.command(now_s, cmd, &p, v, st, sn);
                if let Some(x) = refusal {
                    self.refused(x);
                }
                return r;
            }
            _ => return result::UNSUPPORTED,
        };
        match v.request(now_s, req, st, sn) {
            Ok(()) => result::ACCEPTED,
            Err(r) if r.is_no_op() => result::ACCEPTED,
            Err(r) => {
                self.refused(r);
                result::TEMPORARILY_REJECTED
            }
        }
    }

    fn param_set(&mut self, inb: &Inbound, p: &PARAM_SET_DATA, v: &mut Vehicle) {
        let name = char16(&p.param_id);
        let Some(index) = Params::index_of(&name) else {
            self.statustext(4, &format!("unknown parameter {name}"));
            return;
        };
        let (value, ty) = match p.param_type {
            MavParamType::MAV_PARAM_TYPE_REAL32 => (f64::from(p.param_value), ParamType::F32),
            MavParamType::MAV_PARAM_TYPE_INT32 => {
                (f64::from(p.param_value.to_bits() as i32), ParamType::I32)
            }
            _ => (f64::NAN, ParamType::F32),
        };
        match v.set_param(&name, value, ty) {
            Ok(_) => {
                if let Some(m) = param_value(v.params(), index) {
                    self.send(Dest::All, m);
                }
            }
            Err(e) => {
                self.statustext(4, &format!("{name}: {e}"));
                if let Some(m) = param_value(v.params(), index) {
                    self.send(Dest::Peer(inb.endpoint, inb.peer), m);
                }
            }
        }
    }

    fn local_setpoint(
        &self,
        s: &SET_POSITION_TARGET_LOCAL_NED_DATA,
        st: &VehicleState,
    ) -> Option<OffboardSetpoint> {
        let mask = s.type_mask.bits();
        let frame = s.coordinate_frame as u8;
        let yaw_now = firmware::so3::euler_zyx(&st.rot_frd_to_ned).z;
        // BODY_NED (8) and BODY_OFFSET_NED (9): vectors in the heading-aligned frame; positions are
        // offsets from the vehicle. LOCAL_NED (1) and LOCAL_OFFSET_NED (7, offsets from the origin).
        let rot = match frame {
            1 | 7 => Mat3::identity(),
            8 | 9 => firmware::so3::rot_from_euler_zyx(0.0, 0.0, yaw_now),
            _ => return None,
        };
        let body = frame == 8 || frame == 9;
        let use_pos = mask & 0b111 != 0b111;
        let use_vel = mask & 0b111000 != 0b111000;
        let use_acc = mask & 0b111000000 != 0b111000000;
        let use_yaw = mask & 1024 == 0;
        let use_yaw_rate = mask & 2048 == 0;
        let vec = |a: f32, b: f32, c: f32| -> Option<Vec3> {
            (finite(a) && finite(b) && finite(c))
                .then(|| rot * Vec3::new(f64::from(a), f64::from(b), f64::from(c)))
        };
        let pos = if use_pos {
            let p = vec(s.x, s.y, s.z)?;
            Some(if body { st.pos_ned_m + p } else { p })
        } else {
            None
        };
        let vel = if use_vel {
            Some(vec(s.vx, s.vy, s.vz)?)
        } else {
            None
        };
        let acc = if use_acc {
            Some(vec(s.afx, s.afy, s.afz)?)
        } else {
            None
        };
        let yaw = if use_yaw {
            finite(s.yaw).then_some(f64::from(s.yaw)).map(Some)?
        } else {
            None
        };
        let yaw_rate = if use_yaw_rate {
            finite(s.yaw_rate)
                .then_some(f64::from(s.yaw_rate))
                .map(Some)?
        } else {
            None
        };
        if pos.is_none() && vel.is_none() && acc.is_none() {
            return None;
        }
        Some(OffboardSetpoint::Local(LocalSetpoint {
            pos_ned_m: pos,
            vel_ned_m_s: vel,
            acc_ned_m_s2: acc,
            yaw_rad: yaw,
            yaw_rate_rad_s: yaw_rate,
        }))
    }

    fn global_setpoint(
        &self,
        s: &SET_POSITION_TARGET_GLOBAL_INT_DATA,
        v: &Vehicle,
    ) -> Option<OffboardSetpoint> {
        let mask = s.type_mask.bits();
        let use_pos = mask & 0b111 != 0b111;
        let use_vel = mask & 0b111000 != 0b111000;
        let pos = if use_pos {
            if !finite(s.alt) || (s.lat_int == 0 && s.lon_int == 0) {
                return None;
            }
            let (n, e, d_amsl) = self.origin.to_local(
                f64::from(s.lat_int) * 1e-7,
                f64::from(s.lon_int) * 1e-7,
                f64::from(s.alt),
            );
            let d = match s.coordinate_frame as u8 {
                0 | 5 => d_amsl,
                3 | 6 | 10 | 11 => {
                    v.commander().home_ned_m().map_or(0.0, |h| h.z) - f64::from(s.alt)
                }
                _ => return None,
            };
            Some(Vec3::new(n, e, d))
        } else {
            None
        };
        let vel = if use_vel {
            if !(finite(s.vx) && finite(s.vy) && finite(s.vz)) {
                return None;
            }
            Some(Vec3::new(f64::from(s.vx), f64::from(s.vy), f64::from(s.vz)))
        } else {
            None
        };
        let yaw = if mask & 1024 == 0 {
            finite(s.yaw).then_some(f64::from(s.yaw)).map(Some)?
        } else {
            None
        };
        if pos.is_none() && vel.is_none() {
            return None;
        }
        Some(OffboardSetpoint::Local(LocalSetpoint {
            pos_ned_m: pos,
            vel_ned_m_s: vel,
            acc_ned_m_s2: None,
            yaw_rad: yaw,
            yaw_rate_rad_s: None,
        }))
    }

    /// Queue the telemetry due at `now_s`.
    pub fn telemetry(&mut self, snap: &Snapshot) {
        let mut due = Vec::new();
        self.scheduler.due(snap.now_s, &mut due);
        for id in due {
            if let Some(m) = telemetry::build(id, snap) {
                self.send(Dest::All, m);
            }
        }
    }

    /// Mission progress (MISSION_CURRENT, MISSION_ITEM_REACHED) and mission-transfer timeouts;
    /// once per tick after the vehicle stepped.
    pub fn mission_tick(&mut self, now_s: f64, v: &mut Vehicle) {
        self.mission.tick(now_s, v, &mut self.out);
    }

    /// Queue a STATUSTEXT for a commander event.
    pub fn event(&mut self, severity: u8, text: &str) {
        self.statustext(severity, text);
    }
}

/// What the bridge needs to build replies outside the vehicle: battery, origin, type, acceleration.
pub struct SnapExtra {
    /// Battery (a copy of this tick's state).
    pub battery: crate::physics::battery::Battery,
    /// Local origin.
    pub origin: GeoOrigin,
    /// MAV_TYPE.
    pub mav_type: u8,
    /// System id.
    pub system_id: u8,
    /// Acceleration, NED.
    pub accel_ned_m_s2: [f64; 3],
}

impl SnapExtra {
    /// A telemetry snapshot.
    pub fn snapshot<'b>(
        &'b self,
        now_s: f64,
        state: &'b VehicleState,
        vehicle: &'b Vehicle,
    ) -> Snapshot<'b> {
        Snapshot {
            now_s,
            state,
            accel_ned_m_s2: self.accel_ned_m_s2,
            vehicle,
            battery: &self.battery,
            origin: &self.origin,
            mav_type: self.mav_type,
            system_id: self.system_id,
        }
    }

    fn home_amsl_m(&self, v: &Vehicle) -> f64 {
        self.origin.alt_amsl_m - v.commander().home_ned_m().map_or(0.0, |h| h.z)
    }
}

fn attitude_setpoint(s: &SET_ATTITUDE_TARGET_DATA) -> Option<OffboardSetpoint> {
    let mask = s.type_mask.bits();
    if !finite(s.thrust) || !(0.0..=1.0).contains(&s.thrust) || mask & 64 != 0 {
        return None;
    }
    let thrust = f64::from(s.thrust);
    if mask & 128 == 0 {
        let q = s.q;
        if !q.iter().all(|c| c.is_finite()) {
            return None;
        }
        let q = Quaternion::new(
            f64::from(q[0]),
            f64::from(q[1]),
            f64::from(q[2]),
            f64::from(q[3]),
        );
        if (q.norm() - 1.0).abs() > 0.1 {
            return None;
        }
        let r = UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner();
        let yaw_rate = if mask & 4 == 0 && finite(s.body_yaw_rate) {
            f64::from(s.body_yaw_rate)
        } else {
            0.0
        };
        Some(OffboardSetpoint::Attitude(AttitudeSetpoint {
            rot_frd_to_ned: r,
            yaw_rate_rad_s: yaw_rate,
            thrust,
        }))
    } else {
        let rates = [s.body_roll_rate, s.body_pitch_rate, s.body_yaw_rate];
        if rates.iter().any(|r| !r.is_finite()) {
            return None;
        }
        Some(OffboardSetpoint::Rates(RatesSetpoint {
            rate_frd_rad_s: Vec3::new(
                f64::from(rates[0]),
                f64::from(rates[1]),
                f64::from(rates[2]),
            ),
            thrust,
        }))
    }
}

fn char16(c: &mavlink::types::CharArray<16>) -> String {
    let bytes: [u8; 16] = (*c).into();
    let end = bytes.iter().position(|b| *b == 0).unwrap_or(16);
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// PARAM_VALUE for parameter `index` (INT32 values bytewise in the float, PX4 style).
pub fn param_value(params: &Params, index: usize) -> Option<MavMessage> {
    let def = Params::def(index)?;
    let value = params.get(index)?;
    let (param_value, param_type) = match def.ty {
        ParamType::F32 => (value as f32, MavParamType::MAV_PARAM_TYPE_REAL32),
        ParamType::I32 => (
            f32::from_bits(value as i32 as u32),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    };
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value,
        param_count: Params::count() as u16,
        param_index: index as u16,
        param_id: def.name.into(),
        param_type,
    }))
}
