//! Typed access to the onboard estimator's parameters (PX4's EKF2_*; feature `ekf`), in SI
//! units. Kept apart from `access` so the estimator work touches only its own file.

use super::{ParamId, Params};
use crate::Real;

impl Params {
    fn ekf(&self, id: ParamId) -> Real {
        self.real_of(id)
    }
    /// EKF2_EN: fly on the EKF estimate (true) or on the true state passed in (false).
    pub fn ekf2_en(&self) -> bool {
        self.real_of(ParamId::Ekf2En) != 0.0
    }
    /// EKF2_GYR_NOISE, rad/s, > 0.
    pub fn ekf2_gyr_noise_rad_s(&self) -> Real {
        self.ekf(ParamId::Ekf2GyrNoise)
    }
    /// EKF2_ACC_NOISE, m/s^2, > 0.
    pub fn ekf2_acc_noise_m_s2(&self) -> Real {
        self.ekf(ParamId::Ekf2AccNoise)
    }
    /// EKF2_GYR_B_NOISE, rad/s^2, >= 0.
    pub fn ekf2_gyr_b_noise(&self) -> Real {
        self.ekf(ParamId::Ekf2GyrBNoise)
    }
    /// EKF2_ACC_B_NOISE, m/s^3, >= 0.
    pub fn ekf2_acc_b_noise(&self) -> Real {
        self.ekf(ParamId::Ekf2AccBNoise)
    }
    /// EKF2_BARO_NOISE, m, > 0.
    pub fn ekf2_baro_noise_m(&self) -> Real {
        self.ekf(ParamId::Ekf2BaroNoise)
    }
    /// EKF2_BARO_GATE, standard deviations, >= 1.
    pub fn ekf2_baro_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2BaroGate)
    }
    /// EKF2_GPS_P_NOISE, m, > 0.
    pub fn ekf2_gps_p_noise_m(&self) -> Real {
        self.ekf(ParamId::Ekf2GpsPNoise)
    }
    /// EKF2_GPS_V_NOISE, m/s, > 0.
    pub fn ekf2_gps_v_noise_m_s(&self) -> Real {
        self.ekf(ParamId::Ekf2GpsVNoise)
    }
    /// EKF2_GPS_P_GATE, standard deviations, >= 1.
    pub fn ekf2_gps_p_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2GpsPGate)
    }
    /// EKF2_GPS_V_GATE, standard deviations, >= 1.
    pub fn ekf2_gps_v_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2GpsVGate)
    }
    /// EKF2_HEAD_NOISE, rad, > 0.
    pub fn ekf2_head_noise_rad(&self) -> Real {
        self.ekf(ParamId::Ekf2HeadNoise)
    }
    /// EKF2_HDG_GATE, standard deviations, >= 1.
    pub fn ekf2_hdg_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2HdgGate)
    }
    /// EKF2_RNG_NOISE, m, > 0.
    pub fn ekf2_rng_noise_m(&self) -> Real {
        self.ekf(ParamId::Ekf2RngNoise)
    }
    /// EKF2_RNG_GATE, standard deviations, >= 1.
    pub fn ekf2_rng_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2RngGate)
    }
    /// EKF2_MAG_DECL converted to rad, [-pi, pi] (east of true north positive).
    pub fn ekf2_mag_decl_rad(&self) -> Real {
        self.ekf(ParamId::Ekf2MagDecl) * (crate::so3::PI / 180.0)
    }
    /// EKF2_MAG_TYPE: 0 automatic (heading on the ground, 3-axis in the air), 1 heading, 2 3-axis.
    pub fn ekf2_mag_type(&self) -> i32 {
        self.real_of(ParamId::Ekf2MagType) as i32
    }
    /// EKF2_MAG_NOISE, gauss per axis, > 0.
    pub fn ekf2_mag_noise_gauss(&self) -> Real {
        self.ekf(ParamId::Ekf2MagNoise)
    }
    /// EKF2_MAG_GATE, standard deviations, >= 1.
    pub fn ekf2_mag_gate(&self) -> Real {
        self.ekf(ParamId::Ekf2MagGate)
    }
    /// EKF2_HGT_REF: 0 barometer, 1 GPS.
    pub fn ekf2_hgt_ref(&self) -> i32 {
        self.real_of(ParamId::Ekf2HgtRef) as i32
    }
    /// EKF2_REQ_EPH, m.
    pub fn ekf2_req_eph_m(&self) -> Real {
        self.ekf(ParamId::Ekf2ReqEph)
    }
    /// EKF2_REQ_EPV, m.
    pub fn ekf2_req_epv_m(&self) -> Real {
        self.ekf(ParamId::Ekf2ReqEpv)
    }
    /// EKF2_REQ_NSATS, satellites.
    pub fn ekf2_req_nsats(&self) -> u8 {
        self.real_of(ParamId::Ekf2ReqNsats) as u8
    }
}
