//! The instruction sets that the lanes of an ensemble ([`crate::ensemble::EnsembleOptions::lanes`])
//! run on, chosen when the program runs: one build serves every x86-64 processor and uses
//! AVX2 or AVX-512 where the processor has them.
//!
//! Every path computes the same operations in the same order, without fused multiply-adds,
//! so every path gives the same results bit for bit; they differ in speed only.
//!
//! The path is [`SimdPath::detect`]'s: AVX2 where the processor has it (also on processors
//! with AVX-512, where AVX2 measured faster: BENCHMARKS.md, "Lanes"), else the baseline,
//! unless the environment variable `SPRINGSAT_SIMD` names one (`baseline`, `avx2` or
//! `avx512`), which forces it (for tests and measurements; forcing a path the processor
//! lacks is an error).
//!
//! ```
//! use springsat::simd::SimdPath;
//!
//! let path = SimdPath::detect()?;
//! assert!(path.is_available());
//! assert!(SimdPath::available().contains(&path));
//! # Ok::<(), springsat::Error>(())
//! ```

// The one place where the crate calls functions compiled for instruction sets the target's
// baseline lacks, after checking that the processor has them, and where it views the lanes'
// arrays `[[f64; L]; N]` as `[Lanes<L>; N]` (the same layout, by `repr(transparent)`).
#![allow(unsafe_code)]

use crate::error::{Error, Result};
use crate::physics::Lanes;

/// The lanes' layout `y[i][lane]` as the physics layer's scalar: `N` numbers of `L` lanes,
/// without a copy.
#[inline(always)]
pub(crate) fn as_lanes<const L: usize, const N: usize>(y: &[[f64; L]; N]) -> &[Lanes<L>; N] {
    // SAFETY: `Lanes<L>` is `#[repr(transparent)]` over `[f64; L]`, so `[Lanes<L>; N]` and
    // `[[f64; L]; N]` have the same size, alignment and valid bit patterns; the borrow is
    // carried over unchanged.
    unsafe { &*(y as *const [[f64; L]; N]).cast::<[Lanes<L>; N]>() }
}

/// [`as_lanes`] for writing.
#[inline(always)]
pub(crate) fn as_lanes_mut<const L: usize, const N: usize>(
    y: &mut [[f64; L]; N],
) -> &mut [Lanes<L>; N] {
    // SAFETY: as in `as_lanes`; the exclusive borrow is carried over unchanged.
    unsafe { &mut *(y as *mut [[f64; L]; N]).cast::<[Lanes<L>; N]>() }
}

/// The environment variable that forces a [`SimdPath`].
pub const SIMD_ENVIRONMENT_VARIABLE: &str = "SPRINGSAT_SIMD";

/// An instruction set the lanes are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimdPath {
    /// The target's baseline (SSE2 on x86-64: two lanes per instruction), on any processor.
    Baseline,
    /// AVX2 (four lanes per instruction), on x86-64 processors that have AVX2 and FMA.
    Avx2,
    /// AVX-512 (eight lanes per instruction), on x86-64 processors that have AVX-512F.
    Avx512,
}

impl SimdPath {
    /// Every path, narrowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Baseline, SimdPath::Avx2, SimdPath::Avx512];

    /// The name `SPRINGSAT_SIMD` takes for this path.
    pub const fn as_str(self) -> &'static str {
        match self {
            SimdPath::Baseline => "baseline",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// The path named `name` (`"baseline"`, `"avx2"` or `"avx512"`).
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming [`SIMD_ENVIRONMENT_VARIABLE`] for any other name.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|path| path.as_str() == name)
            .ok_or_else(|| Error::InvalidSetting {
                name: SIMD_ENVIRONMENT_VARIABLE,
                rule: format!("must be one of baseline, avx2, avx512; got {name:?}"),
            })
    }

    /// Whether this processor can run the path.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(not(target_arch = "x86_64"))]
            SimdPath::Avx2 | SimdPath::Avx512 => false,
        }
    }

    /// The paths this processor can run, narrowest first.
    pub fn available() -> Vec<SimdPath> {
        Self::ALL
            .into_iter()
            .filter(|path| path.is_available())
            .collect()
    }

    /// The path lanes run on: the one `SPRINGSAT_SIMD` names if it is set, else
    /// [`SimdPath::Avx2`] if this processor has it, else [`SimdPath::Baseline`].
    ///
    /// # Errors
    /// [`Error::InvalidSetting`] naming [`SIMD_ENVIRONMENT_VARIABLE`] when it names no path,
    /// or a path this processor cannot run.
    pub fn detect() -> Result<Self> {
        match std::env::var(SIMD_ENVIRONMENT_VARIABLE) {
            Ok(name) if !name.is_empty() => {
                let path = Self::from_name(&name)?;
                if path.is_available() {
                    Ok(path)
                } else {
                    Err(Error::InvalidSetting {
                        name: SIMD_ENVIRONMENT_VARIABLE,
                        rule: format!(
                            "asks for {name}, which this processor lacks; it can run {}",
                            Self::available()
                                .iter()
                                .map(|p| p.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
                }
            }
            _ => Ok(if SimdPath::Avx2.is_available() {
                SimdPath::Avx2
            } else {
                SimdPath::Baseline
            }),
        }
    }

    /// Runs `kernel` compiled for this path.
    ///
    /// # Panics
    /// Never on a path that [`SimdPath::is_available`]; on any other path, panics rather than
    /// run instructions the processor lacks.
    #[inline]
    pub(crate) fn run<K: Kernel>(self, kernel: K) -> K::Output {
        match self {
            SimdPath::Baseline => kernel.run(),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                assert!(
                    self.is_available(),
                    "AVX2 is not available on this processor"
                );
                // SAFETY: the processor has AVX2 and FMA (asserted just above), the features
                // `run_avx2` is compiled with.
                unsafe { run_avx2(kernel) }
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                assert!(
                    self.is_available(),
                    "AVX-512 is not available on this processor"
                );
                // SAFETY: the processor has AVX-512F, AVX2 and FMA (asserted just above), the
                // features `run_avx512` is compiled with.
                unsafe { run_avx512(kernel) }
            }
            #[cfg(not(target_arch = "x86_64"))]
            SimdPath::Avx2 | SimdPath::Avx512 => {
                panic!("{} is not available on this processor", self.as_str())
            }
        }
    }
}

/// A computation compiled once per [`SimdPath`]: its `run` must be `#[inline(always)]`, so
/// that it is compiled inside each path's function, for that path's instructions.
pub(crate) trait Kernel {
    /// What the computation returns.
    type Output;
    /// The computation.
    fn run(self) -> Self::Output;
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn run_avx512<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for path in SimdPath::ALL {
            assert_eq!(SimdPath::from_name(path.as_str()).unwrap(), path);
        }
        let error = SimdPath::from_name("sse9").unwrap_err();
        assert!(error.to_string().contains("SPRINGSAT_SIMD"), "{error}");
        assert!(error.to_string().contains("sse9"), "{error}");
    }

    #[test]
    fn the_baseline_is_always_available() {
        assert!(SimdPath::Baseline.is_available());
        assert_eq!(SimdPath::available()[0], SimdPath::Baseline);
    }
}
