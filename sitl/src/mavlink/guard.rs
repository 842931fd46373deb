//! The panic boundary of the link: [`contain`] runs one unit of hostile-input work (decoding one
//! datagram, handling one inbound message) so that a bug that panics on some input costs that one
//! input, not the process.
//!
//! It is a second line of defence: nothing from a socket should panic in the first place (the
//! fuzz targets in `fuzz/` look for such inputs). A contained panic is logged with `tracing`
//! (error level, with the panic's message) and the caller counts it and drops the input. The
//! process's panic hook still prints the panic and its location to stderr. Uses `std` and
//! `tracing` only.

use std::panic::{catch_unwind, AssertUnwindSafe};

/// Run `f`; if it panics, log `what` and the panic message and return `None` instead of
/// unwinding further. The caller counts the `None` and drops the input.
///
/// State that `f` mutated before panicking stays as it was at the panic (the handlers queue
/// replies and update counters; none of them leaves the flight software half-updated across a
/// request: a firmware `Request` is applied by one call).
pub fn contain<R>(what: &str, f: impl FnOnce() -> R) -> Option<R> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => Some(r),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "non-string panic payload".to_string());
            tracing::error!(what, panic = %msg, "input dropped: its handling panicked");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_closure_is_contained_and_the_next_one_runs() {
        let mut handled = 0u32;
        let mut dropped = 0u64;
        for i in 0..5 {
            let r = contain("test input", || {
                if i == 2 {
                    let v: Vec<u8> = Vec::new();
                    let _ = v[i]; // index out of bounds: panics
                }
                i * 10
            });
            match r {
                Some(v) => {
                    assert_eq!(v, i * 10);
                    handled += 1;
                }
                None => dropped += 1,
            }
        }
        assert_eq!((handled, dropped), (4, 1));
        assert_eq!(contain("string payload", || panic!("{}", 7)), None::<()>);
    }
}
