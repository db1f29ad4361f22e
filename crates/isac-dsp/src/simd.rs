//! Run-time dispatch of hot loops to AVX2 and AVX-512 builds of the same code.
//!
//! [`multiversion!`](crate::multiversion) compiles one function body three
//! times: for the baseline target (SSE2 on x86_64), with AVX2 enabled and with
//! AVX-512 (F, BW, DQ, VL) enabled, and picks the widest build the CPU has.
//! The body is plain Rust: the compiler vectorizes it 8 or 16 lanes wide
//! instead of 4. Rust never contracts a multiply and an add into an FMA, so
//! element-wise loops give the same bits on every build; a body whose result
//! depends on the order of a reduction must keep that order explicit. Each
//! user tests the builds bit for bit.

/// Environment variable that, set to `baseline`, keeps every hot loop on its
/// baseline build, and set to `avx2`, off its AVX-512 build (to check on a
/// given machine that the builds agree).
pub const SIMD_ENV: &str = "ISAC_SIMD";

/// Whether the AVX2 builds are taken: the CPU has AVX2 and `ISAC_SIMD` is not
/// `baseline` (read once per process).
#[inline]
pub fn has_avx2() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        let wanted = std::env::var(SIMD_ENV).map_or(true, |v| v != "baseline");
        wanted && cpu_has_avx2()
    })
}

/// Whether the AVX-512 builds are taken: the CPU has AVX-512 F, BW, DQ and
/// VL and `ISAC_SIMD` is neither `baseline` nor `avx2` (read once per process).
#[inline]
pub fn has_avx512() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| {
        let wanted = std::env::var(SIMD_ENV).map_or(true, |v| v != "baseline" && v != "avx2");
        wanted && cpu_has_avx512()
    })
}

fn cpu_has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512bw")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

fn cpu_has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Ask for every cache line of `data` to be brought toward the core (to the
/// second-level cache) ahead of its use: a hint, no effect on any result,
/// nothing on targets other than x86_64. For memory that a later loop will
/// stream while the current one is busy computing.
#[inline]
pub fn prefetch_l2<T>(data: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T1};
        let p = data.as_ptr() as *const i8;
        let bytes = std::mem::size_of_val(data);
        let mut o = 0;
        while o < bytes {
            // SAFETY: SSE is part of every x86_64 target; a prefetch never
            // faults or writes, and the address stays inside `data`.
            unsafe { _mm_prefetch::<_MM_HINT_T1>(p.wrapping_add(o)) };
            o += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = data;
}

/// Define `fn $name(args) -> ret { body }` that runs an AVX2 build of `body`
/// when the CPU has AVX2, and `fn $baseline(args)` that always runs the
/// baseline build (for the bit-for-bit tests). Arguments are `name: Type`
/// pairs without patterns; the body must not use `self`.
#[macro_export]
macro_rules! multiversion {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident / $baseline:ident ($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)?
        $body:block
    ) => {
        $(#[$meta])*
        #[inline]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx512bw,avx512dq,avx512vl")]
                unsafe fn avx512($($arg: $ty),*) $(-> $ret)? {
                    $baseline($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $baseline($($arg),*)
                }
                if $crate::simd::has_avx512() {
                    // SAFETY: the CPU has AVX-512 F/BW/DQ/VL (checked at run time just above).
                    return unsafe { avx512($($arg),*) };
                }
                if $crate::simd::has_avx2() {
                    // SAFETY: the CPU has AVX2 (checked at run time just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            $baseline($($arg),*)
        }

        /// The baseline (non-AVX2) build of the function of the same name
        /// without the suffix; identical results, kept for tests.
        #[inline(always)]
        #[allow(dead_code)]
        $vis fn $baseline($($arg: $ty),*) $(-> $ret)? $body
    };
}

#[cfg(test)]
mod tests {
    crate::multiversion! {
        fn scaled_sum / scaled_sum_baseline(a: &[f32], b: &[f32], out: &mut [f32]) {
            for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
                *o = 0.5 * x - y * 3.25;
            }
        }
    }

    #[test]
    fn both_builds_agree_bit_for_bit() {
        let a: Vec<f32> = (0..1003).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..1003).map(|i| (i as f32 * 1.13).cos() * 1e3).collect();
        let (mut x, mut y) = (vec![0.0; 1003], vec![0.0; 1003]);
        scaled_sum(&a, &b, &mut x);
        scaled_sum_baseline(&a, &b, &mut y);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x), bits(&y));
        assert_eq!(x[10], 0.5 * a[10] - b[10] * 3.25);
    }
}
