//! Parameter metadata: the `params/<group>.toml` format, its parsing and its validation.
//!
//! Each group file holds `[[param]]` tables with `name`, `type` (`REAL32` | `INT32`),
//! `default`, `min`, `max`, `unit` and `description`. [`parse_groups`] parses every group,
//! validates the entries (names ≤ 16 characters, upper-case PX4 style and unique across all
//! groups, finite `min ≤ default ≤ max`, integral INT32 values inside the i32 range) and returns
//! them sorted by name, which is the stable `param_index` order.
//!
//! An optional `values = [...]` lists the only values allowed (PX4's enum values: an action
//! number PX4 does not list is refused like an out-of-range value).
//!
//! When a set value takes effect ([`Apply`]) is optional per entry: `reboot_required = true`
//! (PX4's field: only after a restart), `apply = "disarmed"` (at once while disarmed on the
//! ground, else at the next disarm on the ground) or `apply = "never"` (accepted and stored for
//! ground stations, not used by the flying vehicle). Without either it applies at once.

use serde::Deserialize;

/// Longest parameter name MAVLink can carry (`param_id` is 16 bytes, not NUL-terminated at 16).
pub const MAX_NAME_LEN: usize = 16;

/// The wire type of a parameter (the `MAV_PARAM_TYPE` subset hexpilot uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
pub enum ParamType {
    /// 32-bit float, `MAV_PARAM_TYPE_REAL32` (9).
    #[serde(rename = "REAL32")]
    Real32,
    /// 32-bit signed integer, `MAV_PARAM_TYPE_INT32` (6), sent byte-wise in the float field.
    #[serde(rename = "INT32")]
    Int32,
}

impl ParamType {
    /// The `MAV_PARAM_TYPE` number used in QGroundControl `.params` files and on the wire.
    pub fn mav_type_number(self) -> u8 {
        match self {
            ParamType::Real32 => 9,
            ParamType::Int32 => 6,
        }
    }

    /// The type for a `MAV_PARAM_TYPE` number, if hexpilot uses it.
    pub fn from_mav_type_number(n: u8) -> Option<Self> {
        match n {
            9 => Some(ParamType::Real32),
            6 => Some(ParamType::Int32),
            _ => None,
        }
    }

    /// The metadata spelling: `REAL32` or `INT32`.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Real32 => "REAL32",
            ParamType::Int32 => "INT32",
        }
    }
}

impl std::fmt::Display for ParamType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// When a new value takes effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Apply {
    /// At once (a plan or upload uses it from the next one on).
    #[default]
    Now,
    /// At once while disarmed on the ground; set in flight, at the next disarm on the ground
    /// (physics and airframe: the helicopter is rebuilt with it).
    Disarmed,
    /// Only after a restart (PX4's `reboot_required`).
    Restart,
    /// Never: stored and served for ground stations, not used by the flying vehicle.
    Never,
}

impl Apply {
    /// The phrase `docs/params.md` and STATUSTEXT use.
    pub fn phrase(self) -> &'static str {
        match self {
            Apply::Now => "at once",
            Apply::Disarmed => "when disarmed on the ground",
            Apply::Restart => "after restart",
            Apply::Never => "no effect in flight",
        }
    }
}

/// One parameter's metadata. Values are f64 here; INT32 values are integral.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamMeta {
    /// Name as sent in `param_id` (≤ 16 characters).
    pub name: String,
    /// The group (metadata file stem) that declares it, e.g. `vehicle`.
    pub group: String,
    /// Wire type.
    pub ty: ParamType,
    /// Default value, in `unit`.
    pub default: f64,
    /// Smallest allowed value, in `unit`.
    pub min: f64,
    /// Largest allowed value, in `unit`.
    pub max: f64,
    /// Unit (`m`, `m/s`, ...; empty if none).
    pub unit: String,
    /// One-line description for people.
    pub description: String,
    /// When a set value takes effect.
    pub apply: Apply,
    /// The only values allowed (PX4's enum list), empty when any value in range is.
    pub values: Vec<f64>,
}

/// A metadata file that does not parse or validate. Fix the TOML file it names.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetaError {
    /// The TOML did not parse into `[[param]]` entries.
    #[error("params/{group}.toml does not parse: {message}")]
    Syntax {
        /// Group (file stem).
        group: String,
        /// Parser message (line and column included).
        message: String,
    },
    /// An entry breaks a rule.
    #[error("params/{group}.toml, parameter {name:?}: {problem}")]
    Invalid {
        /// Group (file stem).
        group: String,
        /// Offending parameter name.
        name: String,
        /// What is wrong and what to do.
        problem: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupFile {
    #[serde(default)]
    param: Vec<RawEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEntry {
    name: String,
    #[serde(rename = "type")]
    ty: ParamType,
    default: f64,
    min: f64,
    max: f64,
    unit: String,
    description: String,
    #[serde(default)]
    reboot_required: bool,
    #[serde(default)]
    apply: Option<String>,
    #[serde(default)]
    values: Vec<f64>,
}

fn apply_of(group: &str, raw: &RawEntry) -> Result<Apply, MetaError> {
    let bad = |problem: String| MetaError::Invalid {
        group: group.to_string(),
        name: raw.name.clone(),
        problem,
    };
    match (raw.reboot_required, raw.apply.as_deref()) {
        (true, None | Some("now")) => Ok(Apply::Restart),
        (true, Some(a)) => Err(bad(format!("reboot_required = true and apply = {a:?}; keep one"))),
        (false, None | Some("now")) => Ok(Apply::Now),
        (false, Some("disarmed")) => Ok(Apply::Disarmed),
        (false, Some("never")) => Ok(Apply::Never),
        (false, Some(a)) => {
            Err(bad(format!("apply = {a:?}; use \"now\", \"disarmed\" or \"never\"")))
        }
    }
}

/// Parses and validates every `(group, toml_text)` pair; returns all parameters sorted by name.
///
/// # Errors
/// The first syntax error or rule violation found, naming the file and the parameter.
pub fn parse_groups(groups: &[(&str, &str)]) -> Result<Vec<ParamMeta>, MetaError> {
    let mut all: Vec<ParamMeta> = Vec::new();
    for (group, text) in groups {
        let file: GroupFile = toml::from_str(text).map_err(|e| MetaError::Syntax {
            group: (*group).to_string(),
            message: e.message().to_string() + &span_hint(text, e.span()),
        })?;
        for raw in file.param {
            let apply = apply_of(group, &raw)?;
            let meta = ParamMeta {
                apply,
                name: raw.name,
                group: (*group).to_string(),
                ty: raw.ty,
                default: raw.default,
                min: raw.min,
                max: raw.max,
                unit: raw.unit,
                description: raw.description,
                values: raw.values,
            };
            validate(&meta)?;
            if let Some(prev) = all.iter().find(|m| m.name == meta.name) {
                return Err(invalid(
                    &meta,
                    format!("name already declared in params/{}.toml; rename one", prev.group),
                ));
            }
            all.push(meta);
        }
    }
    all.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(all)
}

fn span_hint(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    match span {
        Some(s) => {
            let line = text.get(..s.start).map_or(0, |t| t.matches('\n').count()) + 1;
            format!(" (line {line})")
        }
        None => String::new(),
    }
}

fn invalid(meta: &ParamMeta, problem: String) -> MetaError {
    MetaError::Invalid { group: meta.group.clone(), name: meta.name.clone(), problem }
}

fn validate(m: &ParamMeta) -> Result<(), MetaError> {
    let name_ok = !m.name.is_empty()
        && m.name.len() <= MAX_NAME_LEN
        && m.name.bytes().all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
    if !name_ok {
        return Err(invalid(m, "name must be 1..=16 characters of A-Z, 0-9 and _".into()));
    }
    for (what, v) in [("default", m.default), ("min", m.min), ("max", m.max)] {
        if !v.is_finite() {
            return Err(invalid(m, format!("{what} = {v} is not a finite number")));
        }
        if m.ty == ParamType::Int32 && !is_i32(v) {
            return Err(invalid(m, format!("{what} = {v} is not a 32-bit integer (type INT32)")));
        }
    }
    if m.ty == ParamType::Real32 && [m.default, m.min, m.max].iter().any(|v| v.abs() > 3.0e38) {
        return Err(invalid(m, "values must fit a 32-bit float (|v| <= 3e38)".into()));
    }
    if !(m.min <= m.default && m.default <= m.max) {
        return Err(invalid(
            m,
            format!("need min <= default <= max, got {} <= {} <= {}", m.min, m.default, m.max),
        ));
    }
    if m.description.trim().is_empty() {
        return Err(invalid(m, "description is empty; say what the parameter does".into()));
    }
    if let Some(v) = m.values.iter().find(|v| !(m.min..=m.max).contains(*v)) {
        return Err(invalid(m, format!("values lists {v}, outside min..max")));
    }
    if !m.values.is_empty() && !m.values.contains(&m.default) {
        return Err(invalid(m, format!("default {} is not in values", m.default)));
    }
    Ok(())
}

/// Whether `v` is an integer inside the i32 range.
pub fn is_i32(v: f64) -> bool {
    v.is_finite() && v.fract() == 0.0 && v >= f64::from(i32::MIN) && v <= f64::from(i32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ONE: &str = r#"
[[param]]
name = "A_B"
type = "INT32"
default = 3
min = 0
max = 10
unit = ""
description = "An integer."
"#;

    #[test]
    fn integer_toml_values_read_as_f64() {
        let metas = parse_groups(&[("g", ONE)]).expect("valid");
        assert_eq!(metas.len(), 1);
        assert_eq!(metas[0].default, 3.0);
        assert_eq!(metas[0].ty, ParamType::Int32);
    }

    #[test]
    fn duplicates_across_groups_are_refused() {
        let err = parse_groups(&[("g", ONE), ("h", ONE)]).expect_err("duplicate");
        assert!(err.to_string().contains("already declared in params/g.toml"), "{err}");
    }

    #[test]
    fn apply_flags_parse_and_conflicts_are_refused() {
        let text = ONE.replace("unit = \"\"", "unit = \"\"\nreboot_required = true");
        let metas = parse_groups(&[("g", &text)]).expect("valid");
        assert_eq!(metas[0].apply, Apply::Restart);
        assert_eq!(parse_groups(&[("g", ONE)]).expect("valid")[0].apply, Apply::Now);
        let text = ONE.replace("unit = \"\"", "unit = \"\"\napply = \"disarmed\"");
        assert_eq!(parse_groups(&[("g", &text)]).expect("valid")[0].apply, Apply::Disarmed);
        let text = ONE.replace("unit = \"\"", "unit = \"\"\napply = \"later\"");
        let err = parse_groups(&[("g", &text)]).expect_err("unknown apply");
        assert!(err.to_string().contains("apply = \"later\""), "{err}");
        let text =
            ONE.replace("unit = \"\"", "unit = \"\"\napply = \"never\"\nreboot_required = true");
        assert!(parse_groups(&[("g", &text)]).is_err());
    }

    #[test]
    fn non_integral_int32_default_is_refused() {
        let text = ONE.replace("default = 3", "default = 2.5");
        let err = parse_groups(&[("g", &text)]).expect_err("fractional");
        assert!(err.to_string().contains("not a 32-bit integer"), "{err}");
    }
}
