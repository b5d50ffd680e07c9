//! Flush denormal numbers to zero while the engine steps.
//!
//! The inverse of a banded mass matrix decays geometrically away from the
//! diagonal, so `M⁻¹ w` and the fill of a KKT factorisation carry long tails of
//! numbers below `1e-308`. On x86 every operation on such a *denormal* costs
//! ~100 ordinary ones: a 10 000-point rope with two fixed points stepped 9 ms
//! instead of 1 ms. Setting the FTZ and DAZ bits of MXCSR for the duration of a
//! step removes the cost; those values are 0 to double precision anyway. The
//! previous control word is restored afterwards, so the caller (e.g. NumPy in
//! the same thread) never sees the change.

/// Run `f` with denormals flushed to zero (x86-64; elsewhere `f` runs unchanged).
#[inline]
pub fn flush_denormals<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        /// FTZ (bit 15) and DAZ (bit 6) of MXCSR.
        const FTZ_DAZ: u32 = (1 << 15) | (1 << 6);
        let old = mxcsr::get();
        mxcsr::set(old | FTZ_DAZ);
        let out = f();
        mxcsr::set(old);
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        f()
    }
}

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod mxcsr {
    /// Read MXCSR.
    pub fn get() -> u32 {
        let mut v: u32 = 0;
        // SAFETY: stmxcsr writes 4 bytes to a valid, aligned local.
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut v, options(nostack, preserves_flags)) };
        v
    }
    /// Write MXCSR (only the rounding/flush/mask bits a caller read from `get`, plus FTZ/DAZ).
    pub fn set(v: u32) {
        // SAFETY: ldmxcsr reads 4 bytes from a valid local; the value is a control word read
        // from the CPU with only FTZ/DAZ possibly added, so no reserved bit is set.
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &v, options(nostack, preserves_flags, readonly)) };
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn denormals_flush_inside_and_not_outside() {
        let tiny = std::hint::black_box(1e-300_f64);
        let inside = super::flush_denormals(|| std::hint::black_box(tiny) * std::hint::black_box(1e-10));
        let outside = std::hint::black_box(tiny) * std::hint::black_box(1e-10);
        #[cfg(target_arch = "x86_64")]
        assert_eq!(inside, 0.0);
        assert!(outside > 0.0, "the caller's floating-point mode was not restored");
    }
}
