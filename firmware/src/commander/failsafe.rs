//! Failsafes: offboard, manual control, position and data link loss, battery, geofence; the
//! latched conditions and the action in effect ([`FailsafeState`]); "most severe action wins".

use super::events::Event;
use super::inputs::Context;
use super::modes::FlightMode;
use super::Commander;
use crate::Real;

/// What a failsafe does (PX4's failsafe actions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum FailsafeAction {
    None,
    Hold,
    PosCtl,
    AltCtl,
    Manual,
    Rtl,
    Land,
    Terminate,
}

impl FailsafeAction {
    /// Severity, PX4's failsafe order: none < Position < Altitude < Stabilized < Hold < Return <
    /// Land < Terminate.
    pub(super) fn severity(self) -> u8 {
        match self {
            FailsafeAction::None => 0,
            FailsafeAction::PosCtl => 1,
            FailsafeAction::AltCtl => 2,
            FailsafeAction::Manual => 3,
            FailsafeAction::Hold => 4,
            FailsafeAction::Rtl => 5,
            FailsafeAction::Land => 6,
            FailsafeAction::Terminate => 7,
        }
    }
}

/// Latched failsafe conditions (each reports its event once per occurrence) and the failsafe
/// action in effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct FailsafeState {
    /// The action in effect (`None`: no failsafe, or the user took over with a request).
    pub(super) action: Option<FailsafeAction>,
    /// Manual control lost in a manual mode (cleared by fresh input).
    pub(super) manual_lost: bool,
    /// GCS heartbeat older than COM_DL_LOSS_T.
    pub(super) dl_lost: bool,
    /// Battery at or below BAT_LOW_THR (cleared 5 % above it).
    pub(super) bat_low: bool,
    /// Battery at or below BAT_CRIT_THR.
    pub(super) bat_crit: bool,
    /// Battery at or below BAT_EMERGEN_THR.
    pub(super) bat_emerg: bool,
    /// Outside the fence zones or GF_MAX_HOR_DIST / GF_MAX_VER_DIST (maybe predicted).
    pub(super) gf_breach: bool,
}

impl FailsafeState {
    /// No failsafe, nothing latched (a `const`: `Commander::new`).
    pub(super) const NEW: Self = Self {
        action: None,
        manual_lost: false,
        dl_lost: false,
        bat_low: false,
        bat_crit: false,
        bat_emerg: false,
        gf_breach: false,
    };
}

impl Default for FailsafeState {
    fn default() -> Self {
        Self::NEW
    }
}

impl Commander {
    pub(super) fn failsafes(&mut self, now_s: Real, ctx: &Context) {
        let p = ctx.params;
        let in_air = self.armed && !self.land.landed();

        // Offboard loss.
        if self.mode == FlightMode::Offboard && self.offboard_fresh(now_s, p).is_none() {
            if self.armed {
                self.events.push(Event::OffboardLost);
                let action = match p.com_obl_rc_act() {
                    0 => FailsafeAction::PosCtl,
                    1 => FailsafeAction::AltCtl,
                    2 => FailsafeAction::Manual,
                    3 => FailsafeAction::Rtl,
                    4 => FailsafeAction::Land,
                    6 | 7 => FailsafeAction::Terminate,
                    _ => FailsafeAction::Hold,
                };
                self.apply(action, now_s, ctx);
            } else {
                // Disarmed: quietly fall back to Hold (no failsafe).
                self.set_mode(FlightMode::Hold, None, ctx);
            }
        }

        // Manual control loss in manual modes.
        let manual_ok = self.manual_fresh(now_s, p).is_some();
        if manual_ok {
            self.failsafe.manual_lost = false;
        } else if self.armed && self.mode.uses_manual_input() && !self.failsafe.manual_lost {
            self.failsafe.manual_lost = true;
            self.events.push(Event::ManualControlLost);
            let action = Self::nav_action(p.nav_rcl_act());
            self.apply(action, now_s, ctx);
        }

        // Position estimate loss.
        if self.armed && !ctx.position_valid && self.mode.needs_position() {
            self.events.push(Event::PositionLost);
            // PX4 failsafe.cpp: Position mode per COM_POSCTL_NAVL (0 Altitude, 1 Land), the
            // auto modes Land (on the height estimate: baro, or GPS height if the baro fails).
            let action = if self.mode == FlightMode::PosCtl && p.com_posctl_navl() == 0 {
                FailsafeAction::AltCtl
            } else {
                FailsafeAction::Land
            };
            self.apply(action, now_s, ctx);
        }

        // Data link loss.
        if let Some(t) = ctx.sensors.gcs_heartbeat_s {
            let lost = now_s - t > p.com_dl_loss_t_s();
            if lost && !self.failsafe.dl_lost {
                self.failsafe.dl_lost = true;
                self.events.push(Event::DataLinkLost);
                if in_air {
                    self.apply(Self::nav_action(p.nav_dll_act()), now_s, ctx);
                }
            } else if !lost && self.failsafe.dl_lost {
                self.failsafe.dl_lost = false;
                self.events.push(Event::DataLinkRegained);
            }
        }

        // Battery.
        if let Some(b) = ctx.sensors.battery_remaining.filter(|b| b.is_finite()) {
            if b > p.bat_low_thr() + 0.05 {
                self.failsafe.bat_low = false;
                self.failsafe.bat_crit = false;
                self.failsafe.bat_emerg = false;
            }
            if b <= p.bat_low_thr() && !self.failsafe.bat_low {
                self.failsafe.bat_low = true;
                self.events.push(Event::BatteryLow);
            }
            let act = p.com_low_bat_act();
            if b <= p.bat_crit_thr() && !self.failsafe.bat_crit {
                self.failsafe.bat_crit = true;
                self.events.push(Event::BatteryCritical);
                if in_air {
                    let a = match act {
                        1 | 3 => FailsafeAction::Rtl,
                        2 => FailsafeAction::Land,
                        _ => FailsafeAction::None,
                    };
                    self.apply(a, now_s, ctx);
                }
            }
            if b <= p.bat_emergen_thr() && !self.failsafe.bat_emerg {
                self.failsafe.bat_emerg = true;
                self.events.push(Event::BatteryEmergency);
                if in_air && act != 0 {
                    self.apply(FailsafeAction::Land, now_s, ctx);
                }
            }
        }

        // Geofence: zones, GF_PREDICT and GF_MAX_* (crate::geofence evaluates them).
        {
            let breach = ctx.geofence.breached;
            if !breach {
                self.failsafe.gf_breach = false;
            } else if in_air && !self.failsafe.gf_breach {
                self.failsafe.gf_breach = true;
                self.events.push(Event::GeofenceBreach);
                let a = match p.gf_action() {
                    2 => FailsafeAction::Hold,
                    3 => FailsafeAction::Rtl,
                    4 => FailsafeAction::Terminate,
                    5 => FailsafeAction::Land,
                    _ => FailsafeAction::None,
                };
                self.apply(a, now_s, ctx);
            }
        }
    }

    /// NAV_RCL_ACT / NAV_DLL_ACT values: 1 Hold, 2 Return, 3 Land, 5 Terminate, 6 Lockdown.
    pub(super) fn nav_action(v: i32) -> FailsafeAction {
        match v {
            1 => FailsafeAction::Hold,
            2 => FailsafeAction::Rtl,
            3 => FailsafeAction::Land,
            5 | 6 => FailsafeAction::Terminate,
            _ => FailsafeAction::None,
        }
    }

    pub(super) fn apply(&mut self, action: FailsafeAction, now_s: Real, ctx: &Context) {
        let manual_ok = self.manual_fresh(now_s, ctx.params).is_some();
        let mut a = action;
        // Fall back to what can run: manual modes need input, Hold and Return a position.
        if matches!(
            a,
            FailsafeAction::PosCtl | FailsafeAction::AltCtl | FailsafeAction::Manual
        ) && !manual_ok
        {
            a = FailsafeAction::Hold;
        }
        if a == FailsafeAction::PosCtl && !ctx.position_valid {
            a = FailsafeAction::AltCtl;
        }
        if a == FailsafeAction::Rtl && (self.home.is_none() || !ctx.position_valid) {
            a = FailsafeAction::Land;
        }
        if a == FailsafeAction::Hold && !ctx.position_valid {
            a = FailsafeAction::Land;
        }
        // Most severe action wins: while a failsafe action is in effect, a milder one is not
        // applied (its event is still reported).
        if self
            .failsafe
            .action
            .is_some_and(|current| a.severity() < current.severity())
        {
            return;
        }
        let mode = match a {
            FailsafeAction::None => return,
            FailsafeAction::Terminate => {
                // PX4: flight termination is latched until reboot.
                if self.armed {
                    self.terminate(ctx);
                }
                return;
            }
            FailsafeAction::Hold => FlightMode::Hold,
            FailsafeAction::PosCtl => FlightMode::PosCtl,
            FailsafeAction::AltCtl => FlightMode::AltCtl,
            FailsafeAction::Manual => FlightMode::Stabilized,
            FailsafeAction::Rtl => FlightMode::Rtl,
            FailsafeAction::Land => FlightMode::Land,
        };
        if mode == self.mode {
            if mode == FlightMode::Hold {
                // Stop where the vehicle is (e.g. a reposition towards a geofence).
                self.on_enter(mode, ctx);
            }
            self.failsafe.action = Some(a);
        } else {
            self.set_mode(mode, Some(a), ctx);
        }
    }
}
