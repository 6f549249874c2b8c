//! The wall clock of the library's stage timings (extraction's
//! [`crate::extract::pipeline::StageSeconds`], recovery's [`crate::recover::PhaseSeconds`]):
//! std's monotonic clock natively, `Date.now()` in the browser, where std's `Instant` panics
//! (wasm32-unknown-unknown).

/// Seconds since an arbitrary origin.
pub(crate) fn now() -> f64 {
    #[cfg(target_arch = "wasm32")]
    {
        js_sys::Date::now() / 1000.0
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        static ORIGIN: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
        ORIGIN.get_or_init(std::time::Instant::now).elapsed().as_secs_f64()
    }
}

/// Runs `f`, storing its wall-clock seconds in `seconds`.
pub(crate) fn timed<T>(seconds: &mut f64, f: impl FnOnce() -> T) -> T {
    let start = now();
    let out = f();
    *seconds = now() - start;
    out
}
