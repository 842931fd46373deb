//! Item conversion: MISSION_ITEM / MISSION_ITEM_INT <-> the stored [`RawItem`] (INT form, exactly
//! as uploaded) and -> the executor's [`ItemInput`] (frame semantics, lat/lon to local NED), and
//! the CRC-32 of a mission (PX4's opaque_id).
//!
//! Coordinates: global frames carry lat/lon (1e-7 deg in *_INT messages, whatever the frame
//! number; deg in MISSION_ITEM), converted to the local NED frame about the vehicle's origin
//! (`geo`); AMSL altitudes (frames 0, 5) become local z; relative altitudes (3, 6) stay "above
//! home" for the executor to resolve. LOCAL_NED (1) items carry metres (x 1e-4 m in *_INT).
//! lat = lon = 0 means "no horizontal position". May use `geo`, `firmware::mission` and the
//! `mavlink` crate's message types.

// MISSION_ITEM is deprecated in MAVLink but older ground stations still send it.
#![allow(deprecated)]

use crate::mavlink::geo::GeoOrigin;
use ::mavlink::dialects::common::{MavFrame, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA};
use firmware::mission::{ItemError, ItemFrame, ItemInput};

/// MAV_FRAME numbers of the frames items use.
pub(super) mod frame {
    /// GLOBAL (AMSL, deg in MISSION_ITEM).
    pub const GLOBAL: u8 = 0;
    /// LOCAL_NED, m.
    pub const LOCAL_NED: u8 = 1;
    /// MISSION (no coordinates).
    pub const MISSION: u8 = 2;
    /// GLOBAL_RELATIVE_ALT (above home).
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    /// GLOBAL_INT (AMSL).
    pub const GLOBAL_INT: u8 = 5;
    /// GLOBAL_RELATIVE_ALT_INT (above home).
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;
}

/// One stored item, in MISSION_ITEM_INT form, exactly as uploaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawItem {
    /// MAV_FRAME.
    pub frame: u8,
    /// MAV_CMD.
    pub command: u16,
    /// The uploader's current flag.
    pub current: u8,
    /// Autocontinue flag.
    pub autocontinue: u8,
    /// param1..param4.
    pub params: [f32; 4],
    /// x (lat 1e-7 deg, local x 1e-4 m, or param5).
    pub x: i32,
    /// y (lon 1e-7 deg, local y 1e-4 m, or param6).
    pub y: i32,
    /// z (param7).
    pub z: f32,
}

/// Horizontal part of an item as received.
#[derive(Clone, Copy, Debug)]
pub enum Xy {
    /// MISSION_ITEM_INT: lat/lon 1e-7 deg or local 1e-4 m.
    Int(i32, i32),
    /// MISSION_ITEM: deg or m.
    Float(f32, f32),
}

impl RawItem {
    /// A MISSION_ITEM_INT as stored, with its horizontal part.
    pub fn from_item_int(i: &MISSION_ITEM_INT_DATA) -> (Self, Xy) {
        let raw = RawItem {
            frame: i.frame as u8,
            command: i.command as u16,
            current: i.current,
            autocontinue: i.autocontinue,
            params: [i.param1, i.param2, i.param3, i.param4],
            x: i.x,
            y: i.y,
            z: i.z,
        };
        (raw, Xy::Int(i.x, i.y))
    }

    /// A MISSION_ITEM stored in INT form: degrees -> 1e-7 deg for global frames, m -> 1e-4 m
    /// local; with its horizontal part as received.
    pub fn from_item(i: &MISSION_ITEM_DATA) -> (Self, Xy) {
        let frame = i.frame as u8;
        let scale = match frame {
            frame::GLOBAL
            | frame::GLOBAL_RELATIVE_ALT
            | frame::GLOBAL_INT
            | frame::GLOBAL_RELATIVE_ALT_INT => 1e7,
            frame::LOCAL_NED => 1e4,
            _ => 1.0,
        };
        let to_int = |v: f32| {
            let s = (f64::from(v) * scale).round();
            if s.is_finite() {
                s.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
            } else {
                0
            }
        };
        let raw = RawItem {
            frame,
            command: i.command as u16,
            current: i.current,
            autocontinue: i.autocontinue,
            params: [i.param1, i.param2, i.param3, i.param4],
            x: to_int(i.x),
            y: to_int(i.y),
            z: i.z,
        };
        (raw, Xy::Float(i.x, i.y))
    }

    /// The float form's frame and x/y scale (MISSION_ITEM download): the *_INT frame numbers
    /// become their float twins, 1e-7 deg -> deg, 1e-4 m -> m.
    pub fn float_frame_and_scale(&self) -> (u8, f64) {
        match self.frame {
            frame::GLOBAL_INT => (frame::GLOBAL, 1e-7),
            frame::GLOBAL_RELATIVE_ALT_INT => (frame::GLOBAL_RELATIVE_ALT, 1e-7),
            frame::GLOBAL | frame::GLOBAL_RELATIVE_ALT => (self.frame, 1e-7),
            frame::LOCAL_NED => (frame::LOCAL_NED, 1e-4),
            f => (f, 1.0),
        }
    }
}

/// A MAV_FRAME number as the dialect enum (MISSION for unknown numbers).
pub fn mav_frame(frame: u8) -> MavFrame {
    num_traits::FromPrimitive::from_u8(frame).unwrap_or(MavFrame::MAV_FRAME_MISSION)
}

/// Convert a received item into the executor's input: frame semantics, lat/lon to local NED.
pub fn to_input(raw: &RawItem, xy: Xy, origin: &GeoOrigin) -> Result<ItemInput, ItemError> {
    use firmware::mission::cmd;
    let positional = cmd::has_coordinates(raw.command, f64::from(raw.params[0]));
    let raw_xy = match xy {
        Xy::Int(x, y) => [f64::from(x), f64::from(y)],
        Xy::Float(x, y) => [f64::from(x), f64::from(y)],
    };
    let mission_frame = ItemInput {
        command: raw.command,
        frame: ItemFrame::Mission,
        params: raw.params.map(f64::from),
        ne_m: Some(raw_xy),
        z: f64::from(raw.z),
        autocontinue: raw.autocontinue != 0,
    };
    if !positional {
        // No coordinates needed: the frame does not matter (QGC and MAVSDK send 2).
        return Ok(mission_frame);
    }
    match raw.frame {
        frame::LOCAL_NED => {
            let ne = match xy {
                Xy::Int(x, y) => [f64::from(x) * 1e-4, f64::from(y) * 1e-4],
                Xy::Float(x, y) => [f64::from(x), f64::from(y)],
            };
            Ok(ItemInput {
                frame: ItemFrame::Local,
                ne_m: Some(ne),
                ..mission_frame
            })
        }
        // DO_SET_HOME carries lat/lon/alt (AMSL) in param5..7 in the mission frame too
        // (MISSION_ITEM_INT: 1e-7 deg, MISSION_ITEM: deg).
        frame::MISSION if raw.command == cmd::DO_SET_HOME => to_input(
            &RawItem {
                frame: frame::GLOBAL_INT,
                ..*raw
            },
            xy,
            origin,
        ),
        frame::GLOBAL
        | frame::GLOBAL_RELATIVE_ALT
        | frame::GLOBAL_INT
        | frame::GLOBAL_RELATIVE_ALT_INT => {
            let (lat, lon) = match xy {
                Xy::Int(x, y) => (f64::from(x) * 1e-7, f64::from(y) * 1e-7),
                Xy::Float(x, y) => (f64::from(x), f64::from(y)),
            };
            if !lat.is_finite() || lat.abs() > 90.0 {
                return Err(ItemError::InvalidParam(5));
            }
            if !lon.is_finite() || lon.abs() > 180.0 {
                return Err(ItemError::InvalidParam(6));
            }
            let amsl = raw.frame == frame::GLOBAL || raw.frame == frame::GLOBAL_INT;
            let alt = f64::from(raw.z);
            let (n, e, d) = origin.to_local(lat, lon, if alt.is_finite() { alt } else { 0.0 });
            let ne = (lat != 0.0 || lon != 0.0).then_some([n, e]);
            let z = if !alt.is_finite() {
                alt
            } else if amsl {
                d
            } else {
                alt
            };
            let frame = if amsl {
                ItemFrame::Local
            } else {
                ItemFrame::AboveHome
            };
            Ok(ItemInput {
                frame,
                ne_m: ne,
                z,
                ..mission_frame
            })
        }
        frame::MISSION => Err(ItemError::UnsupportedFrame),
        _ => Err(ItemError::UnsupportedFrame),
    }
}

/// CRC-32 (IEEE 802.3, reflected, as PX4's crc32part) of `data`, continuing from `crc`.
pub fn crc32(mut crc: u32, data: &[u8]) -> u32 {
    crc = !crc;
    for b in data {
        crc ^= u32::from(*b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// The CRC-32 `prev` continued over one item's frame, command, autocontinue, params, x, y, z.
pub fn item_crc(prev: u32, it: &RawItem) -> u32 {
    let mut b = Vec::with_capacity(32);
    b.push(it.frame);
    b.extend_from_slice(&it.command.to_le_bytes());
    b.push(it.autocontinue);
    for p in it.params {
        b.extend_from_slice(&p.to_le_bytes());
    }
    b.extend_from_slice(&it.x.to_le_bytes());
    b.extend_from_slice(&it.y.to_le_bytes());
    b.extend_from_slice(&it.z.to_le_bytes());
    crc32(prev, &b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::mission::MissionItem;

    #[test]
    fn crc32_matches_the_ieee_check_value() {
        assert_eq!(crc32(0, b"123456789"), 0xCBF4_3926);
        // Incremental = one shot.
        assert_eq!(crc32(crc32(0, b"1234"), b"56789"), 0xCBF4_3926);
    }

    fn raw(frame: u8, command: u16, params: [f32; 4], z: f32) -> RawItem {
        RawItem {
            frame,
            command,
            current: 0,
            autocontinue: 1,
            params,
            x: 0,
            y: 0,
            z,
        }
    }

    #[test]
    fn conversion_of_frames() {
        let o = GeoOrigin::PX4_DEFAULT;
        let nan = f32::NAN;
        let lat = (o.lat_deg * 1e7).round() as i32 + 899; // ~10 m north
        let lon = (o.lon_deg * 1e7).round() as i32;
        let wp = |frame: u8, z: f32| raw(frame, 16, [0.0; 4], z);
        // Relative altitude: z stays above home.
        let i = to_input(
            &raw(6, 16, [0.0, 0.0, 0.0, nan], 10.0),
            Xy::Int(lat, lon),
            &o,
        )
        .unwrap();
        assert_eq!(i.frame, ItemFrame::AboveHome);
        let [n, e] = i.ne_m.unwrap();
        assert!((n - 10.0).abs() < 0.05 && e.abs() < 0.05, "{n} {e}");
        assert_eq!(i.z, 10.0);
        // AMSL: local z.
        let i = to_input(&wp(5, 500.0), Xy::Int(lat, lon), &o).unwrap();
        assert_eq!(i.frame, ItemFrame::Local);
        assert!((i.z + 12.0).abs() < 1e-6);
        // Local NED, INT: 1e-4 m.
        let i = to_input(&wp(1, -3.0), Xy::Int(50_000, -20_000), &o).unwrap();
        assert_eq!(i.ne_m, Some([5.0, -2.0]));
        // lat = lon = 0: no horizontal position; refused for a waypoint by the executor's parse.
        let i = to_input(&wp(3, 10.0), Xy::Int(0, 0), &o).unwrap();
        assert_eq!(i.ne_m, None);
        assert_eq!(MissionItem::parse(&i), Err(ItemError::InvalidParam(5)));
        // NaN coordinates.
        let e = to_input(&wp(3, 10.0), Xy::Float(nan, 8.5), &o).unwrap_err();
        assert_eq!(e, ItemError::InvalidParam(5));
        let i = to_input(&wp(6, nan), Xy::Int(lat, lon), &o).unwrap();
        assert_eq!(MissionItem::parse(&i), Err(ItemError::InvalidParam(7)));
        // Unsupported frames for positional commands; any frame for the others.
        assert_eq!(
            to_input(&wp(4, 1.0), Xy::Int(lat, lon), &o).unwrap_err(),
            ItemError::UnsupportedFrame
        );
        assert_eq!(
            to_input(&wp(2, 1.0), Xy::Int(lat, lon), &o).unwrap_err(),
            ItemError::UnsupportedFrame
        );
        assert!(to_input(&raw(6, 20, [nan; 4], 0.0), Xy::Int(0, 0), &o).is_ok());
    }

    #[test]
    fn float_items_are_stored_in_int_form() {
        let item = MISSION_ITEM_DATA {
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            x: 47.5,
            y: -8.25,
            z: 12.0,
            ..Default::default()
        };
        let (r, _) = RawItem::from_item(&item);
        assert_eq!((r.x, r.y), (475_000_000, -82_500_000));
        assert_eq!(r.float_frame_and_scale(), (3, 1e-7));
        let local = MISSION_ITEM_DATA {
            frame: MavFrame::MAV_FRAME_LOCAL_NED,
            x: 1.5,
            y: f32::NAN,
            ..Default::default()
        };
        let (r, _) = RawItem::from_item(&local);
        assert_eq!((r.x, r.y), (15_000, 0));
    }
}
