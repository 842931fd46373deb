//! A commander flown by the mission executor, with a synthetic vehicle that follows `Track`
//! references perfectly and otherwise settles at rest on the ground; item builders.

use super::{follow_track, params_with, DT};
use firmware::commander::{Commander, Context, FlightMode, Guidance, Refusal, Request, Sensors};
use firmware::mission::{
    cmd, ItemFrame, ItemInput, Mission, MissionEvent, MissionItem, MissionPlan,
};
use firmware::params::{ParamId, Params};
use firmware::state::VehicleState;
use firmware::{Real, Vec3};

/// NaN, for unused item parameters.
pub const NAN: Real = Real::NAN;

pub struct Sim {
    pub c: Commander,
    pub m: Mission,
    pub params: Params,
    pub state: VehicleState,
    pub thrust: Real,
    pub t: Real,
    /// Mission events with the time and the vehicle position when they were popped.
    pub log: Vec<(Real, MissionEvent, Vec3)>,
    pub modes: Vec<FlightMode>,
}

macro_rules! ctx {
    ($s:expr) => {
        Context {
            thrust_to_weight: $s.thrust,
            sensors: Sensors {
                alt_above_ground_m: Some(-$s.state.pos_ned_m.z),
                mission_valid: $s.m.is_valid(),
                ..Sensors::default()
            },
            ..Context::new(&$s.state, &$s.params)
        }
    };
}

impl Sim {
    pub fn new(params: Params) -> Self {
        let mut s = Sim {
            c: Commander::new(),
            m: Mission::new(),
            params,
            state: VehicleState::at_rest(Vec3::zeros()),
            thrust: 0.0,
            t: 0.0,
            log: Vec::new(),
            modes: vec![FlightMode::Hold],
        };
        s.step();
        s
    }

    pub fn request(&mut self, req: Request) -> Result<(), Refusal> {
        let ctx = ctx!(self);
        self.c.request(self.t, req, &ctx)
    }

    pub fn load(&mut self, items: &[ItemInput]) {
        let mut plan = MissionPlan::new();
        for i in items {
            plan.push(MissionItem::parse(i).expect("valid item"), i.autocontinue)
                .unwrap();
        }
        plan.validate().expect("valid mission");
        self.m.replace(&plan, 42);
        self.drain();
    }

    pub fn drain(&mut self) {
        while let Some(e) = self.m.pop_event() {
            self.log.push((self.t, e, self.state.pos_ned_m));
        }
        while self.c.pop_event().is_some() {}
        if self.modes.last() != Some(&self.c.mode()) {
            self.modes.push(self.c.mode());
        }
    }

    pub fn step(&mut self) {
        let ctx = ctx!(self);
        self.m.update(self.t, &mut self.c, &ctx);
        let g = self.c.update(self.t, &ctx);
        self.plant(&g);
        self.drain();
        self.t += DT;
    }

    /// Perfect tracking with a ground plane at z = 0 (as in the commander tests).
    pub fn plant(&mut self, g: &Guidance) {
        let s = &mut self.state;
        match g {
            Guidance::Track(f) => self.thrust = follow_track(s, f),
            _ => {
                self.thrust = 0.05;
                s.vel_ned_m_s = Vec3::zeros();
                s.pos_ned_m.z = s.pos_ned_m.z.max(0.0);
            }
        }
    }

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

    pub fn run(&mut self, seconds: Real) {
        for _ in 0..(seconds / DT).round() as usize {
            self.step();
        }
    }

    pub fn events(&self) -> Vec<MissionEvent> {
        self.log.iter().map(|(_, e, _)| *e).collect()
    }

    pub fn reached(&self) -> Vec<u16> {
        self.log
            .iter()
            .filter_map(|(_, e, _)| match e {
                MissionEvent::Reached(k) => Some(*k),
                _ => None,
            })
            .collect()
    }

    pub fn event_at(&self, want: MissionEvent) -> Option<(Real, Vec3)> {
        self.log
            .iter()
            .find(|(_, e, _)| *e == want)
            .map(|(t, _, p)| (*t, *p))
    }

    pub fn start(&mut self) {
        self.request(Request::Arm { force: false }).unwrap();
        self.request(Request::SetMode(FlightMode::Mission)).unwrap();
    }
}

pub fn item(
    command: u16,
    frame: ItemFrame,
    params: [Real; 4],
    ne: Option<[Real; 2]>,
    z: Real,
) -> ItemInput {
    ItemInput {
        command,
        frame,
        params,
        ne_m: ne,
        z,
        autocontinue: true,
    }
}

/// NAV_WAYPOINT at (n, e), `alt` m above home, as MAVSDK sends it (hold 0.5 s, radius 1 m).
pub fn wp(n: Real, e: Real, alt: Real) -> ItemInput {
    item(
        cmd::NAV_WAYPOINT,
        ItemFrame::AboveHome,
        [0.5, 1.0, 0.0, NAN],
        Some([n, e]),
        alt,
    )
}

pub fn rtl() -> ItemInput {
    item(
        cmd::NAV_RETURN_TO_LAUNCH,
        ItemFrame::Mission,
        [NAN; 4],
        Some([0.0, 0.0]),
        0.0,
    )
}

pub fn speed(v: Real) -> ItemInput {
    item(
        cmd::DO_CHANGE_SPEED,
        ItemFrame::Mission,
        [1.0, v, -1.0, 0.0],
        Some([0.0, 0.0]),
        NAN,
    )
}

pub fn jump(target: Real, repeat: Real) -> ItemInput {
    item(
        cmd::DO_JUMP,
        ItemFrame::Mission,
        [target, repeat, 0.0, 0.0],
        Some([0.0, 0.0]),
        0.0,
    )
}

/// The mission tests' parameters: RTL_RETURN_ALT 15 m, RTL_DESCEND_ALT 5 m.
pub fn params() -> Params {
    params_with(&[(ParamId::RtlReturnAlt, 15.0), (ParamId::RtlDescendAlt, 5.0)])
}
