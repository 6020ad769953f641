//! Branch-free f64 elementary functions for the link kernel.
//!
//! libm's `atan2`/`exp`/`ln`/`cos` are opaque calls, so a loop over UAVs that uses them cannot be
//! vectorised. These versions are plain arithmetic plus selects and bit tricks, so LLVM turns the
//! kernel loops into SIMD code. They use no fused multiply-add: every lane rounds exactly like the
//! scalar code, so results are bit-identical whichever instruction set the dispatcher picks.
//! Accuracy is within a few ulp of libm over the domains the kernel uses (tested below), far
//! inside the 1e-6 dB budget the numpy reference checks.

// Coefficients keep the digits Cephes / musl publish them with, so they can be checked against the source.
#![allow(clippy::excessive_precision)]

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, LOG2_E, PI};

/// 1.5·2^52: adding it rounds a double of magnitude < 2^51 to an integer held in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// High part of ln 2 with trailing zero bits, so k·LN2_HI is exact for |k| < 2^20 (Cody-Waite).
const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
/// ln 2 − LN2_HI.
const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
/// Low bits of π/2 lost in its f64 rounding (Cephes MOREBITS).
const PIO2_LO: f64 = 6.123_233_995_736_765_886_130e-17;

/// `if c { a } else { b }` that LLVM lowers to a blend.
#[inline(always)]
pub(crate) fn select(c: bool, a: f64, b: f64) -> f64 {
    if c { a } else { b }
}

/// Minimum that lowers to one `minpd` (no NaN special-casing, unlike `f64::min`).
#[inline(always)]
pub(crate) fn min(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// Maximum that lowers to one `maxpd`.
#[inline(always)]
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// e^x for finite x; saturates to the f64 range ends instead of returning 0/∞.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    let x = max(min(x, 709.0), -708.0);
    let t = x * LOG2_E + ROUND_MAGIC;
    let k = t - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO; // |r| ≤ ln2/2
    // Taylor to r^13: the r^14/14! remainder is < 5e-18 for |r| ≤ 0.347.
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    // 2^k from the integer sitting in t's low bits: k + 1023 into the exponent field.
    let k_bits = t.to_bits().wrapping_sub(ROUND_MAGIC.to_bits());
    p * f64::from_bits(k_bits.wrapping_add(1023) << 52)
}

/// Natural log for positive, normal, finite x (the kernel never passes anything else).
#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    // Split x = 2^k·m with m in [√½, √2) (musl's offset trick, on all 64 bits).
    const SQRT_HALF_BITS: u64 = 0x3fe6_a09e_667f_3bcd;
    let ix = x
        .to_bits()
        .wrapping_add(0x3ff0_0000_0000_0000 - SQRT_HALF_BITS);
    // Exponent field to f64 without an int->float instruction (none is vectorisable on AVX2).
    let k = f64::from_bits((ix >> 52) | 0x4330_0000_0000_0000) - (4_503_599_627_370_496.0 + 1023.0);
    let m = f64::from_bits((ix & 0x000f_ffff_ffff_ffff) + SQRT_HALF_BITS);
    let f = m - 1.0; // exact (Sterbenz)
    let s = f / (m + 1.0); // |s| ≤ 0.1716
    let z = s * s;
    // ln m = 2·atanh s = 2s(1 + z/3 + z²/5 + …); the z^11/23 term is < 1e-18.
    let mut p = 1.0 / 23.0;
    p = p * z + 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z + 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z + 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z + 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z + 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    let two_s = s + s;
    k * LN2_HI + (two_s + two_s * z * p + k * LN2_LO)
}

/// log2 for positive normal finite x.
#[inline(always)]
pub(crate) fn log2(x: f64) -> f64 {
    ln(x) * LOG2_E
}

/// cos x for |x| ≤ π (the array-factor phase ψ never leaves that range).
#[inline(always)]
pub(crate) fn cos_small(x: f64) -> f64 {
    let z = x * x;
    // Taylor to x^32: the x^34/34! remainder is < 1e-20 at |x| = π.
    const C: [f64; 16] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
        -1.0 / 6_402_373_705_728_000.0,
        1.0 / 2_432_902_008_176_640_000.0,
        -1.0 / 1_124_000_727_777_607_680_000.0,
        1.0 / 620_448_401_733_239_439_360_000.0,
        -1.0 / 403_291_461_126_605_635_584_000_000.0,
        1.0 / 304_888_344_611_713_860_501_504_000_000.0,
        -1.0 / 265_252_859_812_191_058_636_308_480_000_000.0,
        1.0 / 263_130_836_933_693_530_167_218_012_160_000_000.0,
    ];
    let mut p = C[15];
    let mut i = 15;
    while i > 0 {
        i -= 1;
        p = p * z + C[i];
    }
    p * z + 1.0
}

/// atan2(y, x) in (−π, π], with atan2(±0, ±0) = 0 (a UAV straight above a mast has no azimuth).
#[inline(always)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    // Cephes atan: x + x³P(x²)/Q(x²) on [0, 0.66]; larger ratios use atan t = π/4 + atan((t−1)/(t+1)).
    const P: [f64; 5] = [
        -8.750_608_600_031_904_122_785e-1,
        -1.615_753_718_733_365_076_637e1,
        -7.500_855_792_314_704_667_340e1,
        -1.228_866_684_490_136_173_410e2,
        -6.485_021_904_942_025_371_773e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306_297_962e1,
        1.650_270_098_316_988_542_046e2,
        4.328_810_604_912_902_668_951e2,
        4.853_903_996_359_136_964_868e2,
        1.945_506_571_482_613_964_425e2,
    ];
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay > ax;
    let lo = min(ax, ay);
    let hi = max(ax, ay);
    let big = lo > 0.66 * hi;
    let num = select(big, lo - hi, lo);
    let den = select(big, lo + hi, select(hi == 0.0, 1.0, hi));
    let t = num / den;
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let mut r = t + t * z * (p / q);
    r += select(big, FRAC_PI_4 + 0.5 * PIO2_LO, 0.0);
    r = select(swap, (FRAC_PI_2 - r) + PIO2_LO, r);
    r = select(x < 0.0, (PI - r) + 2.0 * PIO2_LO, r);
    select(y < 0.0, -r, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / (b.abs() * f64::EPSILON).max(f64::MIN_POSITIVE)).abs()
    }

    #[test]
    fn exp_matches_std() {
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            let x = -700.0 + 1400.0 * f64::from(i) / 200_000.0;
            worst = worst.max(ulps(exp(x), x.exp()));
        }
        assert!(worst < 4.0, "exp worst {worst} ulp");
        assert_eq!(exp(0.0), 1.0);
    }

    #[test]
    fn ln_matches_std() {
        let mut worst: f64 = 0.0;
        for i in 0..200_001 {
            // Log-spaced over 1e-300 .. 1e300, plus a fine sweep around 1 where ln → 0.
            let x = 10f64.powf(-300.0 + 600.0 * f64::from(i) / 200_000.0);
            let near1 = 1.0 + (f64::from(i) - 100_000.0) * 1e-6;
            let ref_x = x.ln();
            let err = ((ln(x) - ref_x).abs()) / (ref_x.abs().max(1.0) * f64::EPSILON);
            worst = worst.max(err).max(ulps(ln(near1), near1.ln()));
        }
        assert!(worst < 4.0, "ln worst {worst} ulp");
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn cos_matches_std_on_its_domain() {
        let mut worst: f64 = 0.0;
        for i in 0..100_001 {
            let x = -PI + 2.0 * PI * f64::from(i) / 100_000.0;
            worst = worst.max((cos_small(x) - x.cos()).abs());
        }
        // Terms up to π⁴/24 ≈ 4 cancel near |x| = π, so allow a few ulp of 4.
        assert!(worst < 8.0 * f64::EPSILON, "cos worst abs error {worst}");
    }

    #[test]
    fn atan2_matches_std_all_quadrants() {
        let mut worst: f64 = 0.0;
        for i in 0..720 {
            for r in [1e-3, 1.0, 7.5, 1e4] {
                let a = f64::from(i) * 0.5_f64.to_radians() + 1e-3;
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(
            worst < 4.0 * f64::EPSILON * PI,
            "atan2 worst abs error {worst}"
        );
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(-2.0, 0.0), -FRAC_PI_2);
    }
}
