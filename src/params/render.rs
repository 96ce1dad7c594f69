//! The generated files: `params/default.params` (QGC format, every default) and
//! `docs/params.md` (a table per group). A test compares both with the files on disk.

use std::collections::BTreeMap;

use super::meta::{ParamMeta, ParamType};
use super::store::{ParamValue, default_value};

/// The command that regenerates the files, quoted in their headers and in the test failure.
pub const BLESS_COMMAND: &str = "HEXPILOT_BLESS=1 cargo test --release --test it params_files::";

/// Header lines of `params/default.params` (without the column legend).
fn default_header() -> Vec<String> {
    vec![
        "Onboard parameters for Vehicle 1".into(),
        String::new(),
        "Stack: hexpilot (PX4 flavour)".into(),
        "Vehicle: Helicopter".into(),
        String::new(),
        "GENERATED from params/*.toml; do not edit. Regenerate with:".into(),
        format!("  {BLESS_COMMAND}"),
        String::new(),
    ]
}

/// `params/default.params`: every parameter at its default, sysid 1, compid 1.
pub fn render_default_params(metas: &[ParamMeta]) -> String {
    let header = default_header();
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let rows: Vec<(String, ParamValue)> =
        metas.iter().map(|m| (m.name.clone(), default_value(m))).collect();
    super::file::render_params_file(&header, 1, 1, &rows)
}

/// A bound or default as the parameter's type shows it (f32 shortest text or integer).
pub fn format_number(ty: ParamType, v: f64) -> String {
    match ty {
        ParamType::Real32 => format!("{}", v as f32),
        ParamType::Int32 => format!("{}", v as i64),
    }
}

fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

/// `docs/params.md`: one table per group (groups and rows sorted by name).
pub fn render_markdown(metas: &[ParamMeta]) -> String {
    let mut groups: BTreeMap<&str, Vec<&ParamMeta>> = BTreeMap::new();
    for m in metas {
        groups.entry(m.group.as_str()).or_default().push(m);
    }
    let mut out = String::from("# Parameters\n\n");
    out.push_str(&format!(
        "GENERATED from `params/*.toml`; do not edit. Regenerate with `{BLESS_COMMAND}`.\n\n"
    ));
    out.push_str(&format!(
        "{} parameters, served over MAVLink in this order (index = position sorted by name). \
         REAL32 values travel as floats; INT32 values are sent byte-wise (the integer's bits in \
         the float field, as PX4 does). A PARAM_SET outside min..max, NaN, or with a type other \
         than the one below is refused and not stored.\n",
        metas.len()
    ));
    out.push_str(
        "\nFiles: `params/default.params` (QGroundControl format, generated) holds the defaults. \
         A file given with `--params` is checked strictly: an unknown name, a wrong type column \
         or an out-of-range value stops startup with one line per bad row. Values changed at \
         run time persist in `<state-dir>/params.params`; a bad row there (for example after a \
         parameter was renamed) is logged and skipped.\n",
    );
    out.push_str(
        "\nWhen a set value takes effect (column Applies): **at once** (the PARAM_VALUE echo \
         means it is in use and stored; planner and upload limits apply from the next plan or \
         upload), **when disarmed on the ground** (airframe, physics and controller settings: \
         applied at once while disarmed on the ground, the helicopter being rebuilt with them; \
         set in flight, they are stored and apply at the next disarm on the ground, and the \
         answer adds a STATUSTEXT saying so), **after restart** (PX4's `reboot_required`: \
         stored, used from the next start; the answer adds a STATUSTEXT saying so) or **no \
         effect in flight** (stored and served for ground stations or offline tools; the \
         answer adds a STATUSTEXT saying so).\n",
    );
    for (group, params) in groups {
        out.push_str(&format!("\n## {group} (`params/{group}.toml`)\n\n"));
        out.push_str("| Name | Type | Default | Min | Max | Unit | Applies | Description |\n");
        out.push_str("|---|---|---|---|---|---|---|---|\n");
        let mut params = params;
        params.sort_by(|a, b| a.name.cmp(&b.name));
        for m in params {
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} | {} | {} |\n",
                m.name,
                m.ty,
                format_number(m.ty, m.default),
                format_number(m.ty, m.min),
                format_number(m.ty, m.max),
                cell(&m.unit),
                m.apply.phrase(),
                cell(&m.description),
            ));
        }
    }
    out
}
