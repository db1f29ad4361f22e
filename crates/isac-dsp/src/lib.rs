//! Pure numeric kernels of the isac-uav sensing chain.
//!
//! No I/O, no configuration parsing, no allocation on the hot path: every
//! kernel is planned once (FFT plans, windows, chirps, CFAR multipliers) and
//! then processes slices into caller-owned buffers. A caller that breaks a
//! kernel's shape contract (wrong buffer length, out-of-range index) gets a
//! documented panic, as in RustFFT; numbers that come from users are checked
//! by the crates that parse them.
//!
//! | module | kernel |
//! |---|---|
//! | [`window`] | tapers (rect, Hann, Blackman-Harris) |
//! | [`cplx`] | interleaved-complex AVX2 kernels with the scalar reference's bits |
//! | [`deflate`] | rank-K slow-time subspace removal by power iteration |
//! | [`plans`] | FFT plans shared by the process (one per length) |
//! | [`zoom`] | zero-padded inverse DFT evaluated on a contiguous band of bins (chirp-z or full FFT) |
//! | [`gamma`] | order-statistic false-alarm integral and the closed-form OS-CFAR multiplier |
//! | [`cfar`] | exact 2-D OS-CFAR over a gate behind a provable screen |
//! | [`rectbound`] | the CFAR screen: the level of each cell's order statistic over its window's rectangle, from sliding histograms |
//! | [`nms`] | greedy non-maximum suppression with a cyclic Doppler axis |
//! | [`localmax`] | local-maximum NMS (a crossing survives only if nothing in its window is larger) |
//! | [`slowtime`] | slow-time low-pass of a deflation direction (no deflation ghost) |
//! | [`angle`] | interferometric azimuth / elevation on a planar array |
//! | [`beams`] | a zero-padded 2-D spatial DFT of a port snapshot: beam powers, peaks, directions |
//! | [`arrayfit`] | several plane waves in one array snapshot (alternating-projection ML, order test) |
//! | [`response`] | a windowed point echo's range x Doppler response (successive cancellation) |
//! | [`interp`] | sub-bin peak interpolation |
//! | [`sync`] | per-occasion timing / common-phase estimation against a reference |
//! | [`simd`] | run-time choice of an AVX2 build of a hot loop (same bits as the baseline) |
#![deny(missing_docs)]

pub mod angle;
pub mod arrayfit;
pub mod beams;
pub mod benchcases;
pub mod cfar;
pub mod cplx;
pub mod deflate;
pub mod gamma;
pub mod interp;
pub mod localmax;
pub mod nms;
pub mod plans;
pub mod rectbound;
pub mod response;
pub mod simd;
pub mod slowtime;
pub mod stagger;
pub mod sync;
pub mod window;
pub mod zoom;

pub use num_complex::Complex32;
