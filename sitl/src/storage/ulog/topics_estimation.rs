//! The sensor and estimator topics (issue 18): PX4's `sensor_combined`, `vehicle_gps_position`
//! (`sensor_gps` fields), `estimator_status` and `estimator_innovations`, the subset of fields
//! Octolink has values for, with PX4's names, types and units (so Flight Review and pyulog
//! scripts find them). Same conventions as [`super::topics`]. May use the standard library.

use super::topics::Topic;

/// `sensor_combined`: the last IMU sample, body FRD: rate rad/s, specific force m/s^2, its
/// interval µs.
pub static SENSOR_COMBINED: Topic = Topic {
    name: "sensor_combined",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float[3]", "gyro_rad"),
        ("uint32_t", "gyro_integral_dt"),
        ("float[3]", "accelerometer_m_s2"),
        ("uint32_t", "accelerometer_integral_dt"),
    ],
};

/// `vehicle_gps_position`: the last GPS fix (WGS84 deg, m AMSL, NED m/s, accuracy m).
pub static VEHICLE_GPS_POSITION: Topic = Topic {
    name: "vehicle_gps_position",
    fields: &[
        ("uint64_t", "timestamp"),
        ("uint64_t", "timestamp_sample"),
        ("double", "latitude_deg"),
        ("double", "longitude_deg"),
        ("double", "altitude_msl_m"),
        ("float", "eph"),
        ("float", "epv"),
        ("float", "vel_n_m_s"),
        ("float", "vel_e_m_s"),
        ("float", "vel_d_m_s"),
        ("uint8_t", "fix_type"),
        ("uint8_t", "satellites_used"),
    ],
};

/// `estimator_status`: PX4 test ratios (innovation^2 / (gate^2 variance)), accuracies m,
/// ESTIMATOR_STATUS_FLAGS bits.
pub static ESTIMATOR_STATUS: Topic = Topic {
    name: "estimator_status",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float", "vel_test_ratio"),
        ("float", "pos_test_ratio"),
        ("float", "hgt_test_ratio"),
        ("float", "mag_test_ratio"),
        ("float", "hagl_test_ratio"),
        ("float", "pos_horiz_accuracy"),
        ("float", "pos_vert_accuracy"),
        ("uint16_t", "solution_status_flags"),
        ("bool", "pre_flt_fail_innov_heading"),
    ],
};

/// `estimator_innovations`: measurement minus prediction of the last fusion of each sensor
/// (GPS NED m/s and m, baro height m, heading rad, rangefinder height m).
pub static ESTIMATOR_INNOVATIONS: Topic = Topic {
    name: "estimator_innovations",
    fields: &[
        ("uint64_t", "timestamp"),
        ("float[2]", "gps_hvel"),
        ("float", "gps_vvel"),
        ("float[2]", "gps_hpos"),
        ("float", "gps_vpos"),
        ("float", "baro_vpos"),
        ("float", "heading"),
        ("float", "hagl"),
    ],
};
