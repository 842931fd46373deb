//! Local NED <-> WGS-84 geodetic, by the azimuthal equidistant projection about home that PX4 uses
//! (`map_projection` in PX4's `lib/geo`): exact on the sphere of radius 6371 km for bearings and
//! distances from home, well within GPS noise for the kilometres a SITL flight covers.
//!
//! Owns [`GeoOrigin`] (also the CLI's `--home`). May use the standard library only.

/// Mean Earth radius, m (PX4's CONSTANTS_RADIUS_OF_EARTH).
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// The reference point: home latitude, longitude (deg) and altitude AMSL (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    /// Latitude, deg, [-90, 90].
    pub lat_deg: f64,
    /// Longitude, deg, [-180, 180].
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_amsl_m: f64,
}

impl GeoOrigin {
    /// PX4's default SITL home (Zurich): 47.397742, 8.545594, 488 m.
    pub const PX4_DEFAULT: GeoOrigin = GeoOrigin {
        lat_deg: 47.397742,
        lon_deg: 8.545594,
        alt_amsl_m: 488.0,
    };

    /// Geodetic position (lat deg, lon deg, alt AMSL m) of local NED `(n, e, d)` metres.
    pub fn to_geodetic(&self, n_m: f64, e_m: f64, d_m: f64) -> (f64, f64, f64) {
        let (lat0, lon0) = (self.lat_deg.to_radians(), self.lon_deg.to_radians());
        let (x, y) = (n_m / EARTH_RADIUS_M, e_m / EARTH_RADIUS_M);
        let c = (x * x + y * y).sqrt();
        let (lat, lon) = if c > 0.0 {
            let (sc, cc) = c.sin_cos();
            let lat = (cc * lat0.sin() + x * sc * lat0.cos() / c).asin();
            let lon = lon0 + (y * sc).atan2(c * lat0.cos() * cc - x * lat0.sin() * sc);
            (lat, lon)
        } else {
            (lat0, lon0)
        };
        (
            lat.to_degrees(),
            wrap_180(lon.to_degrees()),
            self.alt_amsl_m - d_m,
        )
    }

    /// Local NED (n, e, d) metres of a geodetic position.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64, alt_amsl_m: f64) -> (f64, f64, f64) {
        let (lat0, lon0) = (self.lat_deg.to_radians(), self.lon_deg.to_radians());
        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
        let dlon = lon - lon0;
        let arg = (lat0.sin() * lat.sin() + lat0.cos() * lat.cos() * dlon.cos()).clamp(-1.0, 1.0);
        let c = arg.acos();
        let k = if c.abs() > 1e-12 { c / c.sin() } else { 1.0 };
        let n = k * (lat0.cos() * lat.sin() - lat0.sin() * lat.cos() * dlon.cos()) * EARTH_RADIUS_M;
        let e = k * lat.cos() * dlon.sin() * EARTH_RADIUS_M;
        (n, e, self.alt_amsl_m - alt_amsl_m)
    }
}

fn wrap_180(d: f64) -> f64 {
    let w = (d + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 {
        180.0
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_scale() {
        let o = GeoOrigin::PX4_DEFAULT;
        for (n, e, d) in [
            (0.0, 0.0, 0.0),
            (100.0, -50.0, -20.0),
            (-2500.0, 3000.0, 5.0),
        ] {
            let (lat, lon, alt) = o.to_geodetic(n, e, d);
            let (n2, e2, d2) = o.to_local(lat, lon, alt);
            assert!((n - n2).abs() < 1e-6 && (e - e2).abs() < 1e-6 && (d - d2).abs() < 1e-9);
        }
        // 1 deg of latitude is ~111.2 km on this sphere.
        let (lat, lon, _) = o.to_geodetic(111_194.9, 0.0, 0.0);
        assert!((lat - o.lat_deg - 1.0).abs() < 1e-4 && (lon - o.lon_deg).abs() < 1e-9);
        // East is +longitude.
        assert!(o.to_geodetic(0.0, 10.0, 0.0).1 > o.lon_deg);
    }
}
