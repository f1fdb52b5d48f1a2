//! Code compiled for the CPU at hand: AVX (VEX encoding, three-operand instructions) where
//! it has it, else the x86-64 baseline. The arithmetic is the same IEEE f64 either way, and
//! so are the results.

/// Runs `f` compiled with AVX enabled where the CPU has it, else as it is. `f` is inlined
/// into the AVX copy, and whatever it inlines with it.
#[inline(always)]
pub fn with_best_cpu<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above).
        return unsafe { with_avx(f) };
    }
    f()
}

/// `f()` with AVX enabled.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn with_avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}
