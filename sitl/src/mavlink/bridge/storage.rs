//! MAV_CMD_PREFLIGHT_STORAGE (245) as PX4's Commander answers it: refused while armed
//! (TEMPORARILY_REJECTED); param1 0 = load the stored parameters (defaults, then the file, as
//! PX4's `param_load`; read here, a small file), 1 = save them now, 2 = reset every parameter to
//! its default and save (PX4 `param_reset_all`). Saving is asked of the loop
//! ([`Bridge::save_requested`]), whose saver thread writes the file: no fsync in the loop. MAV_SYS_ID keeps the instance's value through load and reset (it is the
//! vehicle's identity on the link). param1 is truncated toward zero as PX4's `(int)param1`; NaN,
//! infinite or any other value is DENIED with no change. Without a parameter file configured
//! (tests, headless) the command FAILS. The file's logic is `crate::storage::params`; decisions in
//! `docs/storage.md`. May use the bridge, the context and the storage wing.

use super::Bridge;
use crate::mavlink::context::LinkCtx;
use crate::storage::params::sitl_defaults;
use ::mavlink::dialects::common::{MavResult, MavSeverity};
use firmware::params::{ParamId, Params};

impl Bridge {
    /// PREFLIGHT_STORAGE with params `p` (p[0] = action).
    pub(super) fn preflight_storage(&mut self, p: &[f32; 7], ctx: &mut LinkCtx) -> MavResult {
        if !p[0].is_finite() {
            return MavResult::MAV_RESULT_DENIED;
        }
        let action = p[0].trunc();
        if !(0.0..=2.0).contains(&action) {
            return MavResult::MAV_RESULT_DENIED;
        }
        if ctx.vehicle.commander().armed() {
            return MavResult::MAV_RESULT_TEMPORARILY_REJECTED;
        }
        let Some(store) = self.param_store.clone() else {
            self.statustext(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "No parameter storage configured",
            );
            return MavResult::MAV_RESULT_FAILED;
        };
        let sys_id = ctx.vehicle.params().get_id(ParamId::MavSysId);
        match action as u8 {
            0 => match store.load() {
                Ok((mut loaded, _)) => {
                    let _ = loaded.set_id(ParamId::MavSysId, sys_id);
                    apply(ctx, &loaded);
                    self.statustext(MavSeverity::MAV_SEVERITY_INFO, "Settings loaded");
                    MavResult::MAV_RESULT_ACCEPTED
                }
                Err(_) => {
                    self.statustext(MavSeverity::MAV_SEVERITY_CRITICAL, "Error loading settings");
                    MavResult::MAV_RESULT_FAILED
                }
            },
            1 => {
                // The saver thread writes it (never the loop: an fsync per command would let a
                // client stretch the loop period); PX4 also answers before its worker saves.
                self.save_requested = true;
                MavResult::MAV_RESULT_ACCEPTED
            }
            _ => {
                let mut defaults = sitl_defaults();
                let _ = defaults.set_id(ParamId::MavSysId, sys_id);
                apply(ctx, &defaults);
                self.save_requested = true;
                self.statustext(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Onboard parameters reset",
                );
                MavResult::MAV_RESULT_ACCEPTED
            }
        }
    }
}

/// Make the vehicle's parameters equal `target` (through `set_param`, so gains take effect).
fn apply(ctx: &mut LinkCtx, target: &Params) {
    for i in 0..Params::count() {
        let (Some(def), Some(v)) = (Params::def(i), target.get(i)) else {
            continue;
        };
        if ctx.vehicle.params().get(i) != Some(v) {
            let _ = ctx.vehicle.set_param(def.name(), v, def.ty);
        }
    }
}
