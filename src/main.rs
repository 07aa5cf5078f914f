//! The `sandbox` binary: parse the command line, then open the window or render headless.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    std::process::exit(graphics_sandbox::sandbox::cli::run(&args));
}
