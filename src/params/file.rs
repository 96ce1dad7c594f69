//! QGroundControl `.params` files: reading and writing.
//!
//! Format: `#` comment lines, then rows `SYSID COMPID NAME VALUE TYPE` separated by tabs (spaces
//! are tolerated), TYPE being the `MAV_PARAM_TYPE` number (9 = REAL32, 6 = INT32). Rows of two
//! fields `NAME VALUE` (MAVProxy / ArduPilot `.parm`) and `NAME,VALUE` (Mission Planner) are
//! read too. The SYSID and COMPID columns must be integers but are not matched against the
//! vehicle, so a file saved from another instance loads. Written floats use the shortest text
//! that parses back to the same f32; INT32 values are written as integers.
//!
//! Two policies: [`ParamStore::load_params_text`] (a file the user names: every bad row is an
//! error and nothing is applied unless all rows are good) and
//! [`ParamStore::apply_params_text_lenient`] (the state directory: bad rows are skipped and
//! reported, good rows applied).

use super::meta::{ParamMeta, ParamType, is_i32};
use super::store::{ParamStore, ParamValue, check, out_of_range};

/// One bad row in a `.params` file: `FILE:LINE: what is wrong (name, value, allowed range)`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{source_name}:{line}: {message}")]
pub struct ParamFileError {
    /// The file (path or label) the row came from.
    pub source_name: String,
    /// 1-based line number.
    pub line: usize,
    /// What is wrong, with the name, value and allowed range.
    pub message: String,
}

/// A user-given parameter file with bad rows; nothing from it was applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamLoadError {
    /// The file could not be read.
    #[error("cannot read parameter file {path}: {message}")]
    Io {
        /// Path given.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// One or more rows are bad; each is one line of the message.
    #[error("{}", .0.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n"))]
    Rows(Vec<ParamFileError>),
}

/// Renders a QGC `.params` file: `header` lines (each prefixed with `# `), the column legend,
/// then one tab-separated row per value.
pub fn render_params_file(
    header: &[&str],
    sysid: u8,
    compid: u8,
    rows: &[(String, ParamValue)],
) -> String {
    let mut out = String::new();
    for h in header {
        if h.is_empty() {
            out.push_str("#\n");
        } else {
            out.push_str(&format!("# {h}\n"));
        }
    }
    out.push_str("# Vehicle-Id Component-Id Name Value Type\n");
    for (name, value) in rows {
        let ty = value.ty().mav_type_number();
        out.push_str(&format!("{sysid}\t{compid}\t{name}\t{}\t{ty}\n", value.to_text()));
    }
    out
}

struct Row<'a> {
    line: usize,
    name: &'a str,
    value: &'a str,
    ty: Option<&'a str>,
}

fn split_row(line_no: usize, line: &str) -> Option<Result<Row<'_>, String>> {
    let t = line.trim();
    if t.is_empty() || t.starts_with('#') {
        return None;
    }
    let fields: Vec<&str> = t.split_whitespace().collect();
    Some(match fields.as_slice() {
        [sys, comp, name, value, ty] => {
            if sys.parse::<u8>().is_err() || comp.parse::<u8>().is_err() {
                Err(format!("vehicle and component ids {sys:?} {comp:?} must be 0..255"))
            } else {
                Ok(Row { line: line_no, name, value, ty: Some(*ty) })
            }
        }
        [name, value] => Ok(Row { line: line_no, name, value, ty: None }),
        [one] if one.contains(',') => match one.split_once(',') {
            Some((name, value)) => Ok(Row { line: line_no, name, value, ty: None }),
            None => Err("expected NAME,VALUE".into()),
        },
        _ => Err(format!(
            "expected 5 tab-separated fields (SYSID COMPID NAME VALUE TYPE), got {}: {t:?}",
            fields.len()
        )),
    })
}

fn parse_value(meta: &ParamMeta, text: &str, ty: Option<&str>) -> Result<ParamValue, String> {
    if let Some(ty) = ty {
        let declared = ty.parse::<u8>().ok().and_then(ParamType::from_mav_type_number);
        if declared != Some(meta.ty) {
            return Err(format!(
                "{} is {} (type {}), but the file says type {ty}",
                meta.name,
                meta.ty,
                meta.ty.mav_type_number()
            ));
        }
    }
    let v: f64 =
        text.parse().map_err(|_| format!("{}: value {text:?} is not a number", meta.name))?;
    let typed = match meta.ty {
        ParamType::Real32 => {
            let f: f32 = text.parse().map_err(|_| format!("{}: bad value {text:?}", meta.name))?;
            ParamValue::Real32(f)
        }
        ParamType::Int32 if is_i32(v) => ParamValue::Int32(v as i32),
        ParamType::Int32 if v.is_finite() && v.fract() == 0.0 => {
            return Err(out_of_range(meta, v).to_string());
        }
        ParamType::Int32 => {
            return Err(format!("{} is INT32: value {text} is not an integer", meta.name));
        }
    };
    check(meta, typed).map_err(|e| e.to_string())?;
    Ok(typed)
}

impl ParamStore {
    fn parse_rows(
        &self,
        text: &str,
        source: &str,
    ) -> (Vec<(usize, ParamValue)>, Vec<ParamFileError>) {
        let mut good = Vec::new();
        let mut bad = Vec::new();
        let err = |line: usize, message: String| ParamFileError {
            source_name: source.to_string(),
            line,
            message,
        };
        for (i, line) in text.lines().enumerate() {
            let row = match split_row(i + 1, line) {
                None => continue,
                Some(Err(m)) => {
                    bad.push(err(i + 1, m));
                    continue;
                }
                Some(Ok(row)) => row,
            };
            let Some(index) = self.index_of(row.name) else {
                bad.push(err(
                    row.line,
                    format!(
                        "unknown parameter {:?} (value {}); check the spelling in docs/params.md",
                        row.name, row.value
                    ),
                ));
                continue;
            };
            match parse_value(&self.metas()[index], row.value, row.ty) {
                Ok(v) => good.push((index, v)),
                Err(m) => bad.push(err(row.line, m)),
            }
        }
        (good, bad)
    }

    /// Applies a user-given `.params` text strictly: all rows must be good, else nothing is
    /// applied. Returns the number of rows applied.
    ///
    /// # Errors
    /// [`ParamLoadError::Rows`] listing every bad row (file, line, name, value, allowed range).
    pub fn load_params_text(&mut self, text: &str, source: &str) -> Result<usize, ParamLoadError> {
        let (good, bad) = self.parse_rows(text, source);
        if !bad.is_empty() {
            return Err(ParamLoadError::Rows(bad));
        }
        for (index, v) in &good {
            self.set_index(*index, *v).map_err(|e| {
                ParamLoadError::Rows(vec![ParamFileError {
                    source_name: source.into(),
                    line: 0,
                    message: e.to_string(),
                }])
            })?;
        }
        Ok(good.len())
    }

    /// Reads and strictly applies the `.params` file at `path` (CLI support).
    ///
    /// # Errors
    /// An unreadable file or any bad row; nothing is applied then.
    pub fn load_params_file(&mut self, path: &std::path::Path) -> Result<usize, ParamLoadError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ParamLoadError::Io { path: label.clone(), message: e.to_string() })?;
        self.load_params_text(&text, &label)
    }

    /// Applies every good row of a `.params` text and returns the bad rows (skipped).
    pub fn apply_params_text_lenient(&mut self, text: &str, source: &str) -> Vec<ParamFileError> {
        let (good, mut bad) = self.parse_rows(text, source);
        for (index, v) in good {
            if let Err(e) = self.set_index(index, v) {
                bad.push(ParamFileError {
                    source_name: source.into(),
                    line: 0,
                    message: e.to_string(),
                });
            }
        }
        bad
    }

    /// Every current value as a QGC `.params` file from `sysid`/`compid` 1.
    pub fn render_all(&self, header: &[&str]) -> String {
        let rows: Vec<(String, ParamValue)> =
            (0..self.len()).filter_map(|i| self.at(i).map(|(m, v)| (m.name.clone(), v))).collect();
        render_params_file(header, 1, 1, &rows)
    }
}
