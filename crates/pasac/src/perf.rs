//! CPU speed switches: flushing denormals, and (feature `mimalloc`) an allocator re-export.

/// Sets the FTZ (flush-to-zero) and DAZ (denormals-are-zero) bits of the calling thread's MXCSR
/// on x86 / x86-64; a no-op elsewhere. Returns whether it did anything.
///
/// After some hundreds of updates Adam's moments of parameters with zero gradients (dead ReLU
/// units) decay into subnormal floats, on which x86 arithmetic is tens of times slower: the
/// optimiser step slowed from 0.75 to 2-3.4 ms per update at hidden 256 without this. Learning
/// is unaffected (subnormals are below 1.2e-38). The bits are per thread: call it on every thread
/// that runs tensor operations (the agent does, on the thread calling
/// [`update`](crate::Agent::update), when [`PasacConfig::flush_denormals`](crate::PasacConfig)
/// is set).
pub fn flush_denormals() -> bool {
    #[cfg(any(
        target_arch = "x86_64",
        all(target_arch = "x86", target_feature = "sse")
    ))]
    {
        // std deprecates these two intrinsics because changing MXCSR behind the compiler's back
        // can break code that assumes IEEE denormal semantics (and they cannot be used for
        // rounding-mode changes soundly). Setting FTZ/DAZ only makes results of operations on
        // subnormals zero, which no code in this process depends on; inline asm would be the
        // non-deprecated spelling of the same instruction pair.
        #[allow(deprecated)]
        {
            #[cfg(target_arch = "x86")]
            use std::arch::x86::{_mm_getcsr, _mm_setcsr};
            #[cfg(target_arch = "x86_64")]
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            // SAFETY: reading and writing MXCSR is always available with SSE; only the FTZ
            // (bit 15) and DAZ (bit 6) bits change.
            unsafe {
                _mm_setcsr(_mm_getcsr() | 0x8040);
            }
        }
        true
    }
    #[cfg(not(any(
        target_arch = "x86_64",
        all(target_arch = "x86", target_feature = "sse")
    )))]
    {
        false
    }
}

/// mimalloc, to install as the global allocator in a binary (feature `mimalloc`):
/// `#[global_allocator] static GLOBAL: pasac::perf::MiMalloc = pasac::perf::MiMalloc;`
#[cfg(feature = "mimalloc")]
pub use mimalloc::MiMalloc;

/// Limits the system OpenBLAS (feature `openblas-system`) to the calling thread's work: one
/// thread, like the rest of the crate's tensor code. Debian's OpenBLAS is the pthreads build,
/// which otherwise starts a pool per core. [`Agent::new`](crate::Agent::new) calls it; a no-op
/// without the feature. `OPENBLAS_NUM_THREADS=1` in the environment does the same.
pub fn single_threaded_blas() {
    #[cfg(feature = "openblas-system")]
    {
        unsafe extern "C" {
            fn openblas_set_num_threads(num_threads: std::os::raw::c_int);
        }
        // SAFETY: a plain setter of OpenBLAS's global thread count, linked in by the
        // `openblas-system` feature (blas-src / openblas-src link libopenblas).
        unsafe { openblas_set_num_threads(1) };
    }
}
