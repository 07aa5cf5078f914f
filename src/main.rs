//! The `sandbox` binary: parse the command line, then open the window or render headless.

fn main() {
    let mut args = Vec::new();
    for a in std::env::args_os().skip(1) {
        match a.into_string() {
            Ok(s) => args.push(s),
            Err(raw) => {
                eprintln!(
                    "error: argument {raw:?} is not valid UTF-8; give names and paths in UTF-8"
                );
                std::process::exit(graphics_sandbox::sandbox::cli::EXIT_USAGE);
            }
        }
    }
    std::process::exit(graphics_sandbox::sandbox::cli::run(
        &args,
        graphics_sandbox::add_chapters,
    ));
}
