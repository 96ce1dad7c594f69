//! The parameter store: current values by name and by stable index, with validated writes.
//!
//! A write is checked against the metadata (known name, matching type, finite, integral for
//! INT32, inside `min..=max`) and is never stored when refused. REAL32 values are held as f32,
//! exactly what MAVLink carries, so an echo equals what the client sent.

use std::collections::BTreeMap;

use super::meta::{MetaError, ParamMeta, ParamType, is_i32};

/// A typed parameter value as stored and sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// A REAL32 value.
    Real32(f32),
    /// An INT32 value.
    Int32(i32),
}

impl ParamValue {
    /// The value as f64 (exact for both variants).
    pub fn as_f64(self) -> f64 {
        match self {
            ParamValue::Real32(v) => f64::from(v),
            ParamValue::Int32(v) => f64::from(v),
        }
    }

    /// The variant's type.
    pub fn ty(self) -> ParamType {
        match self {
            ParamValue::Real32(_) => ParamType::Real32,
            ParamValue::Int32(_) => ParamType::Int32,
        }
    }

    /// Text for `.params` files and messages: shortest round-trip float text, or an integer.
    pub fn to_text(self) -> String {
        match self {
            ParamValue::Real32(v) => format!("{v}"),
            ParamValue::Int32(v) => format!("{v}"),
        }
    }
}

/// A refused parameter write. The message is one line: name, value, what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No parameter has this name.
    #[error("unknown parameter {name:?}; see docs/params.md for the list")]
    Unknown {
        /// The name given.
        name: String,
    },
    /// The value's type differs from the parameter's.
    #[error("parameter {name} is {expected}, not {got}; send it as {expected}")]
    WrongType {
        /// Parameter name.
        name: String,
        /// The parameter's type.
        expected: ParamType,
        /// The type given (`REAL32`, `INT32` or the MAV_PARAM_TYPE name).
        got: String,
    },
    /// NaN or infinite.
    #[error("parameter {name}: value {value} is not a finite number")]
    NotFinite {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
    },
    /// A fractional (or out-of-i32) value for an INT32 parameter.
    #[error("parameter {name} is INT32: value {value} is not an integer")]
    NotIntegral {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
    },
    /// Not one of the values the metadata lists (an action number PX4 does not define).
    #[error("parameter {name}: value {value} is not one of {values}; pick one of those")]
    NotListed {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
        /// The allowed values, comma-separated.
        values: String,
    },
    /// Outside `min..=max`.
    #[error("parameter {name}: value {value} is out of range {min}..{max}{unit}")]
    OutOfRange {
        /// Parameter name.
        name: String,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
        /// The unit with a leading space, or empty.
        unit: String,
    },
}

/// All parameters: metadata sorted by name (index order) and current values.
#[derive(Debug, Clone)]
pub struct ParamStore {
    metas: Vec<ParamMeta>,
    values: Vec<ParamValue>,
    baseline: Vec<ParamValue>,
    by_name: BTreeMap<String, usize>,
}

/// The default value of `meta` as a typed value (metadata is validated, so it converts).
pub fn default_value(meta: &ParamMeta) -> ParamValue {
    match meta.ty {
        ParamType::Real32 => ParamValue::Real32(meta.default as f32),
        ParamType::Int32 => ParamValue::Int32(meta.default as i32),
    }
}

impl ParamStore {
    /// A store over the parameters embedded in the binary (`params::GROUPS`), at defaults.
    ///
    /// # Errors
    /// A metadata file that does not validate (a test guards the embedded files).
    pub fn from_embedded() -> Result<Self, MetaError> {
        Ok(Self::new(super::metadata()?))
    }

    /// A store over `metas` (validated, any order), every value at its default.
    pub fn new(mut metas: Vec<ParamMeta>) -> Self {
        metas.sort_by(|a, b| a.name.cmp(&b.name));
        let values: Vec<ParamValue> = metas.iter().map(default_value).collect();
        let by_name = metas.iter().enumerate().map(|(i, m)| (m.name.clone(), i)).collect();
        ParamStore { metas, baseline: values.clone(), values, by_name }
    }

    /// Number of parameters (constant; MAVLink's `param_count`).
    pub fn len(&self) -> usize {
        self.metas.len()
    }

    /// Whether there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.metas.is_empty()
    }

    /// All metadata in index order.
    pub fn metas(&self) -> &[ParamMeta] {
        &self.metas
    }

    /// The stable index of `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.by_name.get(name).copied()
    }

    /// Metadata of `name`.
    pub fn meta(&self, name: &str) -> Option<&ParamMeta> {
        self.index_of(name).map(|i| &self.metas[i])
    }

    /// Metadata and current value at `index`.
    pub fn at(&self, index: usize) -> Option<(&ParamMeta, ParamValue)> {
        Some((self.metas.get(index)?, *self.values.get(index)?))
    }

    /// Current typed value of `name`.
    pub fn get(&self, name: &str) -> Option<ParamValue> {
        self.index_of(name).map(|i| self.values[i])
    }

    /// Current value of `name` as f64 (what config `from_lookup` functions take).
    pub fn get_f64(&self, name: &str) -> Option<f64> {
        self.get(name).map(ParamValue::as_f64)
    }

    /// Current value of a REAL32 parameter.
    pub fn get_f32(&self, name: &str) -> Option<f32> {
        match self.get(name)? {
            ParamValue::Real32(v) => Some(v),
            ParamValue::Int32(_) => None,
        }
    }

    /// Current value of an INT32 parameter.
    pub fn get_i32(&self, name: &str) -> Option<i32> {
        match self.get(name)? {
            ParamValue::Int32(v) => Some(v),
            ParamValue::Real32(_) => None,
        }
    }

    /// Sets `name` from an f64, converted to the parameter's declared type.
    ///
    /// # Errors
    /// Unknown name, NaN/inf, non-integral for INT32, or outside `min..=max`; nothing stored.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let i = self.index_of(name).ok_or_else(|| ParamError::Unknown { name: name.into() })?;
        let typed = self.convert(i, value)?;
        self.set_index(i, typed)
    }

    /// Sets `name` to a typed value; the type must match the parameter's.
    ///
    /// # Errors
    /// As [`ParamStore::set`], plus [`ParamError::WrongType`]; nothing stored.
    pub fn set_value(&mut self, name: &str, value: ParamValue) -> Result<(), ParamError> {
        let i = self.index_of(name).ok_or_else(|| ParamError::Unknown { name: name.into() })?;
        self.set_index(i, value)
    }

    /// Sets the parameter at `index` to a typed value (checks as [`ParamStore::set_value`]).
    ///
    /// # Errors
    /// As [`ParamStore::set_value`]; an index out of bounds is [`ParamError::Unknown`].
    pub fn set_index(&mut self, index: usize, value: ParamValue) -> Result<(), ParamError> {
        let meta = self
            .metas
            .get(index)
            .ok_or_else(|| ParamError::Unknown { name: format!("#{index}") })?;
        check(meta, value)?;
        self.values[index] = value;
        Ok(())
    }

    fn convert(&self, index: usize, value: f64) -> Result<ParamValue, ParamError> {
        let meta = &self.metas[index];
        let name = meta.name.clone();
        if !value.is_finite() {
            return Err(ParamError::NotFinite { name, value });
        }
        match meta.ty {
            ParamType::Real32 => Ok(ParamValue::Real32(value as f32)),
            ParamType::Int32 if is_i32(value) => Ok(ParamValue::Int32(value as i32)),
            ParamType::Int32 if value.fract() == 0.0 => Err(out_of_range(meta, value)),
            ParamType::Int32 => Err(ParamError::NotIntegral { name, value }),
        }
    }

    /// Names and values that differ from the defaults, in index order.
    pub fn changed(&self) -> Vec<(String, ParamValue)> {
        self.metas
            .iter()
            .zip(&self.values)
            .filter(|(m, v)| default_value(m) != **v)
            .map(|(m, v)| (m.name.clone(), *v))
            .collect()
    }

    /// Records the current values as the baseline that [`ParamStore::differs_from_baseline`]
    /// compares against. Call after loading the `--params` file, before the state-dir overrides.
    pub fn commit_baseline(&mut self) {
        self.baseline = self.values.clone();
    }

    /// Values that differ from the baseline (defaults unless [`ParamStore::commit_baseline`]
    /// was called), in index order: what the state directory must persist.
    pub fn differs_from_baseline(&self) -> Vec<(String, ParamValue)> {
        self.metas
            .iter()
            .zip(self.values.iter().zip(&self.baseline))
            .filter(|(_, (v, b))| v != b)
            .map(|(m, (v, _))| (m.name.clone(), *v))
            .collect()
    }
}

/// Checks a typed value against `meta` without storing it.
///
/// # Errors
/// The first rule the value breaks.
pub fn check(meta: &ParamMeta, value: ParamValue) -> Result<(), ParamError> {
    let name = meta.name.clone();
    if value.ty() != meta.ty {
        return Err(ParamError::WrongType { name, expected: meta.ty, got: value.ty().to_string() });
    }
    let v = value.as_f64();
    if !v.is_finite() {
        return Err(ParamError::NotFinite { name, value: v });
    }
    let in_range = match value {
        // Compare in f32 so a bound like 0.1 admits the f32 nearest to 0.1.
        ParamValue::Real32(x) => x >= meta.min as f32 && x <= meta.max as f32,
        ParamValue::Int32(_) => v >= meta.min && v <= meta.max,
    };
    if !in_range {
        return Err(out_of_range(meta, v));
    }
    if !meta.values.is_empty() && !meta.values.contains(&v) {
        let list: Vec<String> = meta.values.iter().map(|x| x.to_string()).collect();
        return Err(ParamError::NotListed { name, value: v, values: list.join(", ") });
    }
    Ok(())
}

/// The out-of-range error for `value` (used by the file loader too).
pub(crate) fn out_of_range(meta: &ParamMeta, value: f64) -> ParamError {
    let unit = if meta.unit.is_empty() { String::new() } else { format!(" {}", meta.unit) };
    ParamError::OutOfRange { name: meta.name.clone(), value, min: meta.min, max: meta.max, unit }
}
