//! The floating-point environment of a thread while the kernels run: subnormals flushed.

/// Subnormal floats flushed to zero while it lives (x86-64: the MXCSR's FTZ and DAZ bits), then
/// the thread's mode restored. The closed form's products of near-zero quantities (e₂ and e₃ of
/// a link whose rank is below 3, Newton's iterates near 0) fall below f32's smallest normal
/// number, where x86 cores compute far slower: with them, the f32 twin ran slower than the f64
/// one. Flushed, they are 0 instead of values under 10⁻³⁸, far under the accuracy contract
/// (WGSL lets a GPU flush them too).
#[allow(unsafe_code)] // reading and writing the MXCSR
pub struct FlushSubnormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

#[allow(unsafe_code)]
impl FlushSubnormals {
    /// Flushes subnormals on this thread until the value is dropped.
    #[allow(deprecated)] // _mm_getcsr/_mm_setcsr: no other way to set the mode from Rust
    pub fn on_this_thread() -> FlushSubnormals {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            // SAFETY: SSE is part of x86-64; FTZ (bit 15) and DAZ (bit 6) change only how
            // subnormal results and inputs are treated, on this thread, until `drop`.
            let saved = unsafe { _mm_getcsr() };
            unsafe { _mm_setcsr(saved | 0x8040) };
            FlushSubnormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        FlushSubnormals {}
    }
}

#[allow(unsafe_code)]
impl Drop for FlushSubnormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the mode `new` read.
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::FlushSubnormals;
    use std::hint::black_box;

    fn half_of_smallest_normal() -> f32 {
        black_box(f32::MIN_POSITIVE) / black_box(2.0)
    }

    #[test]
    fn subnormals_flush_while_it_lives_and_in_threads_started_meanwhile() {
        assert!(half_of_smallest_normal() > 0.0);
        let started = {
            let _flush = FlushSubnormals::on_this_thread();
            assert_eq!(half_of_smallest_normal(), 0.0);
            // what a driver's worker thread, started with the device, inherits
            std::thread::spawn(half_of_smallest_normal)
        };
        assert_eq!(started.join().unwrap(), 0.0);
        assert!(half_of_smallest_normal() > 0.0, "the mode is restored");
    }
}
