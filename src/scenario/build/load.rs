//! Reading a scenario file: the text, its `--set` overrides, and the RON parse.

use crate::error::{Error, InputError};
use crate::scenario::set_value;
use crate::scenario::spec::Scenario;
use std::path::Path;

/// Reads and parses a scenario file; returns the scenario and its source text.
pub fn load(path: &Path) -> Result<(Scenario, String), Error> {
    load_with(path, &[])
}

/// Reads a scenario file, applies `PATH=VALUE` overrides (RON values, e.g.
/// `duration=0.5`, `factories[0].rate=Mass(25.0)`, `materials.ore.density=2600`) and parses it.
pub fn load_with(path: &Path, sets: &[String]) -> Result<(Scenario, String), Error> {
    let unreadable =
        |message: String| Error::Input(vec![InputError { file: path.into(), line: None, column: None, path: String::new(), message }]);
    let bytes = crate::files::read_input(path, "scenario", crate::files::MAX_SCENARIO_BYTES).map_err(unreadable)?;
    let mut src = String::from_utf8(bytes).map_err(|e| unreadable(format!("the scenario is not UTF-8 text: {e}")))?;
    let mut problems = Vec::new();
    for set in sets {
        let (p, v) = match set.split_once('=') {
            Some((p, v)) => (p.trim(), v.trim()),
            None => {
                problems.push(format!("--set {set}: expected PATH=VALUE"));
                continue;
            }
        };
        match set_value(&src, p, v) {
            Ok(s) => src = s,
            Err(e) => problems.push(e),
        }
    }
    if !problems.is_empty() {
        return Err(Error::Input(
            problems
                .into_iter()
                .map(|message| InputError { file: path.into(), line: None, column: None, path: String::new(), message })
                .collect(),
        ));
    }
    let s = parse(&src, path)?;
    Ok((s, src))
}

/// Parses RON source; a syntax or type error names the file, line, column and field path.
pub fn parse(src: &str, file: &Path) -> Result<Scenario, Error> {
    let err =
        |line, column, path: String, message: String| Error::Input(vec![InputError { file: file.into(), line, column, path, message }]);
    let opts = ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::Deserializer::from_str_with_options(src, &opts)
        .map_err(|e| err(Some(e.span.start.line), Some(e.span.start.col), String::new(), e.code.to_string()))?;
    let value: Result<Scenario, _> = serde_path_to_error::deserialize(&mut de);
    match value {
        Ok(v) => {
            de.end().map_err(|e| {
                let s = de.span_error(e);
                err(Some(s.span.start.line), Some(s.span.start.col), String::new(), s.code.to_string())
            })?;
            Ok(v)
        }
        Err(e) => {
            let path = e.path().to_string();
            let path = if path == "." || path == "?" { String::new() } else { path };
            let s = de.span_error(e.into_inner());
            let mut message = s.code.to_string();
            if let Some(form) = forms(&path) {
                // RON reads a bare number where an enum goes as an identifier ("try the raw
                // identifier r#55.56"): say what the field takes instead.
                if message.contains("raw identifier") {
                    message = "a bare value stands where the field takes a form".into();
                }
                message = format!("{message}; write {form}");
            }
            Err(err(Some(s.span.start.line), Some(s.span.start.col), path, message))
        }
    }
}

/// The forms an enum field of the scenario takes, by its path, for error messages.
fn forms(path: &str) -> Option<&'static str> {
    let field = path.rsplit('.').next()?;
    let under = |section: &str| path.starts_with(section);
    Some(match field {
        "time_step" => "Auto(fraction: 0.2) (a share of the Rayleigh step) or Fixed(seconds)",
        "rate" => "Mass(kg_per_s) or Count(per_s), e.g. rate: Mass(55.56)",
        "basis" => "Number or Mass (what the radius fractions count)",
        "radius" if under("factories") => {
            "Mono(m), Uniform(min: m, max: m), Normal(mean: m, std: m, min: m, max: m) or Table([(m, fraction), …])"
        }
        "region" if under("factories") => {
            "Box(center: (x, y, z), half_extents: (x, y, z)) or Disk(center: (x, y, z), normal: (x, y, z), radius: m)"
        }
        "shape" if under("surfaces") => {
            "Plane(point:, normal:), Box(center:, half_extents:), Cylinder(base:, axis:, radius:, height:, inside:), Conveyor(width:, length:, trough_angle:, rolls:, pulley_radius:) or Mesh(file:, scale:)"
        }
        "shape" if under("sensors") => {
            "Plane(point:, normal:), Rectangle(center:, normal:, axis:, half_extents: (a, b)), Disk(center:, normal:, radius:), Belt(surface:, at:, bins:), Region(min:, max:) or Load(surface:, about:)"
        }
        "motion" => "Belt(velocity: (x, y, z)), Rotating(axis_point:, axis:, angular_velocity: rad_per_s) or Translating(velocity: (x, y, z))",
        "kind" if under("sinks") => "Product or Spill",
        "color_by" => "Speed, Material, Size or Id",
        _ => return None,
    })
}
