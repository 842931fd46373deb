//! The parameter protocol (<https://mavlink.io/en/services/parameter.html>): PARAM_REQUEST_LIST,
//! PARAM_REQUEST_READ, PARAM_SET -> PARAM_VALUE.
//!
//! Values are REAL32, or INT32 bytewise in the float (PX4 style). A PARAM_SET that is accepted is
//! echoed to everyone with the new value; a refused one (unknown name: no reply; bad value or
//! type: the unchanged value to the sender) gets a STATUSTEXT.
//!
//! PARAM_REQUEST_LIST starts a paced stream to the requester ([`ParamStreams`]), as PX4's
//! `MavlinkParametersManager` does (a bounded number per iteration, never the whole list at once):
//! at most [`PARAM_STREAM_RATE_HZ`] per second and [`PARAM_STREAM_MAX_PER_TICK`] per tick, one
//! stream per requester; a repeated request restarts that requester's list from index 0 (PX4
//! resets its send index), and requesters beyond [`MAX_PARAM_STREAMS`] are ignored and counted.
//! `_HASH_CHECK` (as PX4's `MavlinkParametersManager`): every list stream starts with a PARAM_VALUE
//! `_HASH_CHECK` (param_index -1 = 65535 on the wire, type UINT32, value the bytes of
//! [`param_hash`]), and PARAM_REQUEST_READ of `_HASH_CHECK` answers it. QGroundControl compares it
//! with the hash of its cached copy and, when equal, sends PARAM_SET `_HASH_CHECK`, which stops the
//! sender's list stream (no parameter changes). Unknown parameters, as PX4: PARAM_REQUEST_READ of an
//! unknown name gets no answer; of an index out of range, an INFO STATUSTEXT
//! `[pm] unknown param ID: <index>`; PARAM_SET of an unknown name, `[pm] unknown param: <name>`.
//!
//! The list is the firmware's table then the SITL's ([`super::sim_params`]: SIM_*,
//! SYS_FAILURE_EN), one index space of [`TOTAL_PARAM_COUNT`] entries.
//!
//! May use the bridge, the context, [`super::sim_params`] and `firmware::params`.

use super::sim_params::{SimParams, SIM_PARAM_DEFS, TOTAL_PARAM_COUNT};
use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::wire::{Dest, Inbound};
use ::mavlink::dialects::common::{
    MavMessage, MavParamType, MavSeverity, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA,
    PARAM_VALUE_DATA,
};
use ::mavlink::types::CharArray;
use firmware::params::{ParamError, ParamType, Params, PARAM_COUNT};

/// STATUSTEXT (after "NAME: ") of a parameter that may change only on the ground (OCT_CTRL) set
/// in the air.
pub const REFUSED_IN_FLIGHT_TEXT: &str = "refused in flight, land or disarm first";

impl Bridge {
    pub(super) fn param_request_list(&mut self, inb: &Inbound, ctx: &LinkCtx) {
        self.param_streams.request(inb.reply_dest(), ctx.now_s);
    }

    /// Send the PARAM_VALUEs of the list streams due at `now_s` (s since boot); once per tick.
    pub(super) fn param_stream_tick(&mut self, params: &Params, now_s: f64) {
        let mut due = Vec::new();
        self.param_streams.due(now_s, &mut due);
        for (dest, i) in due {
            let m = if i == HASH_SLOT {
                Some(hash_value(params, &self.sim_params))
            } else {
                param_value(params, &self.sim_params, i)
            };
            if let Some(m) = m {
                self.send(dest, m);
            }
        }
    }

    pub(super) fn param_request_read(
        &mut self,
        inb: &Inbound,
        r: &PARAM_REQUEST_READ_DATA,
        ctx: &LinkCtx,
    ) {
        let params = ctx.vehicle.params();
        if r.param_index >= 0 {
            match param_value(params, &self.sim_params, r.param_index as usize) {
                Some(m) => self.send(inb.reply_dest(), m),
                None => self.statustext(
                    MavSeverity::MAV_SEVERITY_INFO,
                    &format!("[pm] unknown param ID: {}", r.param_index),
                ),
            }
            return;
        }
        let name = char16(&r.param_id);
        let m = if name == HASH_CHECK {
            Some(hash_value(params, &self.sim_params))
        } else {
            index_of(&name).and_then(|i| param_value(params, &self.sim_params, i))
        };
        // An unknown name: no answer, as PX4.
        if let Some(m) = m {
            self.send(inb.reply_dest(), m);
        }
    }

    pub(super) fn param_set(&mut self, inb: &Inbound, p: &PARAM_SET_DATA, ctx: &mut LinkCtx) {
        let name = char16(&p.param_id);
        if name == HASH_CHECK {
            // The client's cache is current: stop its list stream.
            self.param_streams.stop(inb.reply_dest());
            return;
        }
        let Some(index) = index_of(&name) else {
            self.statustext(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("[pm] unknown param: {name}"),
            );
            return;
        };
        let (value, ty) = match p.param_type {
            MavParamType::MAV_PARAM_TYPE_REAL32 => (f64::from(p.param_value), ParamType::F32),
            MavParamType::MAV_PARAM_TYPE_INT32 => {
                (f64::from(p.param_value.to_bits() as i32), ParamType::I32)
            }
            _ => (f64::NAN, ParamType::F32),
        };
        let result = if index < PARAM_COUNT {
            ctx.vehicle.set_param(&name, value, ty).map(|_| ())
        } else {
            self.sim_params.set(&name, value, ty).map(|_| ())
        };
        let reply = param_value(ctx.vehicle.params(), &self.sim_params, index);
        match result {
            Ok(()) => {
                if let Some(m) = reply {
                    self.send(Dest::All, m);
                }
            }
            Err(e) => {
                // STATUSTEXT holds 50 characters: the in-flight refusal says it in fewer.
                match e {
                    ParamError::RefusedInFlight => {
                        self.warn(&format!("{name}: {REFUSED_IN_FLIGHT_TEXT}"))
                    }
                    _ => self.warn(&format!("{name}: {e}")),
                }
                if let Some(m) = reply {
                    self.send(inb.reply_dest(), m);
                }
            }
        }
    }
}

/// Name of the hash PARAM_VALUE that starts a list.
pub const HASH_CHECK: &str = "_HASH_CHECK";
/// The slot [`ParamStreams::due`] yields for the `_HASH_CHECK` value (before index 0).
pub const HASH_SLOT: usize = usize::MAX;

/// CRC-32 (reflected 0xEDB88320 table) continued from `crc` without the initial and final
/// inversion, as PX4's `crc32part` and QGroundControl's `QGC::crc32`.
fn crc32_part(crc: u32, data: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new_with_initial(!crc);
    h.update(data);
    !h.finalize()
}

/// PX4's `param_hash_check`: CRC-32 over each parameter's name and its 4 value bytes (INT32 or
/// REAL32 little-endian, as PARAM_VALUE carries them), in name order (PX4's table is sorted by
/// name; QGroundControl hashes its cache in its QMap's name order), starting from 0. Covers the
/// whole list (firmware and SITL parameters).
pub fn param_hash(params: &Params, sim: &SimParams) -> u32 {
    let mut entries: Vec<(&'static str, [u8; 4])> = (0..TOTAL_PARAM_COUNT)
        .filter_map(|i| {
            let (def, v) = match i.checked_sub(PARAM_COUNT) {
                None => (Params::def(i)?, params.get(i)?),
                Some(k) => (SIM_PARAM_DEFS.get(k)?, sim.get(k)?),
            };
            let bytes = match def.ty {
                ParamType::F32 => (v as f32).to_le_bytes(),
                ParamType::I32 => (v as i32).to_le_bytes(),
            };
            Some((def.name(), bytes))
        })
        .collect();
    entries.sort_by_key(|e| e.0);
    entries.iter().fold(0u32, |crc, (name, bytes)| {
        crc32_part(crc32_part(crc, name.as_bytes()), bytes)
    })
}

/// The `_HASH_CHECK` PARAM_VALUE (index -1, UINT32, the hash's bytes in the float).
pub fn hash_value(params: &Params, sim: &SimParams) -> MavMessage {
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: f32::from_bits(param_hash(params, sim)),
        param_count: TOTAL_PARAM_COUNT as u16,
        param_index: u16::MAX,
        param_id: HASH_CHECK.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_UINT32,
    })
}

/// PARAM_VALUEs per second one list stream sends at most (PX4 over UDP: 20 per iteration of its
/// MAVLink loop).
pub const PARAM_STREAM_RATE_HZ: f64 = 2000.0;
/// PARAM_VALUEs one list stream sends per tick at most (PX4 over UDP: 20 per iteration).
pub const PARAM_STREAM_MAX_PER_TICK: usize = 20;
/// List streams running at once at most (one per requester; the peer tables hold 16 per endpoint).
pub const MAX_PARAM_STREAMS: usize = 32;

/// One requester's list in progress.
#[derive(Clone, Copy, Debug)]
struct ParamStream {
    dest: Dest,
    /// Whether `_HASH_CHECK` went out (it comes before index 0).
    hash_sent: bool,
    next: usize,
    credit: f64,
    last_s: f64,
}

/// The PARAM_REQUEST_LIST streams in progress.
#[derive(Clone, Debug)]
pub struct ParamStreams {
    streams: Vec<ParamStream>,
    /// PARAM_VALUEs the transport can take this tick (its reply lane's free room, set by the loop
    /// before each tick; PX4 likewise sends only while its TX buffer has room). Unlimited by
    /// default.
    pub room: usize,
    /// Requests refused because [`MAX_PARAM_STREAMS`] streams were running.
    pub ignored: u64,
    /// Requests that restarted a stream already running for the same requester.
    pub restarted: u64,
}

impl Default for ParamStreams {
    fn default() -> Self {
        Self {
            streams: Vec::new(),
            room: usize::MAX,
            ignored: 0,
            restarted: 0,
        }
    }
}

impl ParamStreams {
    /// A PARAM_REQUEST_LIST from `dest` at `now_s` (s): start its stream, or restart it.
    pub fn request(&mut self, dest: Dest, now_s: f64) {
        let fresh = ParamStream {
            dest,
            hash_sent: false,
            next: 0,
            credit: 1.0,
            last_s: now_s,
        };
        if let Some(s) = self.streams.iter_mut().find(|s| s.dest == dest) {
            *s = fresh;
            self.restarted += 1;
        } else if self.streams.len() < MAX_PARAM_STREAMS {
            self.streams.push(fresh);
        } else {
            self.ignored += 1;
        }
    }

    /// Stop `dest`'s stream (PARAM_SET `_HASH_CHECK`: its cache is current).
    pub fn stop(&mut self, dest: Dest) {
        self.streams.retain(|s| s.dest != dest);
    }

    /// Streams in progress.
    pub fn active(&self) -> usize {
        self.streams.len()
    }

    /// Append the (destination, parameter index) pairs due at `now_s` (s) to `out`, at most
    /// [`ParamStreams::room`] in all; each stream starts with [`HASH_SLOT`] (`_HASH_CHECK`);
    /// finished streams end.
    pub fn due(&mut self, now_s: f64, out: &mut Vec<(Dest, usize)>) {
        let count = TOTAL_PARAM_COUNT;
        let cap = PARAM_STREAM_MAX_PER_TICK as f64;
        let mut room = self.room;
        for s in self.streams.iter_mut() {
            let dt = (now_s - s.last_s).max(0.0);
            s.last_s = s.last_s.max(now_s);
            s.credit = (s.credit + dt * PARAM_STREAM_RATE_HZ).min(cap);
            if !s.hash_sent && s.credit >= 1.0 && room > 0 {
                room -= 1;
                out.push((s.dest, HASH_SLOT));
                s.hash_sent = true;
                s.credit -= 1.0;
            }
            while s.credit >= 1.0 && s.next < count && room > 0 {
                room -= 1;
                out.push((s.dest, s.next));
                s.next += 1;
                s.credit -= 1.0;
            }
        }
        self.streams.retain(|s| s.next < count);
    }
}

/// A `char[16]` parameter id as a string (up to the first NUL).
pub fn char16(c: &CharArray<16>) -> String {
    let bytes: [u8; 16] = (*c).into();
    let name = bytes.split(|b| *b == 0).next().unwrap_or(&[]);
    String::from_utf8_lossy(name).into_owned()
}

/// Index in the whole list (firmware, then SITL) of the parameter called `name`.
pub fn index_of(name: &str) -> Option<usize> {
    Params::index_of(name).or_else(|| SimParams::index_of(name).map(|i| PARAM_COUNT + i))
}

/// PARAM_VALUE for parameter `index` of the whole list (firmware `params`, then SITL `sim`;
/// INT32 values bytewise in the float, PX4 style).
pub fn param_value(params: &Params, sim: &SimParams, index: usize) -> Option<MavMessage> {
    let (def, value) = match index.checked_sub(PARAM_COUNT) {
        None => (Params::def(index)?, params.get(index)?),
        Some(k) => (SIM_PARAM_DEFS.get(k)?, sim.get(k)?),
    };
    let (param_value, param_type) = match def.ty {
        ParamType::F32 => (value as f32, MavParamType::MAV_PARAM_TYPE_REAL32),
        ParamType::I32 => (
            f32::from_bits(value as i32 as u32),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
    };
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value,
        param_count: TOTAL_PARAM_COUNT as u16,
        param_index: index as u16,
        param_id: def.name().into(),
        param_type,
    }))
}
