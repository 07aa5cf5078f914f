//! Background work that cannot take the app down: a job run on the task pool whose panic is
//! caught and comes back as an error naming the job, for the chapter to show as a toast while
//! the world stays as it was (a job's result is applied only when it succeeds); and the flag
//! by which the user cancels one ([`Cancel`]).

use bevy::tasks::{AsyncComputeTaskPool, Task};
use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A job's cancel switch: the panel's Cancel sets it, the job's loops look at it between
/// rows or slabs and stop, and the job comes back as `Err(cancelled(what))`.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// The flag itself, for the plain functions that take one.
    pub fn flag(&self) -> &AtomicBool {
        &self.0
    }
}

/// What a cancelled job reports: "WHAT cancelled; nothing was changed".
pub fn cancelled(what: &str) -> String {
    format!("{what} cancelled; nothing was changed")
}

/// The text of a panic's payload (`panic!("...")` gives a `&str` or a `String`).
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

/// Runs `job`, turning a panic into `Err("WHAT failed: an internal error (MESSAGE)")`.
pub fn guarded<T>(what: &str, job: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(|| super::panic_exit::catching(job))).map_err(|p| {
        format!(
            "{what} failed: an internal error ({}); nothing was changed",
            panic_message(p.as_ref())
        )
    })
}

/// [`guarded`] for a job that can fail by itself: its error and a panic come back alike.
pub fn guarded_result<T>(what: &str, job: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    guarded(what, job).and_then(|r| r)
}

/// Spawns `job` on the async compute pool, [`guarded_result`].
pub fn spawn_guarded<T: Send + 'static>(
    what: &'static str,
    job: impl FnOnce() -> Result<T, String> + Send + 'static,
) -> Task<Result<T, String>> {
    AsyncComputeTaskPool::get_or_init(Default::default)
        .spawn(async move { guarded_result(what, job) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_naming_the_job_and_its_message() {
        let e = guarded("loading the world", || -> u32 {
            panic!("index 9 out of range")
        })
        .unwrap_err();
        assert!(
            e.contains("loading the world failed") && e.contains("index 9 out of range"),
            "{e}"
        );
        let owned = guarded("x", || -> u32 { panic!("{}", String::from("owned")) }).unwrap_err();
        assert!(owned.contains("(owned)"), "{owned}");
        assert_eq!(guarded("x", || 7), Ok(7));
        assert_eq!(
            guarded_result("x", || -> Result<u8, String> { Err("bad file".into()) }),
            Err("bad file".into())
        );
    }

    #[test]
    fn a_spawned_job_that_panics_comes_back_as_an_error() {
        let task = spawn_guarded("meshing", || -> Result<u8, String> {
            panic!("attempt to multiply with overflow")
        });
        let r = bevy::tasks::block_on(task);
        assert!(
            r.as_ref()
                .is_err_and(|e| e.contains("meshing failed") && e.contains("overflow")),
            "{r:?}"
        );
    }
}
