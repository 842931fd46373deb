//! Shared harness of the fuzz targets: turn fuzzer bytes into CRC-valid MAVLink frames and feed
//! them, decoded by the transport's own decoder, to a [`Bridge`] in a [`LinkCtx`] (as the bridge's
//! unit tests do, no sockets).
//!
//! Input format (a sequence of records, until the bytes run out):
//! `[id_lo, id_hi, len, flags, payload[len]...]`. `id` is the message id when the target takes it
//! (every id of the dialect, or for the mission target the MISSION_* ids), else an index into
//! those ids; `len` is the payload length (MAVLink 2 may
//! truncate, and the fuzzer may also send longer payloads); `flags`: bit 7 = MAVLink 1 frame,
//! bits 0-3 = time step before the message (x 50 ms), bit 4 = step the flight software, the
//! mission protocol and the telemetry after it, bit 5 = the vehicle flies at 10 m instead of
//! resting on the ground, bit 6 = the sender is another system (sys 42) instead of the GCS.

use firmware::airframe::Airframe;
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, VehicleModel};
use firmware::{Mat3, Vec3};
use mavlink::dialects::common::MavMessage;
use mavlink::{MavHeader, Message};
use sitl::mavlink::bridge::Bridge;
use sitl::mavlink::context::{LinkCtx, SnapExtra};
use sitl::mavlink::geo::GeoOrigin;
use sitl::mavlink::transport::decode_datagram;
use sitl::mavlink::wire::Inbound;
use sitl::physics::battery::Battery;
use sitl::physics::core::CoreVehicle;
pub use sitl::physics::core::Scalar;
use std::sync::OnceLock;

/// Every message id of the common dialect the `mavlink` crate knows, ascending.
pub fn all_ids() -> &'static [u32] {
    static IDS: OnceLock<Vec<u32>> = OnceLock::new();
    IDS.get_or_init(|| {
        (0..=u32::from(u16::MAX))
            .filter(|id| MavMessage::default_message_from_id(*id).is_some())
            .collect()
    })
}

/// The ids of MAVLink FTP and log download: FILE_TRANSFER_PROTOCOL, LOG_REQUEST_LIST,
/// LOG_REQUEST_DATA, LOG_ERASE, LOG_REQUEST_END.
pub const FILE_IDS: &[u32] = &[110, 117, 119, 121, 122];

/// The ids of the mission protocol (MISSION_*), plus COMMAND_LONG (MISSION_START and friends).
pub const MISSION_IDS: &[u32] = &[37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 51, 73, 76];

/// One MAVLink frame (v2, or v1 when `v1`) with a valid checksum for message `id`.
pub fn frame(v1: bool, seq: u8, sys: u8, comp: u8, id: u32, payload: &[u8]) -> Vec<u8> {
    let len = payload.len().min(255);
    let mut f = if v1 {
        vec![0xFE, len as u8, seq, sys, comp, id as u8]
    } else {
        let [a, b, c, _] = id.to_le_bytes();
        vec![0xFD, len as u8, 0, 0, seq, sys, comp, a, b, c]
    };
    f.extend_from_slice(&payload[..len]);
    let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(id));
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

/// A bridge and a vehicle, on the ground at the origin or in the air.
pub struct Rig {
    bridge: Bridge,
    vehicle: CoreVehicle,
    extra: SnapExtra,
    now_s: f64,
    seq: u8,
}

impl Default for Rig {
    fn default() -> Self {
        Self::new()
    }
}

impl Rig {
    /// The rig the bridge's unit tests use: quad X, 1.5 kg, system id 1.
    pub fn new() -> Self {
        Self::with_core(Scalar::F64)
    }

    /// The quad X model of [`Rig::new`].
    fn model() -> VehicleModel {
        VehicleModel {
            airframe: Airframe::quad_x(),
            mass_kg: 1.5,
            inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225)),
        }
    }

    /// The same rig flying the controller core `core` (`octolink sitl --core`, docs/scalar.md).
    pub fn with_core(core: Scalar) -> Self {
        let origin = GeoOrigin::PX4_DEFAULT;
        // Harness set-up, not fuzzed input: the quad X is full rank in both cores.
        let vehicle = CoreVehicle::new(core, Self::model(), Params::new())
            .expect("the quad X airframe is accepted by both cores");
        Self {
            bridge: Bridge::new(1, origin),
            vehicle,
            extra: SnapExtra {
                battery: Battery::default(),
                origin,
                mav_type: 2,
                system_id: 1,
                accel_ned_m_s2: [0.0; 3],
                ftp: false,
                omega_cmd_rad_s: [0.0; firmware::airframe::MAX_ROTORS],
                raw: firmware::sensors::SensorFrame::default(),
                gps_last_s: None,
            },
            now_s: 1.0,
            seq: 0,
        }
    }

    /// The rig with its bridge serving data dir `dir` (FTP root, `log/`), FTP quota
    /// `quota_bytes`.
    pub fn with_data_dir(dir: &std::path::Path, quota_bytes: u64) -> Self {
        let mut r = Self::new();
        r.bridge.set_data_dir(dir);
        r.bridge.ftp.quota_bytes = quota_bytes;
        r
    }

    /// Run the records of `data` (see the crate doc), picking ids from `ids`.
    pub fn run(&mut self, data: &[u8], ids: &[u32]) {
        let mut rest = data;
        while rest.len() >= 4 {
            let raw = u16::from_le_bytes([rest[0], rest[1]]);
            let id = if ids.contains(&u32::from(raw)) {
                u32::from(raw)
            } else {
                ids[usize::from(raw) % ids.len()]
            };
            let len = usize::from(rest[2]).min(rest.len() - 4);
            let flags = rest[3];
            let payload = &rest[4..4 + len];
            rest = &rest[4 + len..];
            let v1 = flags & 0x80 != 0 && id <= 255;
            let sys = if flags & 0x40 != 0 { 42 } else { 255 };
            self.now_s += f64::from(flags & 0x0f) * 0.05;
            self.seq = self.seq.wrapping_add(1);
            let bytes = frame(v1, self.seq, sys, 190, id, payload);
            self.handle(&bytes, flags & 0x20 != 0, flags & 0x10 != 0);
        }
    }

    fn handle(&mut self, datagram: &[u8], flying: bool, step: bool) {
        let (frames, _) = decode_datagram(datagram);
        let state = if flying {
            VehicleState::at_rest(Vec3::new(0.0, 0.0, -10.0))
        } else {
            VehicleState::at_rest(Vec3::zeros())
        };
        let sensors = Sensors {
            alt_above_ground_m: Some(-state.pos_ned_m.z),
            battery_remaining: Some(1.0),
            gcs_heartbeat_s: self.bridge.gcs_heartbeat_s,
            mission_valid: false,
            rotor_speed_rad_s: None,
            raw: Default::default(),
        };
        for (header, msg) in frames {
            let inb = Inbound {
                endpoint: 0,
                peer: ([127, 0, 0, 1], 14550).into(),
                header: MavHeader { ..header },
                msg,
            };
            let mut ctx = LinkCtx {
                now_s: self.now_s,
                vehicle: &mut self.vehicle,
                state: &state,
                sensors: &sensors,
                extra: &self.extra,
                link_is_signed: false,
            };
            self.bridge.handle(&inb, &mut ctx);
        }
        if step {
            self.vehicle.step(self.now_s, &state, &sensors);
            while let Some(ev) = self.vehicle.pop_event() {
                if let Some(text) = ev.text() {
                    self.bridge.event(ev.severity(), text);
                }
            }
            self.bridge.mission_tick(self.now_s, &mut self.vehicle);
            let snap = self.extra.snapshot(self.now_s, &state, &self.vehicle);
            self.bridge.telemetry(&snap);
        }
        // Encode every reply as the transport would (the encoder is fuzzed too), then drop it.
        for out in self.bridge.out.drain(..) {
            let h = MavHeader {
                system_id: 1,
                component_id: out.component_id,
                sequence: 0,
            };
            let _ = sitl::mavlink::transport::encode(h, &out.msg);
        }
    }
}
