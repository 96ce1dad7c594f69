//! Every MAVLink unit conversion (degE7, mm, cm/s, cdeg, ...) lives here and only here.

/// Degrees to degE7, rounded; saturates at the i32 range.
pub fn deg_to_e7(deg: f64) -> i32 {
    (deg * 1e7).round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

/// degE7 to degrees.
pub fn e7_to_deg(e7: i32) -> f64 {
    f64::from(e7) * 1e-7
}

/// Metres to millimetres (i32), rounded and saturated.
pub fn m_to_mm(m: f64) -> i32 {
    (m * 1000.0).round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

/// Metres per second to centimetres per second (i16), rounded and saturated.
pub fn mps_to_cmps_i16(v: f64) -> i16 {
    (v * 100.0).round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

/// Metres per second to centimetres per second (u16), rounded and saturated (speeds ≥ 0).
pub fn mps_to_cmps_u16(v: f64) -> u16 {
    (v * 100.0).round().clamp(0.0, f64::from(u16::MAX - 1)) as u16
}

/// A heading in radians to centidegrees 0..35999 (MAVLink `hdg`/`cog`).
pub fn rad_to_cdeg_heading(rad: f64) -> u16 {
    let deg = rad.to_degrees().rem_euclid(360.0);
    ((deg * 100.0).round() as u32 % 36000) as u16
}

/// A heading in radians to whole degrees 0..359 (VFR_HUD `heading`).
pub fn rad_to_deg_heading_i16(rad: f64) -> i16 {
    (rad.to_degrees().rem_euclid(360.0).round() as i16) % 360
}

/// Volts to millivolts (u16), saturated.
pub fn v_to_mv(v: f64) -> u16 {
    (v * 1000.0).round().clamp(0.0, f64::from(u16::MAX - 1)) as u16
}

/// Amperes to centiamperes (i16), saturated.
pub fn a_to_ca(a: f64) -> i16 {
    (a * 100.0).round().clamp(f64::from(i16::MIN), f64::from(i16::MAX)) as i16
}

/// Legacy MISSION_ITEM x/y (float) to the stored MISSION_ITEM_INT x/y: degrees → degE7 for
/// global frames; other frames keep the value, rounded to an integer (as PX4 does).
pub fn legacy_xy_to_int(value: f32, global: bool) -> i32 {
    if global {
        deg_to_e7(f64::from(value))
    } else if value.is_finite() {
        value.round().clamp(i32::MIN as f32, i32::MAX as f32) as i32
    } else {
        0
    }
}

/// Stored MISSION_ITEM_INT x/y back to legacy MISSION_ITEM float x/y.
pub fn int_xy_to_legacy(value: i32, global: bool) -> f32 {
    if global { e7_to_deg(value) as f32 } else { value as f32 }
}

/// Millimetres (i32) to metres.
pub fn mm_to_m(mm: i32) -> f64 {
    f64::from(mm) * 1e-3
}

/// Centimetres per second to metres per second.
pub fn cmps_to_mps(cmps: f64) -> f64 {
    cmps * 0.01
}

/// Centidegrees (a MAVLink heading) to radians.
pub fn cdeg_to_rad(cdeg: u16) -> f64 {
    (f64::from(cdeg) * 0.01).to_radians()
}

/// Whether a degE7 latitude/longitude pair is in range.
pub fn latlon_e7_in_range(lat_e7: i32, lon_e7: i32) -> bool {
    lat_e7.unsigned_abs() <= 900_000_000 && lon_e7.unsigned_abs() <= 1_800_000_000
}

/// A MANUAL_CONTROL stick axis (x, y, r: −1000..1000) as a fraction −1..1, clamped; None for
/// INT16_MAX (the axis is unused).
pub fn stick_axis(v: i16) -> Option<f64> {
    (v != i16::MAX).then(|| (f64::from(v) / 1000.0).clamp(-1.0, 1.0))
}

/// MANUAL_CONTROL z (the throttle, 0..1000 as MAVSDK and QGroundControl send it; 500 is
/// centred) as a fraction 0..1, clamped; None for INT16_MAX (unused).
pub fn stick_throttle(v: i16) -> Option<f64> {
    (v != i16::MAX).then(|| (f64::from(v) / 1000.0).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_and_saturate() {
        assert_eq!(deg_to_e7(47.397_742_1), 473_977_421);
        assert!((e7_to_deg(473_977_421) - 47.397_742_1).abs() < 1e-9);
        assert_eq!(m_to_mm(1.2345), 1235);
        assert_eq!(mps_to_cmps_i16(1e9), i16::MAX);
        assert_eq!(rad_to_cdeg_heading(-std::f64::consts::FRAC_PI_2), 27000);
        assert_eq!(rad_to_deg_heading_i16(std::f64::consts::PI * 2.0 - 1e-9), 0);
        assert_eq!(legacy_xy_to_int(8.5, true), 85_000_000);
        assert_eq!(legacy_xy_to_int(12.0, false), 12);
        assert_eq!(legacy_xy_to_int(f32::NAN, false), 0);
        assert!(latlon_e7_in_range(900_000_000, -1_800_000_000));
        assert!(!latlon_e7_in_range(900_000_001, 0));
    }
}
