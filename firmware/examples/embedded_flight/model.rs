//! A small rigid-body model for the embedded example, in the core's scalar: the plant the f32
//! firmware flies on the board (the SITL's full physics lives in `sitl/src/physics/`).
//!
//! Semi-implicit Euler at the control period, exact rotation update, first-order motor lag, a
//! constant horizontal wind force (so the vehicle holds position tilted) and a ground plane at
//! z = 0. Rotor thrust and torque come from the airframe's own effectiveness
//! ([`wrench_of_speeds`], as `Allocator::wrench_of`), as in `firmware/tests/common/flight.rs`.

use firmware::airframe::Effectiveness;
use firmware::airframe::MAX_ROTORS;
use firmware::allocation::wrench_of_speeds;
use firmware::fastmath::FastNorm;
#[cfg(feature = "ekf")]
use firmware::sensors::{BaroSample, GpsSample, ImuSample, MagSample, SensorFrame};
use firmware::so3;
use firmware::state::VehicleState;
use firmware::vehicle::VehicleModel;
use firmware::{Real, Vec3, GRAVITY_M_S2};

/// Motor time constant, s.
const MOTOR_TAU_S: Real = 0.02;
/// The Earth's field at the model's home, NED, gauss (as `firmware/tests/common/sensor_sim.rs`).
#[cfg(feature = "ekf")]
const MAG_NED_GAUSS: Vec3 = Vec3::new(0.21, 0.018, 0.42);

/// The simulated vehicle.
pub struct Plant {
    /// True state (the firmware reads it as its estimate).
    pub state: VehicleState,
    /// True rotor speeds, rad/s, motor order.
    pub omega_rad_s: [Real; MAX_ROTORS],
    /// Constant external force, N, NED (wind).
    pub wind_ned_n: Vec3,
    /// Acceleration of the last step, NED, m/s^2 (0 on the ground): the IMU's specific force.
    #[cfg_attr(not(feature = "ekf"), allow(dead_code))]
    accel_ned_m_s2: Vec3,
    /// Steps taken (the sensor schedule).
    #[cfg_attr(not(feature = "ekf"), allow(dead_code))]
    steps: u32,
    mass_kg: Real,
    /// Diagonal of the inertia, FRD, kg m^2 (the example's airframes are symmetric).
    inertia_diag_kgm2: Vec3,
    rotors: usize,
    /// The airframe's effectiveness G (the plant holds G, not a whole `Allocator`: ~1 kB less
    /// on the control loop's stack).
    effectiveness: Effectiveness,
}

impl Plant {
    /// At rest on the ground at the origin; true model = `model`, wind `wind_ned_n` (N, NED).
    pub fn new(model: &VehicleModel, wind_ned_n: Vec3) -> Self {
        let j = &model.inertia_frd_kgm2;
        Self {
            state: VehicleState::at_rest(Vec3::zeros()),
            omega_rad_s: [0.0; MAX_ROTORS],
            wind_ned_n,
            accel_ned_m_s2: Vec3::zeros(),
            steps: 0,
            mass_kg: model.mass_kg,
            inertia_diag_kgm2: Vec3::new(j.m11, j.m22, j.m33),
            rotors: model.airframe.rotor_count(),
            effectiveness: model.airframe.effectiveness(),
        }
    }

    /// Altitude above the ground, m (-z).
    pub fn alt_m(&self) -> Real {
        -self.state.pos_ned_m.z
    }

    /// Advance `dt_s` with the rotor commands `omega_cmd_rad_s` (rad/s, motor order).
    pub fn step(&mut self, omega_cmd_rad_s: &[Real; MAX_ROTORS], dt_s: Real) {
        let a = (dt_s / MOTOR_TAU_S).min(1.0);
        for (w, cmd) in self
            .omega_rad_s
            .iter_mut()
            .zip(omega_cmd_rad_s.iter())
            .take(self.rotors)
        {
            *w += (cmd - *w) * a;
        }
        let wrench = wrench_of_speeds(&self.effectiveness, self.rotors, &self.omega_rad_s);
        let s = &mut self.state;
        let vel_before_ned_m_s = s.vel_ned_m_s;
        let weight = Vec3::z() * (self.mass_kg * GRAVITY_M_S2);
        let f = weight - s.rot_frd_to_ned * Vec3::z() * wrench.thrust_n + self.wind_ned_n;
        self.accel_ned_m_s2 = f / self.mass_kg;
        s.vel_ned_m_s += f * (dt_s / self.mass_kg);
        s.pos_ned_m += s.vel_ned_m_s * dt_s;
        let om = s.rate_frd_rad_s;
        let j = self.inertia_diag_kgm2;
        let gyro = om.cross(&j.component_mul(&om));
        s.rate_frd_rad_s += (wrench.torque_frd_nm - gyro).component_div(&j) * dt_s;
        let om = s.rate_frd_rad_s;
        let rate = om.fast_norm();
        if rate > 0.0 {
            s.rot_frd_to_ned *= so3::rot_from_axis_angle(&(om / rate), rate * dt_s);
        }
        // Ground plane: the vehicle rests on it, level, when pressed into it.
        if s.pos_ned_m.z >= 0.0 && s.vel_ned_m_s.z >= 0.0 {
            s.pos_ned_m.z = 0.0;
            s.vel_ned_m_s = Vec3::zeros();
            s.rate_frd_rad_s = Vec3::zeros();
            // The ground's reaction stopped the vehicle within this step: the IMU feels it.
            self.accel_ned_m_s2 = -vel_before_ned_m_s / dt_s;
            let yaw = so3::yaw_of(&s.rot_frd_to_ned);
            s.rot_frd_to_ned = so3::rot_from_euler_zyx(0.0, 0.0, yaw);
        }
        self.steps = self.steps.wrapping_add(1);
    }

    /// Ideal (noise-free, bias-free, no latency) sensor samples of the present state for the
    /// onboard EKF (feature `ekf`: the example's EKF flight): IMU every step (the last step's acceleration as specific force), baro and
    /// mag at 50 Hz, GPS at 10 Hz, the schedule of `firmware/tests/common/sensor_sim.rs`.
    #[cfg(feature = "ekf")]
    pub fn sensor_frame(&self, dt_s: Real) -> SensorFrame {
        let s = &self.state;
        let to_body = s.rot_frd_to_ned.transpose();
        let k = self.steps;
        let mut f = SensorFrame {
            imu: Some(ImuSample {
                dt_s,
                gyro_frd_rad_s: s.rate_frd_rad_s,
                accel_frd_m_s2: to_body * (self.accel_ned_m_s2 - Vec3::z() * GRAVITY_M_S2),
            }),
            mag_ref_ned_gauss: Some(MAG_NED_GAUSS),
            ..SensorFrame::default()
        };
        if k.is_multiple_of(20) {
            f.baro = Some(BaroSample {
                alt_m: self.alt_m(),
            });
        }
        if k % 20 == 10 {
            f.mag = Some(MagSample {
                field_frd_gauss: to_body * MAG_NED_GAUSS,
            });
        }
        if k % 100 == 50 {
            f.gps = Some(GpsSample {
                pos_ned_m: s.pos_ned_m,
                vel_ned_m_s: s.vel_ned_m_s,
                eph_m: 0.8,
                epv_m: 1.2,
                fix_type: 3,
                satellites: 12,
                age_s: 0.0,
            });
        }
        f
    }
}
