//! `sandbox bench [CASE|CHAPTER|SCENE ...] [--json] [--frames N] [--size WxH]`: renders the benchmark
//! cases chapters register ([`super::BenchCase`]) headless, each in a fresh app from its
//! registered camera, and prints one table (or one JSON array) of the steady frame time and
//! every pass's GPU time. A name selects a case (`water.pool`), every case of a chapter
//! (`water`) or every case of a scene (`world`, one a view); no name runs them all.

use super::app::Chapters;
use super::capture::{self, RenderJob};
use super::cli::{
    EXIT_NO_GPU, EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, check_assignment, fail, parse_size,
    timings_json,
};
use super::gpu;
use super::registry::{BenchCase, Registry};
use bevy::prelude::*;

pub const USAGE: &str = "\
usage: sandbox bench [CASE|CHAPTER|SCENE ...] [--json] [--frames N] [--size WxH] [--images DIR]
  renders each registered benchmark case headless (`sandbox --list` names them) and prints
  the frame time and each pass's GPU time; a chapter's name runs all its cases, a scene's
  name all the cases of that scene (`world`: one a view). Cases whose
  picture is part of the result (chapter 10's room) write it as DIR/CASE.png.
  --json          print one JSON array instead of the table
  --frames N      frames per case instead of the case's own (1 to 100000)
  --size WxH      image size instead of the case's own
  --images DIR    write every case's last frame as DIR/CASE.png (default for the cases
                  that write one: bench-images)";

/// What the command line asked for.
#[derive(Debug, Default, PartialEq)]
pub struct BenchArgs {
    pub names: Vec<String>,
    pub json: bool,
    pub frames: Option<u32>,
    pub size: Option<(u32, u32)>,
    pub images: Option<std::path::PathBuf>,
    pub help: bool,
}

/// Where the pictures go without `--images`.
pub const DEFAULT_IMAGES: &str = "bench-images";

pub fn parse(args: &[String]) -> Result<BenchArgs, String> {
    let mut out = BenchArgs::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--json" => out.json = true,
            "-h" | "--help" => out.help = true,
            "--frames" => {
                let v = it
                    .next()
                    .ok_or("--frames needs a whole number from 1 to 100000")?;
                out.frames = Some(
                    v.parse()
                        .ok()
                        .filter(|n| (1..=100_000).contains(n))
                        .ok_or_else(|| {
                            format!("--frames: '{v}' is not a whole number from 1 to 100000")
                        })?,
                );
            }
            "--size" => {
                let v = it.next().ok_or("--size needs WIDTHxHEIGHT, e.g. 640x360")?;
                out.size = Some(parse_size(v)?);
            }
            "--images" => {
                let v = it
                    .next()
                    .ok_or("--images needs a folder to write the PNGs into")?;
                out.images = Some(v.into());
            }
            other if other.starts_with('-') => {
                return Err(format!(
                    "bench: unknown option '{other}'; accepted: --json, --frames N, --size WxH, --images DIR"
                ));
            }
            name => out.names.push(name.to_string()),
        }
    }
    Ok(out)
}

/// The cases the names select, in registration order; an unknown name is an error that lists
/// the known ones.
pub fn select<'a>(registry: &'a Registry, names: &[String]) -> Result<Vec<&'a BenchCase>, String> {
    if names.is_empty() {
        return Ok(registry.bench_cases.iter().collect());
    }
    for n in names {
        if !registry
            .bench_cases
            .iter()
            .any(|c| &c.name == n || c.group == n || c.scene == n)
        {
            let known: Vec<&str> = registry
                .bench_cases
                .iter()
                .map(|c| c.name.as_str())
                .collect();
            return Err(format!(
                "bench: no case, chapter or scene '{n}'; cases: {}",
                if known.is_empty() {
                    "none in this build".to_string()
                } else {
                    known.join(", ")
                }
            ));
        }
    }
    Ok(registry
        .bench_cases
        .iter()
        .filter(|c| {
            names
                .iter()
                .any(|n| &c.name == n || c.group == n || c.scene == n)
        })
        .collect())
}

/// The render job of a case, its `sets` checked like `--set`.
pub fn job(registry: &Registry, case: &BenchCase, chapters: Chapters) -> Result<RenderJob, String> {
    let sets = case
        .sets
        .iter()
        .map(|s| {
            check_assignment(registry, s).map_err(|e| format!("bench case '{}': {e}", case.name))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let bookmark = match case.view {
        Some(v) => Some(
            registry
                .view(v)
                .ok_or_else(|| format!("bench case '{}': no view '{v}'", case.name))?
                .bookmark(),
        ),
        None => None,
    };
    Ok(RenderJob {
        scene: case.scene.to_string(),
        frames: case.frames,
        size: case.size,
        bookmark,
        sets,
        log: false,
        chapters,
        ..default()
    })
}

pub fn run(args: &[String], chapters: Chapters) -> i32 {
    let args = match parse(args) {
        Ok(a) => a,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    if args.help {
        println!("{USAGE}");
        return EXIT_OK;
    }
    let app = super::app::registry_app(chapters);
    let registry = app.world().resource::<Registry>();
    let cases = match select(registry, &args.names) {
        Ok(c) => c,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    let mut jobs = Vec::new();
    for case in cases {
        match job(registry, case, chapters) {
            Ok(mut j) => {
                if let Some(f) = args.frames {
                    j.frames = f;
                }
                if let Some((w, h)) = args.size {
                    j.size = UVec2::new(w, h);
                }
                let image = (args.images.is_some() || case.image).then(|| {
                    args.images
                        .clone()
                        .unwrap_or_else(|| DEFAULT_IMAGES.into())
                        .join(format!("{}.png", case.name))
                });
                jobs.push((case.name.clone(), j, image));
            }
            Err(e) => return fail(EXIT_USAGE, &e),
        }
    }
    drop(app);
    let adapter = match gpu::probe() {
        Ok(a) => a.to_string(),
        Err(e) => return fail(EXIT_NO_GPU, &e),
    };
    let mut results = Vec::new();
    for (name, job, image) in &jobs {
        if !args.json {
            eprintln!(
                "bench: {name} ({} at {}x{}, {} frames) ...",
                job.scene, job.size.x, job.size.y, job.frames
            );
        }
        match capture::render(job) {
            Ok(r) => {
                let mut row = timings_json(name, &adapter, job, &r);
                if let Some(path) = image {
                    match capture::write_png(&r.image, path) {
                        Ok(()) => row["image"] = path.display().to_string().into(),
                        Err(e) => {
                            return fail(EXIT_RUNTIME, &format!("bench case '{name}': {e}"));
                        }
                    }
                }
                results.push(row);
            }
            Err(e) => return fail(EXIT_RUNTIME, &format!("bench case '{name}': {e}")),
        }
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::Value::Array(results)).unwrap_or_default()
        );
    } else {
        print!("{}", table(&adapter, &results));
    }
    EXIT_OK
}

/// The results as a text table: a row per case, then its passes' GPU times.
pub fn table(adapter: &str, results: &[serde_json::Value]) -> String {
    let mut s = format!("sandbox bench on {adapter}\n");
    s.push_str(&format!(
        "{:<28} {:<10} {:>9} {:>11}\n",
        "case", "scene", "size", "frame ms"
    ));
    for r in results {
        let size = format!("{}x{}", r["size"][0], r["size"][1]);
        let frame = r["frame_ms"]
            .as_f64()
            .map_or("-".into(), |v| format!("{v:.2}"));
        s.push_str(&format!(
            "{:<28} {:<10} {:>9} {:>11}\n",
            r["label"].as_str().unwrap_or(""),
            r["scene"].as_str().unwrap_or(""),
            size,
            frame
        ));
        for p in r["passes"].as_array().into_iter().flatten() {
            if let Some(g) = p["gpu_ms"].as_f64() {
                s.push_str(&format!(
                    "    {:<40} GPU {g:>9.3} ms\n",
                    p["name"].as_str().unwrap_or("")
                ));
            }
        }
        if let Some(path) = r["image"].as_str() {
            s.push_str(&format!("    {:<40} {path}\n", "image"));
        }
        for (name, v) in r["counters"].as_object().into_iter().flatten() {
            if let Some(v) = v.as_f64() {
                s.push_str(&format!("    {name:<40} {v:>13}\n"));
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sandbox::cli::tests::args;

    #[test]
    fn parses_names_and_options() {
        let a = parse(&args(
            "water.pool particles --json --frames 5 --size 320x180",
        ))
        .unwrap();
        assert_eq!(a.names, ["water.pool", "particles"]);
        assert!(a.json);
        assert_eq!((a.frames, a.size), (Some(5), Some((320, 180))));
        assert!(
            parse(&args("--frames 0"))
                .unwrap_err()
                .contains("1 to 100000")
        );
        assert!(
            parse(&args("--fast"))
                .unwrap_err()
                .contains("unknown option")
        );
        assert!(parse(&args("--size")).unwrap_err().contains("WIDTHxHEIGHT"));
        assert_eq!(
            parse(&args("--images out")).unwrap().images,
            Some("out".into())
        );
        assert!(parse(&args("--images")).unwrap_err().contains("folder"));
    }
}
