//! A panic in the window ends the process: the message is printed as Rust prints it, then a
//! line saying the sandbox stopped, and the process exits with [`EXIT_PANIC`]. Without this a
//! panic inside winit's event loop left a frozen window (the process alive, nothing redrawn).
//!
//! Panics that are caught on purpose stay survivable: inside [`catching`] (which
//! [`super::background::guarded`] uses for background jobs, model claims and openers) and on
//! Bevy's IO threads, where the asset server catches a loader's panic and reports a failed load.

use std::cell::Cell;
use std::sync::Once;

/// The exit status after a panic in the window (Rust's own status for a panicking `main`).
pub const EXIT_PANIC: i32 = 101;

/// What the user reads below the panic's message.
pub const STOPPED: &str = "the sandbox stopped after the internal error above (a panic); \
    the window is closed and nothing was saved since the last save or bookmark. \
    Please report the message above.";

thread_local! {
    static CATCHING: Cell<u32> = const { Cell::new(0) };
}

/// Runs `f` with its panics marked as caught by the caller (who must catch them): the hook then
/// leaves the process running.
pub fn catching<T>(f: impl FnOnce() -> T) -> T {
    struct Depth;
    impl Drop for Depth {
        fn drop(&mut self) {
            CATCHING.with(|c| c.set(c.get().saturating_sub(1)));
        }
    }
    CATCHING.with(|c| c.set(c.get() + 1));
    let _depth = Depth;
    f()
}

/// Is a panic on this thread now caught by someone who meant to?
pub fn panic_is_caught() -> bool {
    CATCHING.with(|c| c.get() > 0) || on_bevy_io_thread(std::thread::current().name())
}

/// Bevy names its IO pool's threads "IO Task Pool (N)"; its asset server catches the panics of
/// loaders that run there (a malformed glTF handed to Bevy's own loader).
fn on_bevy_io_thread(name: Option<&str>) -> bool {
    name.is_some_and(|n| n.starts_with("IO Task Pool"))
}

/// Installs the hook, once per process (the window calls it before its app runs).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            previous(info);
            if panic_is_caught() {
                return;
            }
            eprintln!("error: {STOPPED}");
            std::process::exit(EXIT_PANIC);
        }));
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_counts_as_caught_only_inside_catching_or_on_bevy_io_threads() {
        assert!(!panic_is_caught());
        assert!(catching(panic_is_caught));
        assert!(catching(|| catching(|| true)) && !panic_is_caught());
        // A panic unwinding out of `catching` leaves the count as it was.
        let _ = std::panic::catch_unwind(|| catching(|| panic!("inside")));
        assert!(!panic_is_caught());
        assert!(on_bevy_io_thread(Some("IO Task Pool (0)")));
        assert!(!on_bevy_io_thread(Some("Compute Task Pool (1)")));
        assert!(!on_bevy_io_thread(Some("main")) && !on_bevy_io_thread(None));
    }
}
