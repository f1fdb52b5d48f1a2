//! Code compiled for the CPU at hand: AVX (VEX encoding, three-operand instructions) where
//! it has it, else the x86-64 baseline. The arithmetic is the same IEEE f64 either way, and
//! so are the results.

/// Work to be compiled twice, for AVX and for the baseline. Its `run` must be
/// `#[inline(always)]`: only what is inlined into the AVX copy is compiled for AVX (a
/// closure is not, and ran 12 % more instructions).
pub trait CpuTask {
    /// What the work returns.
    type Output;
    /// Does the work.
    fn run(self) -> Self::Output;
}

/// Runs `task` compiled with AVX enabled where the CPU has it, else as it is.
#[inline(always)]
pub fn with_best_cpu<T: CpuTask>(task: T) -> T::Output {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above).
        return unsafe { with_avx(task) };
    }
    task.run()
}

/// `task.run()` with AVX enabled.
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn with_avx<T: CpuTask>(task: T) -> T::Output {
    task.run()
}
