//! `sandbox lsystem`: derive an L-system and print the string in the book's notation, or counts.

use super::lsystem::{self, LSystem};
use super::tree;

pub const USAGE: &str = "\
usage: sandbox lsystem [--preset a..i | --rules FILE] [--steps N] [--stats]
  --preset X    a tree of Prusinkiewicz et al. 1996, Table 1 (default g)
  --rules FILE  your own rules (axiom, rules, constants; see `sandbox lsystem --example`)
  --steps N     derivation steps, 0 to 30 (default: the preset's n, or 5 for --rules)
  --stats       print JSON: modules, F modules, their total length, A modules left
  --glb FILE    also write the tree (8-sided cones, 1/100 scale) as binary glTF
  --example     print the rules of tree g, a starting point for your own";

/// Runs the subcommand with the arguments after `lsystem`; returns the exit status.
pub fn run(args: &[String]) -> i32 {
    crate::sandbox::cli::finish_subcommand(run_inner(args), None)
}

/// The subcommand's output, or the one-line error.
pub fn run_inner(args: &[String]) -> Result<String, String> {
    let mut preset = None;
    let mut rules = None;
    let mut steps = None;
    let mut stats = false;
    let mut glb: Option<String> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |what: &str| {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{a} needs {what}"))
        };
        match a.as_str() {
            "-h" | "--help" => return Ok(USAGE.to_string()),
            "--example" => return Ok(tree::preset("g").unwrap().rules_text()),
            "--preset" => {
                let v = value("a preset name, a to i")?;
                preset = Some(tree::preset(&v).ok_or_else(|| {
                    format!("--preset: unknown preset '{v}'; presets: a, b, c, d, e, f, g, h, i")
                })?);
            }
            "--rules" => rules = Some(value("a rules file")?),
            "--steps" => {
                let v = value("a whole number from 0 to 30")?;
                steps =
                    Some(v.parse::<u32>().ok().filter(|n| *n <= 30).ok_or_else(|| {
                        format!("--steps: '{v}' is not a whole number from 0 to 30")
                    })?);
            }
            "--stats" => stats = true,
            "--glb" => glb = Some(value("an output .glb path")?),
            other => {
                return Err(format!(
                    "lsystem: unknown argument '{other}'; run `sandbox lsystem --help`"
                ));
            }
        }
    }
    let (lsys, default_steps) = match (rules, preset) {
        (Some(_), Some(_)) => return Err("give either --preset or --rules, not both".into()),
        (Some(path), None) => {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read rules file {path}: {e}"))?;
            (
                LSystem::parse(&text).map_err(|e| format!("{path}: {e}"))?,
                5,
            )
        }
        (None, p) => {
            let p = p.unwrap_or_else(|| tree::preset("g").unwrap());
            (p.lsystem(), p.n)
        }
    };
    let modules = lsys.derive(steps.unwrap_or(default_steps))?;
    if let Some(path) = &glb {
        if !path.to_ascii_lowercase().ends_with(".glb") {
            return Err(format!("--glb: '{path}' must end in .glb"));
        }
        tree::check_drawable(&modules, 8)?;
        let m = tree::mesh(&tree::interpret(&modules), 8, 0.01);
        super::export::write_glb(
            std::path::Path::new(path),
            "tree",
            &m.positions,
            &m.normals,
            &m.indices,
            [0.36, 0.25, 0.16, 1.0],
        )?;
        eprintln!("wrote {path} ({} triangles)", m.indices.len() / 3);
    }
    if stats {
        let s = lsystem::stats(&modules);
        Ok(format!(
            "{{\"modules\": {}, \"f_modules\": {}, \"f_total_length\": {}, \"a_modules\": {}}}",
            s.modules,
            s.f_count,
            lsystem::fmt_number(s.f_length),
            s.a_count
        ))
    } else {
        Ok(lsystem::to_string(&modules))
    }
}
