//! A commander plus a synthetic vehicle that tracks whatever the guidance says (perfect tracking
//! of `Track` references, idle thrust and free fall otherwise), with offboard setpoints streamed at
//! 20 Hz and manual input sent every step when set.

use super::{follow_track, DT};
use firmware::commander::{
    Commander, Context, Event, FlightMode, Guidance, ManualInput, OffboardSetpoint, Refusal,
    Request, Sensors,
};
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::{Real, Vec3, GRAVITY_M_S2};

/// The context of a `Sim` (a macro, so that it borrows only the fields it reads).
macro_rules! ctx {
    ($s:expr) => {
        Context {
            thrust_to_weight: $s.thrust,
            position_valid: $s.position_valid,
            sensors: Sensors {
                alt_above_ground_m: Some(-$s.state.pos_ned_m.z),
                battery_remaining: $s.battery,
                gcs_heartbeat_s: $s.gcs_heartbeat_s,
                mission_valid: $s.mission_valid,
                rotor_speed_rad_s: None,
                raw: Default::default(),
            },
            geofence: fence_status(&$s.params, $s.c.home_ned_m(), &$s.state),
            ..Context::new(&$s.state, &$s.params)
        }
    };
}

/// GF_MAX_* (no zones), as the vehicle evaluates it each step.
#[cfg(feature = "geofence")]
pub fn fence_status(
    p: &Params,
    home_ned_m: Option<Vec3>,
    s: &VehicleState,
) -> firmware::geofence::FenceStatus {
    firmware::geofence::Geofence::new().status(p, home_ned_m, &s.pos_ned_m, &s.vel_ned_m_s)
}

/// No breach: the core without the fence (feature `geofence` off).
#[cfg(not(feature = "geofence"))]
pub fn fence_status(
    _: &Params,
    _: Option<Vec3>,
    _: &VehicleState,
) -> firmware::geofence::FenceStatus {
    firmware::geofence::FenceStatus::default()
}

/// A commander plus a synthetic vehicle that tracks whatever the guidance says.
pub struct Sim {
    pub c: Commander,
    pub params: Params,
    pub state: VehicleState,
    /// Commanded thrust / weight of the last step (fed back as `ctx.thrust_to_weight`).
    pub thrust: Real,
    pub t: Real,
    /// Every event with the time it was popped.
    pub log: Vec<(Real, Event)>,
    pub last: Guidance,
    /// Offboard setpoint streamed at 20 Hz while `Some`.
    pub offboard: Option<OffboardSetpoint>,
    pub last_offboard_s: Real,
    /// Manual input sent every step while `Some`.
    pub manual: Option<ManualInput>,
    pub battery: Option<Real>,
    pub position_valid: bool,
    pub mission_valid: bool,
    pub gcs_heartbeat_s: Option<Real>,
}

impl Sim {
    pub fn new() -> Self {
        Self::with_params(Params::new())
    }

    pub fn with_params(params: Params) -> Self {
        let mut s = Sim {
            c: Commander::new(),
            params,
            state: VehicleState::at_rest(Vec3::zeros()),
            thrust: 0.0,
            t: 0.0,
            log: Vec::new(),
            last: Guidance::Idle,
            offboard: None,
            last_offboard_s: -1e9,
            manual: None,
            battery: None,
            position_valid: true,
            mission_valid: false,
            gcs_heartbeat_s: None,
        };
        s.step();
        s
    }

    pub fn ctx(&self) -> Context<'_> {
        ctx!(self)
    }

    pub fn request(&mut self, req: Request) -> Result<(), Refusal> {
        let ctx = ctx!(self);
        let r = self.c.request(self.t, req, &ctx);
        self.drain();
        r
    }

    /// A request that must be refused with `want` and leave the commander exactly as it was.
    pub fn refused(&mut self, req: Request, want: Refusal) {
        let before = self.c.clone();
        let ctx = ctx!(self);
        assert_eq!(self.c.request(self.t, req, &ctx), Err(want), "{req:?}");
        assert_eq!(self.c, before, "refused {req:?} changed the commander");
    }

    pub fn drain(&mut self) {
        while let Some(e) = self.c.pop_event() {
            self.log.push((self.t, e));
        }
    }

    pub fn step(&mut self) {
        if let Some(sp) = self.offboard {
            if self.t - self.last_offboard_s >= 0.05 - 1e-6 {
                self.c.set_offboard_setpoint(self.t, sp).unwrap();
                self.last_offboard_s = self.t;
            }
        }
        if let Some(m) = self.manual {
            self.c.set_manual_input(self.t, m).unwrap();
        }
        let ctx = ctx!(self);
        let g = self.c.update(self.t, &ctx);
        self.drain();
        self.plant(&g);
        self.last = g;
        self.t += DT;
    }

    /// Perfect tracking of the guidance, with a ground plane at z = 0.
    pub fn plant(&mut self, g: &Guidance) {
        let s = &mut self.state;
        match g {
            Guidance::Track(f) => self.thrust = follow_track(s, f),
            Guidance::Offboard(OffboardSetpoint::Local(l)) => {
                if let Some(p) = l.pos_ned_m {
                    s.pos_ned_m = p;
                }
                s.vel_ned_m_s = l.vel_ned_m_s.unwrap_or(Vec3::zeros());
                if let Some(v) = l.vel_ned_m_s.filter(|_| l.pos_ned_m.is_none()) {
                    s.pos_ned_m += v * DT;
                }
                self.thrust = 1.0;
            }
            Guidance::Idle | Guidance::SpoolIdle => {
                self.thrust = if matches!(g, Guidance::Idle) {
                    0.0
                } else {
                    0.05
                };
                if s.pos_ned_m.z < 0.0 {
                    // Falling.
                    s.vel_ned_m_s.z += GRAVITY_M_S2 * DT;
                    s.pos_ned_m += s.vel_ned_m_s * DT;
                }
                if s.pos_ned_m.z >= 0.0 {
                    s.pos_ned_m.z = 0.0;
                    s.vel_ned_m_s = Vec3::zeros();
                }
            }
            Guidance::Attitude(_) | Guidance::Offboard(_) => {}
        }
    }

    pub fn run(&mut self, seconds: Real) {
        let n = (seconds / DT).round() as usize;
        for _ in 0..n {
            self.step();
        }
    }

    /// Step until `pred` holds (checked after each step); returns the time it first held.
    pub fn run_until(&mut self, max_s: Real, mut pred: impl FnMut(&Sim) -> bool) -> Option<Real> {
        let end = self.t + max_s;
        while self.t < end {
            self.step();
            if pred(self) {
                return Some(self.t - DT);
            }
        }
        None
    }

    pub fn events(&self) -> Vec<Event> {
        self.log.iter().map(|(_, e)| *e).collect()
    }

    pub fn event_time(&self, want: Event) -> Option<Real> {
        self.log.iter().find(|(_, e)| *e == want).map(|(t, _)| *t)
    }

    pub fn alt(&self) -> Real {
        -self.state.pos_ned_m.z
    }

    pub fn track(&self) -> firmware::trajectory::FlatOutput {
        match self.last {
            Guidance::Track(f) => f,
            other => panic!("expected Track, got {other:?}"),
        }
    }

    /// Arm and take off to MIS_TAKEOFF_ALT; returns when in Hold.
    pub fn take_off(&mut self) {
        self.request(Request::Arm { force: false }).unwrap();
        self.step();
        self.request(Request::Takeoff {
            altitude_above_home_m: None,
        })
        .unwrap();
        self.run_until(15.0, |s| s.c.mode() == FlightMode::Hold)
            .expect("takeoff completes");
        self.run(5.0);
    }
}

pub fn mode_changed(from: FlightMode, to: FlightMode) -> Event {
    Event::ModeChanged {
        from,
        to,
        failsafe: false,
    }
}
