//! The parameter protocol (<https://mavlink.io/en/services/parameter.html>): PARAM_REQUEST_LIST,
//! PARAM_REQUEST_READ, PARAM_SET -> PARAM_VALUE.
//!
//! Values are REAL32, or INT32 bytewise in the float (PX4 style). A PARAM_SET that is accepted is
//! echoed to everyone with the new value; a refused one (unknown name: no reply; bad value or
//! type: the unchanged value to the sender) gets a STATUSTEXT. May use the bridge, the context and
//! `firmware::params`.

use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::mavlink::wire::{Dest, Inbound};
use ::mavlink::dialects::common::{
    MavMessage, MavParamType, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA, PARAM_VALUE_DATA,
};
use ::mavlink::types::CharArray;
use firmware::params::{ParamType, Params};

impl Bridge {
    pub(super) fn param_request_list(&mut self, inb: &Inbound, ctx: &LinkCtx) {
        for i in 0..Params::count() {
            if let Some(m) = param_value(ctx.vehicle.params(), i) {
                self.send(inb.reply_dest(), m);
            }
        }
    }

    pub(super) fn param_request_read(
        &mut self,
        inb: &Inbound,
        r: &PARAM_REQUEST_READ_DATA,
        ctx: &LinkCtx,
    ) {
        let idx = if r.param_index >= 0 {
            Some(r.param_index as usize)
        } else {
            Params::index_of(&char16(&r.param_id))
        };
        if let Some(m) = idx.and_then(|i| param_value(ctx.vehicle.params(), i)) {
            self.send(inb.reply_dest(), m);
        }
    }

    pub(super) fn param_set(&mut self, inb: &Inbound, p: &PARAM_SET_DATA, ctx: &mut LinkCtx) {
        let name = char16(&p.param_id);
        let Some(index) = Params::index_of(&name) else {
            self.warn(&format!("unknown parameter {name}"));
            return;
        };
        let (value, ty) = match p.param_type {
            MavParamType::MAV_PARAM_TYPE_REAL32 => (f64::from(p.param_value), ParamType::F32),
            MavParamType::MAV_PARAM_TYPE_INT32 => {
                (f64::from(p.param_value.to_bits() as i32), ParamType::I32)
            }
            _ => (f64::NAN, ParamType::F32),
        };
        match ctx.vehicle.set_param(&name, value, ty) {
            Ok(_) => {
                if let Some(m) = param_value(ctx.vehicle.params(), index) {
                    self.send(Dest::All, m);
                }
            }
            Err(e) => {
                self.warn(&format!("{name}: {e}"));
                if let Some(m) = param_value(ctx.vehicle.params(), index) {
                    self.send(inb.reply_dest(), m);
                }
            }
        }
    }
}

/// A `char[16]` parameter id as a string (up to the first NUL).
pub fn char16(c: &CharArray<16>) -> String {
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
