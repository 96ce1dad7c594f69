//! Geodetic positions and the local NED frame around home.
//!
//! `LocalFrame` maps WGS84 latitude/longitude/altitude to a local tangent plane (north, east,
//! down, metres) centred on home, using the WGS84 meridian and prime-vertical radii of
//! curvature at home. Over 20 km this is accurate to a few centimetres, which is far below a
//! honeycomb cell.

use nalgebra::Vector3;

/// WGS84 semi-major axis, m.
const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// A WGS84 position: latitude and longitude in degrees, altitude above mean sea level in metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeoPoint {
    /// Latitude, degrees, north positive.
    pub lat_deg: f64,
    /// Longitude, degrees, east positive.
    pub lon_deg: f64,
    /// Altitude above mean sea level, m.
    pub alt_amsl_m: f64,
}

impl GeoPoint {
    /// Whether latitude is in [-90, 90], longitude in [-180, 180] and all fields are finite.
    pub fn is_valid(&self) -> bool {
        self.lat_deg.is_finite()
            && self.lon_deg.is_finite()
            && self.alt_amsl_m.is_finite()
            && self.lat_deg.abs() <= 90.0
            && self.lon_deg.abs() <= 180.0
    }
}

/// The local north-east-down frame whose origin is `origin` (home).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: GeoPoint,
    /// Metres per radian of latitude at the origin.
    m_per_rad_lat: f64,
    /// Metres per radian of longitude at the origin.
    m_per_rad_lon: f64,
}

impl LocalFrame {
    /// The frame centred on `origin`.
    pub fn new(origin: GeoPoint) -> Self {
        let lat = origin.lat_deg.to_radians();
        let s2 = lat.sin() * lat.sin();
        let w = (1.0 - WGS84_E2 * s2).sqrt();
        let prime_vertical_m = WGS84_A_M / w;
        let meridian_m = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w);
        Self {
            origin,
            m_per_rad_lat: meridian_m,
            m_per_rad_lon: prime_vertical_m * lat.cos().max(1e-9),
        }
    }

    /// The origin (home).
    pub fn origin(&self) -> GeoPoint {
        self.origin
    }

    /// NED offset in metres of `p` from the origin (down = origin altitude − p altitude).
    pub fn to_ned_m(&self, p: GeoPoint) -> Vector3<f64> {
        let d_lat = (p.lat_deg - self.origin.lat_deg).to_radians();
        let mut d_lon_deg = p.lon_deg - self.origin.lon_deg;
        if d_lon_deg > 180.0 {
            d_lon_deg -= 360.0;
        } else if d_lon_deg < -180.0 {
            d_lon_deg += 360.0;
        }
        Vector3::new(
            d_lat * self.m_per_rad_lat,
            d_lon_deg.to_radians() * self.m_per_rad_lon,
            self.origin.alt_amsl_m - p.alt_amsl_m,
        )
    }

    /// The geodetic point at NED offset `ned_m` from the origin.
    pub fn to_geo(&self, ned_m: Vector3<f64>) -> GeoPoint {
        GeoPoint {
            lat_deg: self.origin.lat_deg + (ned_m.x / self.m_per_rad_lat).to_degrees(),
            lon_deg: self.origin.lon_deg + (ned_m.y / self.m_per_rad_lon).to_degrees(),
            alt_amsl_m: self.origin.alt_amsl_m - ned_m.z,
        }
    }

    /// North/east offset only (metres), ignoring altitude.
    pub fn to_ne_m(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let v = self.to_ned_m(GeoPoint { lat_deg, lon_deg, alt_amsl_m: self.origin.alt_amsl_m });
        (v.x, v.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_to_millimetres() {
        let f = LocalFrame::new(GeoPoint { lat_deg: 58.39, lon_deg: 15.57, alt_amsl_m: 90.0 });
        let v = Vector3::new(12_345.6, -7_890.1, -120.0);
        let back = f.to_ned_m(f.to_geo(v));
        assert!((back - v).norm() < 1e-6, "{back:?}");
    }

    #[test]
    fn one_degree_of_latitude_is_about_111_km() {
        let f = LocalFrame::new(GeoPoint { lat_deg: 0.0, lon_deg: 0.0, alt_amsl_m: 0.0 });
        let n = f.to_ned_m(GeoPoint { lat_deg: 1.0, lon_deg: 0.0, alt_amsl_m: 0.0 }).x;
        assert!((n - 110_574.0).abs() < 5.0, "{n}");
    }
}
