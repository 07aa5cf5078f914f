#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]
//! Parameters as data.
//!
//! Each chapter keeps its knobs in one `#[derive(Resource, Reflect)]` struct. Ranges and help
//! texts are declared once, on the fields, as reflection attributes:
//!
//! ```ignore
//! #[derive(Resource, Reflect, Clone)]
//! struct WaterParams {
//!     #[reflect(@ParamRange::new(0.0, 2.0), @Help("wave speed c"))]
//!     c: f32,
//!     shading: Shading, // a field-less enum becomes a choice
//!     reflections: bool,
//! }
//! ```
//!
//! From that one declaration the panel draws its widgets, `--set water.c=0.5` parses and checks
//! its value, `--list` prints the table, and the A/B capture switches values. Nothing here knows
//! about Bevy's renderer; it only uses `bevy_reflect`.

use bevy::color::{ColorToComponents, Srgba};
use bevy::reflect::enums::{DynamicEnum, DynamicVariant, VariantInfo};
use bevy::reflect::structs::Struct;
use bevy::reflect::{PartialReflect, Reflect, ReflectMut, ReflectRef, TypeInfo, Typed};
use std::fmt;

/// The accepted range of a numeric parameter, inclusive at both ends.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
pub struct ParamRange {
    pub min: f64,
    pub max: f64,
}

impl ParamRange {
    pub const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }
}

/// One line of help shown beside the widget and in `--list`.
#[derive(Reflect, Clone, Copy, Debug, PartialEq)]
pub struct Help(pub &'static str);

/// What kind of value a parameter holds, with what the sandbox accepts for it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamKind {
    Bool,
    Int {
        min: i64,
        max: i64,
    },
    Float {
        min: f64,
        max: f64,
    },
    /// A field-less enum; the names are the Rust variant names, written and matched in snake
    /// case without regard to case (`PerDraw` is `per_draw`; [`choice_label`], [`choice_is`]).
    Choice(Vec<&'static str>),
    /// An sRGB colour (`Srgba` field), written `#rrggbb` or `#rrggbbaa`.
    Color,
}

/// How a choice's variant is written: its name in snake case (`PerDraw` -> `per_draw`).
pub fn choice_label(variant: &str) -> String {
    let mut out = String::with_capacity(variant.len() + 4);
    for (i, c) in variant.chars().enumerate() {
        if c.is_ascii_uppercase() && i > 0 {
            out.push('_');
        }
        out.push(c.to_ascii_lowercase());
    }
    out
}

/// Does `text` name the variant `variant` (its snake-case label or its Rust name, any case)?
pub fn choice_is(variant: &str, text: &str) -> bool {
    variant.eq_ignore_ascii_case(text) || choice_label(variant).eq_ignore_ascii_case(text)
}

/// A parameter's value, independent of the Rust type that stores it.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Choice(String),
    /// sRGB components in 0..1, with alpha.
    Color([f32; 4]),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Float(x) => write!(f, "{}", trim_float(*x)),
            ParamValue::Choice(c) => write!(f, "{}", choice_label(c)),
            ParamValue::Color(c) => write!(
                f,
                "{}",
                Srgba::new(c[0], c[1], c[2], c[3]).to_hex().to_lowercase()
            ),
        }
    }
}

fn trim_float(x: f64) -> String {
    // Print f32-sourced values without binary noise (0.1f32 shows as 0.1, not 0.100000001),
    // and whole numbers without a fraction (20, not 20.0).
    format!("{}", x as f32)
}

/// The description of one parameter, read from the struct by reflection.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    pub default: ParamValue,
    pub help: &'static str,
}

impl ParamKind {
    /// What the command line accepts, in words, for error messages and `--list`.
    pub fn accepted(&self) -> String {
        match self {
            ParamKind::Bool => "true or false".into(),
            ParamKind::Int { min, max } => format!("a whole number from {min} to {max}"),
            ParamKind::Float { min, max } => {
                format!("a number from {} to {}", trim_float(*min), trim_float(*max))
            }
            ParamKind::Choice(names) => {
                let names: Vec<String> = names.iter().map(|n| choice_label(n)).collect();
                format!("one of {}", names.join(", "))
            }
            ParamKind::Color => "a colour #rrggbb or #rrggbbaa".into(),
        }
    }

    pub fn type_name(&self) -> &'static str {
        match self {
            ParamKind::Bool => "bool",
            ParamKind::Int { .. } => "int",
            ParamKind::Float { .. } => "float",
            ParamKind::Choice(_) => "choice",
            ParamKind::Color => "color",
        }
    }

    /// Parses and checks a value written as text (the command line, scene presets).
    pub fn parse(&self, text: &str) -> Result<ParamValue, String> {
        let t = text.trim();
        let bad = || format!("'{t}' is not {}", self.accepted());
        match self {
            ParamKind::Bool => match t.to_ascii_lowercase().as_str() {
                "true" | "on" | "yes" | "1" => Ok(ParamValue::Bool(true)),
                "false" | "off" | "no" | "0" => Ok(ParamValue::Bool(false)),
                _ => Err(bad()),
            },
            ParamKind::Int { min, max } => {
                let v: i64 = t.parse().map_err(|_| bad())?;
                if v < *min || v > *max {
                    return Err(format!("{v} is out of range: expected {}", self.accepted()));
                }
                Ok(ParamValue::Int(v))
            }
            ParamKind::Float { min, max } => {
                let v: f64 = t.parse().map_err(|_| bad())?;
                if !v.is_finite() {
                    return Err(bad());
                }
                if v < *min || v > *max {
                    return Err(format!("{t} is out of range: expected {}", self.accepted()));
                }
                Ok(ParamValue::Float(v))
            }
            ParamKind::Choice(names) => names
                .iter()
                .find(|n| choice_is(n, t))
                .map(|n| ParamValue::Choice((*n).to_string()))
                .ok_or_else(bad),
            ParamKind::Color => Srgba::hex(t)
                .map(|c| ParamValue::Color(c.to_f32_array()))
                .map_err(|_| bad()),
        }
    }

    /// Checks that a value is of this kind and inside its range.
    pub fn check(&self, value: &ParamValue) -> Result<(), String> {
        match (self, value) {
            (ParamKind::Bool, ParamValue::Bool(_)) => Ok(()),
            (ParamKind::Int { min, max }, ParamValue::Int(v)) if v >= min && v <= max => Ok(()),
            (ParamKind::Float { min, max }, ParamValue::Float(v))
                if v.is_finite() && v >= min && v <= max =>
            {
                Ok(())
            }
            (ParamKind::Choice(names), ParamValue::Choice(c))
                if names.iter().any(|n| choice_is(n, c)) =>
            {
                Ok(())
            }
            (ParamKind::Color, ParamValue::Color(c))
                if c.iter().all(|x| (0.0..=1.0).contains(x)) =>
            {
                Ok(())
            }
            _ => Err(format!("{value} is not {}", self.accepted())),
        }
    }
}

/// Reads the parameter table of a params struct from its reflected type information and the
/// values of its `Default`.
///
/// Supported field types: `bool`; `f32`, `f64` (need a `ParamRange`); `i32`, `u32`, `usize`
/// (range optional); field-less enums. Other fields are state, not parameters, and are skipped.
pub fn specs_of<P: Struct + Typed + Default>() -> Vec<ParamSpec> {
    let TypeInfo::Struct(info) = P::type_info() else {
        return Vec::new();
    };
    let defaults = P::default();
    let mut out = Vec::new();
    for field in info.iter() {
        let name = field.name();
        let Some(value) = defaults.field(name) else {
            continue;
        };
        let range = field.get_attribute::<ParamRange>();
        let help = field.get_attribute::<Help>().map(|h| h.0).unwrap_or("");
        let Some(kind) = kind_of(value, range) else {
            continue;
        };
        let Some(default) = read_value(value) else {
            continue;
        };
        out.push(ParamSpec {
            name,
            kind,
            default,
            help,
        });
    }
    out
}

fn kind_of(value: &dyn PartialReflect, range: Option<&ParamRange>) -> Option<ParamKind> {
    if value.try_downcast_ref::<bool>().is_some() {
        return Some(ParamKind::Bool);
    }
    if value.try_downcast_ref::<Srgba>().is_some() {
        return Some(ParamKind::Color);
    }
    if value.try_downcast_ref::<f32>().is_some() || value.try_downcast_ref::<f64>().is_some() {
        let r = range.copied().unwrap_or(ParamRange::new(-1.0e6, 1.0e6));
        return Some(ParamKind::Float {
            min: r.min,
            max: r.max,
        });
    }
    let int_default = if value.try_downcast_ref::<i32>().is_some() {
        Some((i32::MIN as i64, i32::MAX as i64))
    } else if value.try_downcast_ref::<u32>().is_some() {
        Some((0, u32::MAX as i64))
    } else if value.try_downcast_ref::<usize>().is_some() {
        Some((0, i64::MAX))
    } else {
        None
    };
    if let Some((lo, hi)) = int_default {
        let (min, max) = range
            .map(|r| (r.min.ceil() as i64, r.max.floor() as i64))
            .unwrap_or((lo, hi));
        return Some(ParamKind::Int {
            min: min.max(lo),
            max: max.min(hi),
        });
    }
    if let Some(TypeInfo::Enum(info)) = value.get_represented_type_info() {
        let unit_only = info.iter().all(|v| matches!(v, VariantInfo::Unit(_)));
        if unit_only && info.variant_len() > 0 {
            return Some(ParamKind::Choice(info.variant_names().to_vec()));
        }
    }
    None
}

/// Reads one field's value as a `ParamValue`.
pub fn read_value(value: &dyn PartialReflect) -> Option<ParamValue> {
    if let Some(b) = value.try_downcast_ref::<bool>() {
        return Some(ParamValue::Bool(*b));
    }
    if let Some(c) = value.try_downcast_ref::<Srgba>() {
        return Some(ParamValue::Color(c.to_f32_array()));
    }
    if let Some(x) = value.try_downcast_ref::<f32>() {
        return Some(ParamValue::Float(*x as f64));
    }
    if let Some(x) = value.try_downcast_ref::<f64>() {
        return Some(ParamValue::Float(*x));
    }
    if let Some(x) = value.try_downcast_ref::<i32>() {
        return Some(ParamValue::Int(*x as i64));
    }
    if let Some(x) = value.try_downcast_ref::<u32>() {
        return Some(ParamValue::Int(*x as i64));
    }
    if let Some(x) = value.try_downcast_ref::<usize>() {
        return Some(ParamValue::Int(*x as i64));
    }
    if let ReflectRef::Enum(e) = value.reflect_ref() {
        return Some(ParamValue::Choice(e.variant_name().to_string()));
    }
    None
}

/// Writes a value into a field. The value must already have been checked against the spec.
pub fn write_value(field: &mut dyn PartialReflect, value: &ParamValue) -> Result<(), String> {
    match value {
        ParamValue::Bool(b) => {
            if let Some(f) = field.try_downcast_mut::<bool>() {
                *f = *b;
                return Ok(());
            }
        }
        ParamValue::Color(c) => {
            if let Some(f) = field.try_downcast_mut::<Srgba>() {
                *f = Srgba::new(c[0], c[1], c[2], c[3]);
                return Ok(());
            }
        }
        ParamValue::Float(x) => {
            if let Some(f) = field.try_downcast_mut::<f32>() {
                *f = *x as f32;
                return Ok(());
            }
            if let Some(f) = field.try_downcast_mut::<f64>() {
                *f = *x;
                return Ok(());
            }
        }
        ParamValue::Int(i) => {
            if let Some(f) = field.try_downcast_mut::<i32>() {
                *f = i32::try_from(*i).map_err(|e| e.to_string())?;
                return Ok(());
            }
            if let Some(f) = field.try_downcast_mut::<u32>() {
                *f = u32::try_from(*i).map_err(|e| e.to_string())?;
                return Ok(());
            }
            if let Some(f) = field.try_downcast_mut::<usize>() {
                *f = usize::try_from(*i).map_err(|e| e.to_string())?;
                return Ok(());
            }
        }
        ParamValue::Choice(name) => {
            if let ReflectMut::Enum(_) = field.reflect_mut() {
                // Find the variant's canonical spelling, then apply it as a unit variant.
                let canonical = match field.get_represented_type_info() {
                    Some(TypeInfo::Enum(info)) => info
                        .variant_names()
                        .iter()
                        .find(|n| choice_is(n, name))
                        .copied(),
                    _ => None,
                };
                let Some(canonical) = canonical else {
                    return Err(format!("no variant named '{name}'"));
                };
                return field
                    .try_apply(&DynamicEnum::new(canonical, DynamicVariant::Unit))
                    .map_err(|e| e.to_string());
            }
        }
    }
    Err(format!("cannot store {value} in this field"))
}

/// Reads a named field of a params struct.
pub fn get_param(params: &dyn Struct, name: &str) -> Option<ParamValue> {
    params.field(name).and_then(read_value)
}

/// Writes a named field of a params struct.
pub fn set_param(params: &mut dyn Struct, name: &str, value: &ParamValue) -> Result<(), String> {
    let field = params
        .field_mut(name)
        .ok_or_else(|| format!("no field named '{name}'"))?;
    write_value(field, value)
}

/// `plugin.param = value`, already checked against the parameter's spec.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSet {
    pub group: String,
    pub param: String,
    pub value: ParamValue,
}

impl fmt::Display for ParamSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}={}", self.group, self.param, self.value)
    }
}

/// `plugin.param=value`, as written on the command line, split but not yet checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub group: String,
    pub param: String,
    pub value: String,
}

impl Assignment {
    /// Splits `group.param=value`. The error says what shape was expected.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| format!("'{text}' is not of the form plugin.param=value"))?;
        let (group, param) = key
            .split_once('.')
            .ok_or_else(|| format!("'{key}' is not of the form plugin.param"))?;
        if group.is_empty() || param.is_empty() {
            return Err(format!("'{key}' is not of the form plugin.param"));
        }
        Ok(Self {
            group: group.trim().to_string(),
            param: param.trim().to_string(),
            value: value.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_are_written_in_snake_case_and_read_either_way() {
        assert_eq!(choice_label("PerDraw"), "per_draw");
        assert_eq!(choice_label("Fragment"), "fragment");
        assert!(choice_is("PerDraw", "per_draw") && choice_is("PerDraw", "PERDRAW"));
        assert!(!choice_is("PerDraw", "per"));
        let c = ParamKind::Choice(vec!["PerDraw", "Instanced"]);
        assert_eq!(
            c.parse("per_draw"),
            Ok(ParamValue::Choice("PerDraw".into()))
        );
        assert!(c.accepted().contains("per_draw, instanced"));
    }

    #[derive(Reflect, Default, Clone, Copy, PartialEq, Debug)]
    enum Mode {
        #[default]
        Vertex,
        Fragment,
    }

    #[derive(Reflect, Clone)]
    struct Demo {
        #[reflect(@ParamRange::new(0.5, 10.0), @Help("line width in pixels"))]
        width: f32,
        #[reflect(@ParamRange::new(1.0, 8.0))]
        octaves: u32,
        on: bool,
        mode: Mode,
        label: String,
    }

    impl Default for Demo {
        fn default() -> Self {
            Self {
                width: 1.5,
                octaves: 4,
                on: true,
                mode: Mode::Vertex,
                label: "x".into(),
            }
        }
    }

    #[test]
    fn specs_come_from_the_struct() {
        let specs = specs_of::<Demo>();
        let names: Vec<_> = specs.iter().map(|s| s.name).collect();
        assert_eq!(names, ["width", "octaves", "on", "mode"]);
        assert_eq!(
            specs[0].kind,
            ParamKind::Float {
                min: 0.5,
                max: 10.0
            }
        );
        assert_eq!(specs[0].help, "line width in pixels");
        assert_eq!(specs[0].default, ParamValue::Float(1.5));
        assert_eq!(specs[1].kind, ParamKind::Int { min: 1, max: 8 });
        assert_eq!(specs[3].kind, ParamKind::Choice(vec!["Vertex", "Fragment"]));
    }

    #[test]
    fn parse_checks_type_and_range() {
        let f = ParamKind::Float {
            min: 0.5,
            max: 10.0,
        };
        assert_eq!(f.parse("2"), Ok(ParamValue::Float(2.0)));
        assert!(f.parse("11").unwrap_err().contains("out of range"));
        assert!(
            f.parse("abc")
                .unwrap_err()
                .contains("a number from 0.5 to 10")
        );
        assert!(f.parse("NaN").is_err());
        let c = ParamKind::Choice(vec!["Vertex", "Fragment"]);
        assert_eq!(
            c.parse("fragment"),
            Ok(ParamValue::Choice("Fragment".into()))
        );
        assert!(
            c.parse("pixel")
                .unwrap_err()
                .contains("one of vertex, fragment")
        );
        assert_eq!(ParamKind::Bool.parse("off"), Ok(ParamValue::Bool(false)));
        assert!(ParamKind::Int { min: 1, max: 8 }.parse("2.5").is_err());
        let c = ParamKind::Color.parse("#ff8000").unwrap();
        assert_eq!(c.to_string(), "#ff8000");
        assert!(
            ParamKind::Color
                .parse("orange")
                .unwrap_err()
                .contains("#rrggbb")
        );
    }

    #[test]
    fn set_and_get_through_reflection() {
        let mut d = Demo::default();
        set_param(&mut d, "width", &ParamValue::Float(3.25)).unwrap();
        set_param(&mut d, "mode", &ParamValue::Choice("fragment".into())).unwrap();
        set_param(&mut d, "octaves", &ParamValue::Int(7)).unwrap();
        set_param(&mut d, "on", &ParamValue::Bool(false)).unwrap();
        assert_eq!(d.width, 3.25);
        assert_eq!(d.mode, Mode::Fragment);
        assert_eq!(d.octaves, 7);
        assert!(!d.on);
        assert_eq!(
            get_param(&d, "mode"),
            Some(ParamValue::Choice("Fragment".into()))
        );
        assert!(set_param(&mut d, "nothing", &ParamValue::Bool(true)).is_err());
        assert!(set_param(&mut d, "width", &ParamValue::Bool(true)).is_err());
    }

    #[test]
    fn assignments_split() {
        let a = Assignment::parse("water.c=0.5").unwrap();
        assert_eq!(
            (a.group.as_str(), a.param.as_str(), a.value.as_str()),
            ("water", "c", "0.5")
        );
        assert!(Assignment::parse("water.c").is_err());
        assert!(Assignment::parse("c=1").is_err());
        assert!(Assignment::parse(".c=1").is_err());
    }
}
