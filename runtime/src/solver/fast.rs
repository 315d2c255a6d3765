//! Approximations of `log2` and `exp2` for the step-size controller,
//! without calls (no `floor`, no recursion), so that they inline.
//! `pow` and `pow_ratio` are what the controller calls.

/// `x^e` for the controller's fractional exponents, x > 0 (an infinite error
/// gives infinity, 0 gives 0): `exp2(e log2 x)` with both to about 1e-4
/// relative. The controller multiplies the step by a safety factor of 0.9
/// anyway; what matters is that the factor is cheap (a few dozen
/// instructions instead of the 200 of two correctly rounded libm calls, once
/// per step) and the same on every platform (plain arithmetic).
#[inline]
pub(crate) fn pow(x: f64, e: f64) -> f64 {
    exp2(e * log2(x))
}

/// `a^p / b^q` for a, b > 0 with one exp2 (see [`pow`]).
#[inline]
pub(crate) fn pow_ratio(a: f64, p: f64, b: f64, q: f64) -> f64 {
    exp2(p * log2(a) - q * log2(b))
}

/// 2^54, to scale subnormals into the normal range.
const TWO_54: f64 = 18014398509481984.0;

/// `log2 x` for x > 0 (and +inf for +inf, -inf for 0): the exponent,
/// plus a quintic in the mantissa m in [1, 2) fitted to log2 m (error
/// below 1e-4 absolute).
#[inline]
fn log2(x: f64) -> f64 {
    if !(x > 0.0 && x < f64::INFINITY) {
        return if x == 0.0 {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
    }
    // Subnormals: scale into the normal range first.
    let (x, offset) = if x < f64::MIN_POSITIVE {
        (x * TWO_54, -54.0)
    } else {
        (x, 0.0)
    };
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    // Least-squares quintic of log2 on [1, 2] (error 3e-5).
    let p = -2.786812953866816
        + m * (5.046876044973777
            + m * (-3.492494279876412
                + m * (1.5939013634971746
                    + m * (-0.4048671744185487 + m * (0.043428907822058785)))));
    exponent as f64 + offset + p
}

/// `2^y` (0 below -1022, +inf above 1023): 2 to the integer part, times
/// a quartic in the fraction (error below 1e-5 relative).
#[inline]
fn exp2(y: f64) -> f64 {
    if y.is_nan() {
        return y;
    }
    if y < -1022.0 {
        return 0.0;
    }
    if y > 1023.0 {
        return f64::INFINITY;
    }
    // floor(y) without a call: truncation, one down for negatives.
    let truncated = y as i64;
    let n = truncated - i64::from((truncated as f64) > y);
    let f = y - n as f64;
    // Least-squares quartic of 2^f on [0, 1] (relative error 7e-6).
    let p = 1.0000072832543412
        + f * (0.6929312891618585
            + f * (0.24171026247088923 + f * (0.051666877430604045 + f * (0.013676531087915745))));
    f64::from_bits(((n + 1023) as u64) << 52) * p
}

#[cfg(test)]
mod tests {
    #[test]
    fn close_to_the_exact_functions() {
        let mut x = 1e-300;
        while x < 1e300 {
            let (l, e) = (super::log2(x), x.log2());
            assert!((l - e).abs() < 2e-4, "log2({x}) = {l} vs {e}");
            x *= 1.37;
        }
        let mut y = -1000.0;
        while y < 1000.0 {
            let (p, e) = (super::exp2(y), y.exp2());
            assert!((p / e - 1.0).abs() < 2e-5, "exp2({y}) = {p} vs {e}");
            y += 0.173;
        }
        assert_eq!(super::log2(f64::INFINITY), f64::INFINITY);
        assert_eq!(super::exp2(f64::NEG_INFINITY), 0.0);
        assert!((super::log2(f64::MIN_POSITIVE / 4.0) + 1024.0).abs() < 1e-4);
    }
}
