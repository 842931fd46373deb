//! Failsafe priorities: the most severe action wins, and nothing acts while disarmed.
//! Synthetic vehicle that follows the guidance perfectly (`tests/common::follow_track`).

use firmware::commander::*;
use firmware::params::{ParamId, Params};
use firmware::state::VehicleState;
use firmware::{Real, Vec3};

mod common;
use common::{follow_track, params_with as params, DT};

struct Sim {
    c: Commander,
    params: Params,
    state: VehicleState,
    thrust: Real,
    t: Real,
    battery: Option<Real>,
    gcs_heartbeat_s: Option<Real>,
    events: Vec<Event>,
}

macro_rules! ctx {
    ($s:expr) => {
        Context {
            thrust_to_weight: $s.thrust,
            sensors: Sensors {
                alt_above_ground_m: Some(-$s.state.pos_ned_m.z),
                battery_remaining: $s.battery,
                gcs_heartbeat_s: $s.gcs_heartbeat_s,
                ..Sensors::default()
            },
            geofence: common::commander_sim::fence_status(&$s.params, $s.c.home_ned_m(), &$s.state),
            ..Context::new(&$s.state, &$s.params)
        }
    };
}

impl Sim {
    fn new(params: Params) -> Self {
        let mut s = Sim {
            c: Commander::new(),
            params,
            state: VehicleState::at_rest(Vec3::zeros()),
            thrust: 0.0,
            t: 0.0,
            battery: Some(0.9),
            gcs_heartbeat_s: Some(0.0),
            events: vec![],
        };
        s.step();
        s
    }

    fn request(&mut self, req: Request) -> Result<(), Refusal> {
        let ctx = ctx!(self);
        self.c.request(self.t, req, &ctx)
    }

    fn step(&mut self) {
        let ctx = ctx!(self);
        let g = self.c.update(self.t, &ctx);
        while let Some(e) = self.c.pop_event() {
            self.events.push(e);
        }
        if let Guidance::Track(f) = g {
            self.thrust = follow_track(&mut self.state, &f);
        } else {
            // Not tracking: idle thrust, the vehicle stays where it is.
            self.thrust = 0.05;
        }
        self.t += DT;
    }

    fn run(&mut self, seconds: Real) {
        for _ in 0..(seconds / DT).round() as usize {
            self.step();
        }
    }

    /// GCS heartbeats every second while running.
    fn run_with_gcs(&mut self, seconds: Real) {
        for _ in 0..(seconds / DT).round() as usize {
            if self.t - self.gcs_heartbeat_s.unwrap_or(0.0) >= 1.0 {
                self.gcs_heartbeat_s = Some(self.t);
            }
            self.step();
        }
    }

    fn take_off(&mut self) {
        self.request(Request::Arm { force: false }).unwrap();
        self.step();
        self.request(Request::Takeoff {
            altitude_above_home_m: Some(10.0),
        })
        .unwrap();
        self.run_with_gcs(15.0);
        assert_eq!(self.c.mode(), FlightMode::Hold);
    }
}

#[test]
fn milder_action_does_not_override_a_more_severe_one() {
    // Critical battery -> Land first; then the data link is lost (NAV_DLL_ACT 1 = Hold).
    let mut s = Sim::new(params(&[
        (ParamId::ComLowBatAct, 2.0),
        (ParamId::NavDllAct, 1.0),
        (ParamId::ComDlLossT, 5.0),
    ]));
    s.take_off();
    s.battery = Some(0.06);
    s.run_with_gcs(1.0);
    assert_eq!(s.c.mode(), FlightMode::Land);
    assert!(s.c.failsafe_active());
    assert_eq!(s.c.system_status(), SystemStatus::Critical);
    // Heartbeats stop now.
    s.run(6.0);
    assert!(
        s.events.contains(&Event::DataLinkLost),
        "the loss is reported"
    );
    assert_eq!(s.c.mode(), FlightMode::Land, "Hold does not interrupt Land");
}

#[test]
fn more_severe_action_overrides_a_milder_one() {
    // Data link lost -> Hold; then the battery goes critical (COM_LOW_BAT_ACT 3 = Return).
    let mut s = Sim::new(params(&[
        (ParamId::ComLowBatAct, 3.0),
        (ParamId::NavDllAct, 1.0),
        (ParamId::ComDlLossT, 5.0),
    ]));
    s.take_off();
    s.run(6.0);
    assert!(s.events.contains(&Event::DataLinkLost));
    assert!(s.c.failsafe_active());
    assert_eq!(s.c.mode(), FlightMode::Hold);
    s.battery = Some(0.06);
    s.step();
    assert_eq!(s.c.mode(), FlightMode::Rtl, "Return beats Hold");
    // Emergency level: Land beats Return.
    s.battery = Some(0.04);
    s.step();
    assert_eq!(s.c.mode(), FlightMode::Land);
}

#[test]
#[cfg(feature = "geofence")] // GF_MAX_HOR_DIST, GF_ACTION
fn user_takeover_then_new_failsafe_applies_again() {
    let mut s = Sim::new(params(&[
        (ParamId::GfMaxHorDist, 10.0),
        (ParamId::GfAction, 3.0),
        (ParamId::ComLowBatAct, 2.0),
    ]));
    s.take_off();
    s.request(Request::Reposition {
        pos_ned_m: Vec3::new(30.0, 0.0, -10.0),
        yaw_rad: None,
        speed_m_s: None,
    })
    .unwrap();
    s.run_with_gcs(10.0);
    assert!(s.events.contains(&Event::GeofenceBreach));
    assert_eq!(s.c.mode(), FlightMode::Rtl, "GF_ACTION 3: Return");
    // The user takes over (failsafe cleared), then the battery goes critical: Land applies.
    s.request(Request::SetMode(FlightMode::Hold)).unwrap();
    assert!(!s.c.failsafe_active());
    s.battery = Some(0.06);
    s.step();
    assert_eq!(s.c.mode(), FlightMode::Land);
}

#[test]
#[cfg(feature = "geofence")] // GF_MAX_HOR_DIST, GF_ACTION
fn no_failsafe_acts_while_disarmed() {
    let mut s = Sim::new(params(&[
        (ParamId::ComLowBatAct, 2.0),
        (ParamId::NavDllAct, 3.0),
        (ParamId::ComDlLossT, 5.0),
        (ParamId::GfMaxHorDist, 1.0),
        (ParamId::GfAction, 5.0),
    ]));
    // No heartbeat for 10 s, critical battery, and (pushed by hand) outside the geofence.
    s.battery = Some(0.06);
    s.state.pos_ned_m = Vec3::new(5.0, 0.0, 0.0);
    s.run(10.0);
    assert!(s.events.contains(&Event::DataLinkLost));
    assert!(s.events.contains(&Event::BatteryCritical));
    assert_eq!(
        s.c.mode(),
        FlightMode::Hold,
        "no mode change on the ground disarmed"
    );
    assert!(!s.c.failsafe_active());
    assert_eq!(s.c.system_status(), SystemStatus::Standby);
    assert!(!s
        .events
        .iter()
        .any(|e| matches!(e, Event::ModeChanged { failsafe: true, .. })));
}
