//! Momentum-based estimator of the external wrench, of order r (seed Ex. 4, eq. 28-36 and 42-46;
//! after the generalized-momentum observers of De Luca et al. and Ruggiero et al. for UAVs).
//!
//! # Model (seed eq. 17, 28)
//! Position in the world frame NED, attitude as ZYX angles eta ([`crate::control::rpy`]):
//!
//! ```text
//!   m p_ddot      = m g e3 - u_T R_b e3 + f_e                      (f_e: N, NED)
//!   M eta_ddot    = -C eta_dot + Q^T tau_b + tau_e                 (tau_e: N m, generalized)
//!   q = [m p_dot; M(eta) eta_dot]                                  (eq. 28)
//!   q_dot = [m g e3 - u_T R_b e3; C^T eta_dot + Q^T tau_b] + [f_e; tau_e]
//! ```
//!
//! (the second line of `q_dot` uses `M_dot = C + C^T`, see [`crate::control::rpy::coriolis_matrix`]).
//! The estimate obeys `[f_e_hat; tau_e_hat] = G(s) [f_e; tau_e]` with, per component,
//! `G_i(s) = c_0 / (s^r + c_{r-1} s^{r-1} + ... + c_0)` (eq. 29). Here all r poles are at -p
//! (eq. 31-33): `G_i(s) = p^r / (s + p)^r`, unit static gain, no overshoot for a step.
//!
//! # Recursion (eq. 34-36, Euler discretisation of eq. 42-44 at the sample time T_s)
//! ```text
//!   gamma_1(k+1) = gamma_1(k) + k_1 (q(k+1) - q(k) - T_s w_hat(k) - T_s b(k))
//!   gamma_i(k+1) = gamma_i(k) + k_i T_s (gamma_{i-1}(k) - w_hat(k)),   i = 2..r
//!   w_hat(k+1)   = gamma_r(k+1)
//!   b(k) = [m g e3 - u_T(k) R_b(k) e3; C^T(eta(k), eta_dot(k)) eta_dot(k) + Q^T(eta(k)) tau_b(k)]
//! ```
//! with the gains of eq. 30, `prod_{i=j+1}^{r} k_i = c_j`. For `(s + p)^r`,
//! `c_j = binom(r, j) p^(r-j)` and the seed's MATLAB recursion gives the closed form
//! `k_i = p i / (r - i + 1)` (computed without forming p^r, which overflows f64 for r = 130,
//! p = 500). [`gains_from_coefficients`] is the seed's recursion itself, kept for the tests.
//!
//! For a constant wrench the discrete step response is exactly
//! `P(Binomial(k, p T_s) >= r)`, which tends to the continuous `P(Poisson(p t) >= r)` =
//! `1 - exp(-p t) sum_{i<r} (p t)^i / i!` as `T_s -> 0` (see the tests and `docs/estimator.md`).
//!
//! # Inputs
//! The *produced* wrench (after allocation saturation, or measured rotor speeds), not the
//! commanded one; the nominal mass and inertia; the measured velocity, eta and eta_dot. The
//! estimate therefore contains every mismatch between the nominal model and the vehicle: a mass
//! error shows up as `f_z = (m_true - m) g` (NED), and [`WrenchEstimate::mass_kg`] gives
//! `m + f_z / g` (seed eq. 39-41).
//!
//! # Start and gaps
//! As in the seed, the estimator starts from rest: `q(0) = 0` and `gamma_i(0) = 0`, so it must be
//! started with the vehicle at rest (on the ground). [`MomentumEstimator::start_in_flight`]
//! instead takes the current momentum as the starting point. When no measurement can be formed
//! (the RPY singularity), call [`MomentumEstimator::hold`]: the estimate is held and the next
//! [`MomentumEstimator::update`] re-synchronises the momentum instead of integrating across the
//! gap.
//!
//! No heap: the state is `[Vec6; N]` for a const-generic maximum order `N` (default
//! [`MAX_ORDER`] = 150, 7.2 kB in f64); one update costs O(r) 6-vector operations.

use crate::control::rpy::{EtaTrig, RpyError, RpyState};
use crate::state::{VehicleState, Wrench};
use crate::{Mat3, Real, Vec3, GRAVITY_M_S2};
use nalgebra::SVector;

mod gains;

pub use gains::{gains_all_poles_at, gains_from_coefficients};

/// Largest order the default [`MomentumEstimator`] holds (the seed's sweep goes to r = 130).
pub const MAX_ORDER: usize = 150;

/// A 6-vector [force (N, NED); generalized torque (N m)] or [linear momentum (kg m/s, NED);
/// generalized angular momentum (kg m^2/s)].
pub type Vec6 = SVector<Real, 6>;

/// Configuration of the estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorParams {
    /// Nominal mass m, kg, > 0 (the controller's, not the true one).
    pub mass_kg: Real,
    /// Nominal inertia I_b about the centre of mass, body FRD, kg m^2, symmetric positive definite.
    pub inertia_frd_kgm2: Mat3,
    /// Order r, 1..=N.
    pub order: usize,
    /// Pole magnitude p, rad/s, > 0: all r poles of G_i(s) at -p.
    pub pole_rad_s: Real,
    /// Sample time T_s, s, > 0, with p T_s < 2 (else the discrete recursion is unstable).
    pub dt_s: Real,
}

/// A configuration the estimator refuses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorError {
    /// `order` is 0 or above the capacity `max`.
    Order {
        /// The requested order.
        order: usize,
        /// The capacity N of this estimator type.
        max: usize,
    },
    /// `pole_rad_s` is not a positive finite number, or p T_s >= 2.
    Pole,
    /// `dt_s` is not a positive finite number.
    SampleTime,
    /// `mass_kg` is not a positive finite number.
    Mass,
    /// The inertia has a non-finite or non-positive diagonal entry.
    Inertia,
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EstimatorError::Order { order, max } => {
                write!(f, "estimator order must be in 1..={max}, got {order}")
            }
            EstimatorError::Pole => write!(
                f,
                "estimator pole must be > 0 and below 2 / sample time (discrete stability)"
            ),
            EstimatorError::SampleTime => write!(f, "estimator sample time must be > 0"),
            EstimatorError::Mass => write!(f, "estimator nominal mass must be > 0"),
            EstimatorError::Inertia => write!(f, "estimator nominal inertia must be positive"),
        }
    }
}

/// What the estimator needs from the sensors at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MomentumMeasurement {
    /// Velocity of the centre of mass, world NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// eta_dot, rad/s.
    pub eta_dot_rad_s: Vec3,
    /// sin and cos of eta = [roll, pitch, yaw] (ZYX), formed once per sample; every matrix of the
    /// sample (R, Q, M, C) is built from them ([`EtaTrig`]), and the angles themselves are not
    /// needed ([`Self::eta_rad`] forms them on demand).
    pub trig: EtaTrig,
}

impl MomentumMeasurement {
    /// From velocity (m/s NED), eta (rad) and eta_dot (rad/s); the sines and cosines from eta.
    pub fn new(vel_ned_m_s: Vec3, eta_rad: Vec3, eta_dot_rad_s: Vec3) -> Self {
        Self {
            vel_ned_m_s,
            eta_dot_rad_s,
            trig: EtaTrig::of_angles(&eta_rad),
        }
    }

    /// eta = [roll, pitch, yaw] (ZYX), rad, each in (-pi, pi], from [`Self::trig`] (three atan2:
    /// for logs and tests, not the per-sample path).
    pub fn eta_rad(&self) -> Vec3 {
        self.trig.angles_of_pairs()
    }

    /// From a vehicle state (eta from R_b, eta_dot = Q^-1 w_b); an error at the RPY singularity
    /// or on non-finite input.
    pub fn from_state(state: &VehicleState) -> Result<Self, RpyError> {
        if !state.vel_ned_m_s.iter().all(|x| x.is_finite()) {
            return Err(RpyError::NonFinite);
        }
        let (trig, eta_dot) = RpyState::trig_and_rates(state)?;
        Ok(Self {
            vel_ned_m_s: state.vel_ned_m_s,
            eta_dot_rad_s: eta_dot,
            trig,
        })
    }

    fn is_finite(&self) -> bool {
        self.vel_ned_m_s
            .iter()
            .chain(self.eta_dot_rad_s.iter())
            .all(|x| x.is_finite())
            && self.trig.is_finite()
    }
}

/// The estimated external wrench [f_e_hat; tau_e_hat] (seed eq. 38).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WrenchEstimate {
    /// f_e_hat: external force, world NED, N (includes model errors, e.g. (m_true - m) g e3).
    pub force_ned_n: Vec3,
    /// tau_e_hat: external generalized torque conjugate to eta = [roll, pitch, yaw], N m
    /// (seed eq. 17). A body torque tau_b appears here as Q(eta)^T tau_b.
    pub torque_rpy_nm: Vec3,
}

impl WrenchEstimate {
    /// No force, no torque (the `Default`, as a `const`).
    pub const ZERO: Self = Self {
        force_ned_n: crate::const_zeros(),
        torque_rpy_nm: crate::const_zeros(),
    };

    /// The true mass implied by the vertical force (seed eq. 39-41): `m + f_z / g`, kg, with
    /// `mass_nominal_kg` = m the estimator's nominal mass. NED: a lighter vehicle than nominal
    /// (too much thrust) gives f_z < 0, e.g. f_z = -2.45 N for 1.25 kg against 1.5 kg.
    pub fn mass_kg(&self, mass_nominal_kg: Real) -> Real {
        mass_nominal_kg + self.force_ned_n.z / GRAVITY_M_S2
    }

    /// tau_e_hat as a body torque (FRD, N m): `Q^-T tau_e_hat` at attitude `eta_rad`
    /// (what the geometric controller subtracts). An error at the RPY singularity.
    pub fn torque_frd_nm(&self, eta_rad: &Vec3) -> Result<Vec3, RpyError> {
        crate::control::rpy::body_torque_from_generalized(eta_rad, &self.torque_rpy_nm)
    }

    /// [`Self::torque_frd_nm`] at the attitude of `meas` (its sines and cosines: no trigonometry).
    pub fn torque_frd_nm_at(&self, meas: &MomentumMeasurement) -> Result<Vec3, RpyError> {
        if !self.torque_rpy_nm.iter().all(|x| x.is_finite()) {
            return Err(RpyError::NonFinite);
        }
        let q_inv = crate::control::rpy::q_inverse_trig(&meas.trig)?;
        Ok(q_inv.transpose() * self.torque_rpy_nm)
    }

    /// [f; tau] as a 6-vector.
    pub fn as_vec6(&self) -> Vec6 {
        Vec6::new(
            self.force_ned_n.x,
            self.force_ned_n.y,
            self.force_ned_n.z,
            self.torque_rpy_nm.x,
            self.torque_rpy_nm.y,
            self.torque_rpy_nm.z,
        )
    }

    fn from_vec6(v: &Vec6) -> Self {
        Self {
            force_ned_n: Vec3::new(v[0], v[1], v[2]),
            torque_rpy_nm: Vec3::new(v[3], v[4], v[5]),
        }
    }
}

/// The r-th order momentum-based estimator (see the module documentation), for orders up to `N`.
#[derive(Clone, Debug)]
pub struct MomentumEstimator<const N: usize = MAX_ORDER> {
    params: EstimatorParams,
    gains: [Real; N],
    gamma: [Vec6; N],
    q_prev: Vec6,
    prev: Option<MomentumMeasurement>,
    resync: bool,
}

impl<const N: usize> MomentumEstimator<N> {
    /// An estimator at rest (q = 0, gamma_i = 0, estimate 0), or why `params` cannot be used.
    pub fn new(params: EstimatorParams) -> Result<Self, EstimatorError> {
        if params.order == 0 || params.order > N {
            return Err(EstimatorError::Order {
                order: params.order,
                max: N,
            });
        }
        if !(params.dt_s.is_finite() && params.dt_s > 0.0) {
            return Err(EstimatorError::SampleTime);
        }
        if !(params.pole_rad_s.is_finite()
            && params.pole_rad_s > 0.0
            && params.pole_rad_s * params.dt_s < 2.0)
        {
            return Err(EstimatorError::Pole);
        }
        if !(params.mass_kg.is_finite() && params.mass_kg > 0.0) {
            return Err(EstimatorError::Mass);
        }
        let j = &params.inertia_frd_kgm2;
        if !j.iter().all(|x| x.is_finite()) || (0..3).any(|i| j[(i, i)] <= 0.0) {
            return Err(EstimatorError::Inertia);
        }
        let mut gains = [0.0; N];
        gains_all_poles_at(params.pole_rad_s, &mut gains[..params.order]);
        Ok(Self {
            params,
            gains,
            gamma: [Vec6::zeros(); N],
            q_prev: Vec6::zeros(),
            prev: None,
            resync: false,
        })
    }

    /// The configuration.
    pub fn params(&self) -> &EstimatorParams {
        &self.params
    }

    /// Gains k_1..k_r, 1/s.
    pub fn gains(&self) -> &[Real] {
        self.gains.get(..self.params.order).unwrap_or(&[])
    }

    /// Back to rest: q = 0, every gamma_i = 0, estimate 0.
    pub fn reset(&mut self) {
        self.gamma = [Vec6::zeros(); N];
        self.q_prev = Vec6::zeros();
        self.prev = None;
        self.resync = false;
    }

    /// Restart from a known estimate (a change of order or pole in flight): every gamma_i set to
    /// `estimate` (the recursion's steady state for a constant wrench, so the output continues
    /// without a jump), and the next [`Self::update`] takes its momentum as q(k) ([`Self::hold`]).
    pub fn preload(&mut self, estimate: &WrenchEstimate) {
        let v = estimate.as_vec6();
        if v.iter().all(|x| x.is_finite()) {
            for g in self.gamma.iter_mut().take(self.params.order) {
                *g = v;
            }
        }
        self.hold();
    }

    /// New sample time T_s, s (the flight vehicle measures its period); refused, unchanged, if not
    /// positive and finite or if p T_s >= 2.
    pub fn set_dt_s(&mut self, dt_s: Real) -> Result<(), EstimatorError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(EstimatorError::SampleTime);
        }
        if self.params.pole_rad_s * dt_s >= 2.0 {
            return Err(EstimatorError::Pole);
        }
        self.params.dt_s = dt_s;
        Ok(())
    }

    /// Start (or restart) with the vehicle already moving: the momentum of `meas` becomes q(0)
    /// instead of the seed's q(0) = 0; the gamma_i (and so the estimate) are kept.
    pub fn start_in_flight(&mut self, meas: &MomentumMeasurement) {
        self.q_prev = self.momentum(meas);
        self.prev = Some(*meas);
        self.resync = false;
    }

    /// No measurement this sample (e.g. the RPY singularity): keep the estimate; the next
    /// [`Self::update`] takes its momentum as the new q(k) without integrating across the gap.
    pub fn hold(&mut self) {
        self.prev = None;
        self.resync = true;
    }

    /// Generalized momentum q = [m p_dot; M(eta) eta_dot] (seed eq. 28, 34) with the nominal
    /// mass and inertia: [kg m/s (NED); kg m^2/s].
    pub fn momentum(&self, meas: &MomentumMeasurement) -> Vec6 {
        let lin = meas.vel_ned_m_s * self.params.mass_kg;
        // M eta_dot = Q^T (I_b (Q eta_dot)): two matrix-vector products instead of M itself.
        let q = meas.trig.q();
        let ang = q.tr_mul(&(self.params.inertia_frd_kgm2 * (q * meas.eta_dot_rad_s)));
        Vec6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// The model part of q_dot at one sample, b = [m g e3 - u_T R_b e3; C^T eta_dot + Q^T tau_b]
    /// (seed eq. 35), for the wrench `applied` (u_T N, tau_b N m FRD).
    pub fn model_rate(&self, meas: &MomentumMeasurement, applied: &Wrench) -> Vec6 {
        let p = &self.params;
        let t = &meas.trig;
        let lin = Vec3::z() * (p.mass_kg * GRAVITY_M_S2) - t.body_z_ned() * applied.thrust_n;
        // C^T eta_dot with C = Q^T I Q_dot - Q^T S(I w) Q, w = Q eta_dot (rpy::coriolis_matrix):
        // C^T eta_dot = Q_dot^T (I w) + Q^T ((I w) x w), matrix-vector products only.
        let q = t.q();
        let w = q * meas.eta_dot_rad_s;
        let iw = p.inertia_frd_kgm2 * w;
        let ct_eta_dot = t.q_dot(&meas.eta_dot_rad_s).tr_mul(&iw) + q.tr_mul(&iw.cross(&w));
        let ang = ct_eta_dot + q.tr_mul(&applied.torque_frd_nm);
        Vec6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// One sample: `meas` is the measurement at time k, `applied` the wrench the rotors produced
    /// from the previous sample to this one (ignored on the first call). Returns the estimate at
    /// k. A non-finite input is refused ([`RpyError::NonFinite`]) and treated as [`Self::hold`].
    pub fn update(
        &mut self,
        meas: &MomentumMeasurement,
        applied: &Wrench,
    ) -> Result<WrenchEstimate, RpyError> {
        let applied_ok =
            applied.thrust_n.is_finite() && applied.torque_frd_nm.iter().all(|x| x.is_finite());
        if !meas.is_finite() || (self.prev.is_some() && !applied_ok) {
            self.hold();
            return Err(RpyError::NonFinite);
        }
        let q = self.momentum(meas);
        match (self.resync, self.prev) {
            (true, _) => {
                // First sample after a gap: its momentum becomes q(k), nothing is integrated.
                self.resync = false;
                self.q_prev = q;
            }
            (false, Some(prev)) => {
                let ts = self.params.dt_s;
                let b = self.model_rate(&prev, applied);
                // 1 <= order <= N (checked by `new`); slices and `get` keep this free of
                // bounds checks (no panic path, docs/embedded.md).
                let r = self.params.order.min(N);
                let (gamma, gains) = (&mut self.gamma[..r], &self.gains[..r]);
                let est = gamma.last().copied().unwrap_or_else(Vec6::zeros);
                // Descending, so that gamma_{i-1} is still the value at k (seed eq. 36).
                for i in (1..r).rev() {
                    if let (Some(&lower), Some(&k_i)) = (gamma.get(i - 1), gains.get(i)) {
                        if let Some(g) = gamma.get_mut(i) {
                            *g += (lower - est) * (k_i * ts);
                        }
                    }
                }
                if let (Some(g), Some(&k_1)) = (gamma.first_mut(), gains.first()) {
                    *g += (q - self.q_prev - est * ts - b * ts) * k_1;
                }
                self.q_prev = q;
            }
            // First sample after `new`/`reset`: q(0) stays 0 (the seed's start from rest).
            (false, None) => {}
        }
        self.prev = Some(*meas);
        Ok(self.estimate())
    }

    /// The current estimate (gamma_r).
    pub fn estimate(&self) -> WrenchEstimate {
        self.params
            .order
            .checked_sub(1)
            .and_then(|i| self.gamma.get(i))
            .map(WrenchEstimate::from_vec6)
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests;
