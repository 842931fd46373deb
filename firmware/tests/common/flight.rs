//! A closed loop around [`Vehicle`]: a rigid body (semi-implicit Euler at 1 kHz, exact rotation
//! update), first-order motor lag, rotors that can be killed, a constant external force, a ground
//! plane at z = 0, and ESC telemetry (the true rotor speeds) in `Sensors::rotor_speed_rad_s`.

use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::allocation::Allocator;
use firmware::commander::{Event, Request};
use firmware::params::{ParamId, Params};
use firmware::so3;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel, VehicleOutput};
use firmware::{Mat3, Real, Vec3, GRAVITY_M_S2};

/// Physics and control step, s.
pub const DT_S: Real = 1e-3;

/// The vehicle and the world around it.
pub struct Flight {
    pub v: Vehicle,
    pub s: VehicleState,
    pub t: Real,
    /// True mass, kg.
    pub mass_kg: Real,
    /// True inertia, kg m^2.
    pub inertia: Mat3,
    /// True rotor speeds, rad/s.
    pub omega: [Real; MAX_ROTORS],
    /// Motor time constant, s (0 = ideal).
    pub motor_tau_s: Real,
    /// Rotors that no longer spin (bit i = rotor i).
    pub dead: u16,
    /// Constant external force, N, NED.
    pub force_ned_n: Vec3,
    /// Report ESC telemetry (true rotor speeds).
    pub esc: bool,
    /// Events the vehicle reported, with their time.
    pub events: Vec<(Real, Event)>,
    pub last: Option<VehicleOutput>,
    /// Raw sensor samples handed to the vehicle with the next step (`Sensors::raw`).
    pub raw: firmware::sensors::SensorFrame,
    plant: Allocator,
}

/// The Iris-like default quad-X model (1.5 kg).
pub fn quad_model() -> VehicleModel {
    VehicleModel {
        airframe: Airframe::quad_x(),
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225)),
    }
}

/// An octo-X, 0.25 m arms, Iris rotors, 2.5 kg.
pub fn octo_model() -> VehicleModel {
    VehicleModel {
        airframe: Airframe::octo_x(0.25, 5.84e-6, 0.06 * 5.84e-6),
        mass_kg: 2.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.06, 0.06, 0.11)),
    }
}

/// A hexa-X (PX4 numbering), Iris rotors, 2.0 kg.
pub fn hexa_model() -> VehicleModel {
    VehicleModel {
        airframe: Airframe::hexa_x(),
        mass_kg: 2.0,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.045, 0.045, 0.085)),
    }
}

/// Default parameters with `pairs` set.
pub fn params(pairs: &[(ParamId, f64)]) -> Params {
    let mut p = Params::new();
    for (id, v) in pairs {
        p.set_id(*id, *v).unwrap();
    }
    p
}

impl Flight {
    /// On the ground at the origin, true model = nominal model, ideal motors, ESC telemetry on.
    pub fn new(model: VehicleModel, params: Params) -> Self {
        Self {
            v: Vehicle::new(model, params),
            s: VehicleState::at_rest(Vec3::zeros()),
            t: 0.0,
            mass_kg: model.mass_kg,
            inertia: model.inertia_frd_kgm2,
            omega: [0.0; MAX_ROTORS],
            motor_tau_s: 0.02,
            dead: 0,
            force_ned_n: Vec3::zeros(),
            esc: true,
            events: Vec::new(),
            last: None,
            raw: Default::default(),
            plant: Allocator::new(&model.airframe),
        }
    }

    pub fn sensors(&self) -> Sensors {
        Sensors {
            alt_above_ground_m: Some((-self.s.pos_ned_m.z).max(0.0)),
            rotor_speed_rad_s: self.esc.then_some(self.omega),
            raw: self.raw,
            ..Sensors::default()
        }
    }

    pub fn request(&mut self, req: Request) -> Result<(), firmware::commander::Refusal> {
        let sensors = self.sensors();
        self.v.request(self.t, req, &self.s, &sensors)
    }

    /// One step of control and physics.
    pub fn step(&mut self) {
        let sensors = self.sensors();
        let out = self.v.step(self.t, &self.s, &sensors);
        while let Some(e) = self.v.pop_event() {
            self.events.push((self.t, e));
        }
        let n = self.v.model().airframe.rotor_count();
        let a = if self.motor_tau_s > 0.0 {
            (DT_S / self.motor_tau_s).min(1.0)
        } else {
            1.0
        };
        for i in 0..n {
            self.omega[i] += (out.omega_cmd_rad_s[i] - self.omega[i]) * a;
            if self.dead & (1 << i) != 0 {
                self.omega[i] = 0.0;
            }
        }
        let w = self.plant.wrench_of(&self.omega);
        let r = self.s.rot_frd_to_ned;
        let f = Vec3::z() * (self.mass_kg * GRAVITY_M_S2) - r * Vec3::z() * w.thrust_n
            + self.force_ned_n;
        self.s.vel_ned_m_s += f / self.mass_kg * DT_S;
        self.s.pos_ned_m += self.s.vel_ned_m_s * DT_S;
        let om = self.s.rate_frd_rad_s;
        let j = self.inertia;
        let dw = j.try_inverse().unwrap() * (w.torque_frd_nm - om.cross(&(j * om)));
        self.s.rate_frd_rad_s += dw * DT_S;
        let om = self.s.rate_frd_rad_s;
        let angle = om.norm() * DT_S;
        if angle > 0.0 {
            self.s.rot_frd_to_ned *= so3::rot_from_axis_angle(&(om / om.norm()), angle);
        }
        // Ground plane: the vehicle rests on it (level, at rest) when pressed into it.
        if self.s.pos_ned_m.z >= 0.0 && self.s.vel_ned_m_s.z >= 0.0 {
            self.s.pos_ned_m.z = 0.0;
            self.s.vel_ned_m_s = Vec3::zeros();
            self.s.rate_frd_rad_s = Vec3::zeros();
            let yaw = so3::yaw_of(&self.s.rot_frd_to_ned);
            self.s.rot_frd_to_ned = so3::rot_from_euler_zyx(0.0, 0.0, yaw);
        }
        self.t += DT_S;
        self.last = Some(out);
    }

    /// Step for `duration_s`.
    pub fn run(&mut self, duration_s: Real) {
        let n = (duration_s / DT_S).round() as usize;
        for _ in 0..n {
            self.step();
        }
    }

    /// Step until `done` or `timeout_s`; the time it took, `None` on timeout.
    pub fn run_until(
        &mut self,
        timeout_s: Real,
        mut done: impl FnMut(&Flight) -> bool,
    ) -> Option<Real> {
        let t0 = self.t;
        while self.t - t0 < timeout_s {
            self.step();
            if done(self) {
                return Some(self.t - t0);
            }
        }
        None
    }

    /// Arm, take off to MIS_TAKEOFF_ALT (2.5 m) and settle in Hold for `settle_s`.
    pub fn takeoff(&mut self, settle_s: Real) {
        self.run(0.5);
        self.request(Request::Arm { force: false }).expect("arms");
        self.request(Request::Takeoff {
            altitude_above_home_m: None,
        })
        .expect("takes off");
        self.run_until(20.0, |f| {
            f.v.commander().mode() == firmware::commander::FlightMode::Hold
        })
        .expect("takeoff done");
        self.run(settle_s);
    }

    /// Altitude, m (-z).
    pub fn alt_m(&self) -> Real {
        -self.s.pos_ned_m.z
    }

    /// First event matching `f`, with its time.
    pub fn event(&self, f: impl Fn(&Event) -> bool) -> Option<(Real, Event)> {
        self.events.iter().copied().find(|(_, e)| f(e))
    }
}
