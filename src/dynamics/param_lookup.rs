//! Reading one parameter by name with a fallback (shared by every `from_lookup`).

/// The value of `name` from `get`, or `default` when it is unset or not finite.
pub(crate) fn value_or(get: &dyn Fn(&str) -> Option<f64>, name: &str, default: f64) -> f64 {
    match get(name) {
        Some(v) if v.is_finite() => v,
        _ => default,
    }
}

/// Like [`value_or`] for a parameter stored in degrees; returns radians. `default_rad` is radians.
pub(crate) fn deg_or(get: &dyn Fn(&str) -> Option<f64>, name: &str, default_rad: f64) -> f64 {
    match get(name) {
        Some(v) if v.is_finite() => v.to_radians(),
        _ => default_rad,
    }
}
