//! Why the estimator is not ready to arm: its own file so that a core built without the EKF
//! (feature `ekf` off) still names the type the commander's context carries (`crate::estimation`).

/// Why the estimator is not ready to arm (PX4's pre-flight failures, in PX4's order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EstimatorFail {
    /// No IMU data or tilt not aligned yet.
    MissingData,
    /// Heading not aligned (no magnetometer).
    NoHeadingReference,
    /// Heading innovations too large.
    HeadingInvalid,
    /// Horizontal velocity innovations too large.
    HorizontalVelocityUnstable,
    /// Vertical velocity innovations too large.
    VerticalVelocityUnstable,
    /// Horizontal position innovations too large.
    HorizontalPositionUnstable,
    /// Height innovations too large.
    HeightUnstable,
    /// GPS fix below 3D.
    GpsFixTooLow,
    /// Fewer satellites than EKF2_REQ_NSATS.
    GpsSatellites,
    /// GPS eph above EKF2_REQ_EPH.
    GpsHorizontalError,
    /// GPS epv above EKF2_REQ_EPV.
    GpsVerticalError,
}

impl EstimatorFail {
    /// PX4's STATUSTEXT for it.
    pub fn text(self) -> &'static str {
        match self {
            EstimatorFail::MissingData => "Preflight Fail: ekf2 missing data",
            EstimatorFail::NoHeadingReference => "Preflight Fail: no heading reference",
            EstimatorFail::HeadingInvalid => "Preflight Fail: heading estimate invalid",
            EstimatorFail::HorizontalVelocityUnstable => {
                "Preflight Fail: horizontal velocity unstable"
            }
            EstimatorFail::VerticalVelocityUnstable => "Preflight Fail: vertical velocity unstable",
            EstimatorFail::HorizontalPositionUnstable => {
                "Preflight Fail: horizontal position unstable"
            }
            EstimatorFail::HeightUnstable => "Preflight Fail: height estimate not stable",
            EstimatorFail::GpsFixTooLow => "Preflight Fail: GPS fix too low",
            EstimatorFail::GpsSatellites => "Preflight Fail: not enough GPS Satellites",
            EstimatorFail::GpsHorizontalError => {
                "Preflight Fail: GPS Horizontal Pos Error too high"
            }
            EstimatorFail::GpsVerticalError => "Preflight Fail: GPS Vertical Pos Error too high",
        }
    }

    /// PX4 blocks arming in every mode for missing data, else only in the modes that need a
    /// position (the others fly without it).
    pub fn blocks_all_modes(self) -> bool {
        self == EstimatorFail::MissingData
    }
}
