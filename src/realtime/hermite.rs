//! The cubic Hermite interpolant on s ∈ [0, 1] through values y0, y1 with slopes d0, d1 (per
//! unit of the interval, i.e. a step's length times the rate): what the real-time engine knows
//! inside a step from its two ends. The stepper locates the lift switch (ω_z = 0) on it
//! ([`root`]); the wingbeat tracker the stroke minimum ([`minimum`]) and the part of a step's
//! integral before it ([`value`] of the running integral).

/// The interpolant at `s`.
#[inline]
pub fn value(y0: f64, d0: f64, y1: f64, d1: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * d0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * d1
}

/// The root in (0, 1) of the interpolant, `y0` and `y1` of opposite signs, by the Illinois
/// variant of regula falsi; None if it does not settle strictly inside.
pub fn root(y0: f64, d0: f64, y1: f64, d1: f64) -> Option<f64> {
    let p = |s: f64| value(y0, d0, y1, d1, s);
    let (mut a, mut b) = (0.0_f64, 1.0_f64);
    let (mut fa, mut fb) = (y0, y1);
    let product = fa * fb;
    if product.is_nan() || product >= 0.0 {
        return None;
    }
    let scale = y0.abs() + y1.abs();
    for _ in 0..100 {
        let s = (a * fb - b * fa) / (fb - fa);
        let fs = p(s);
        if !fs.is_finite() {
            return None;
        }
        if fs * fb < 0.0 {
            a = b;
            fa = fb;
            b = s;
            fb = fs;
        } else {
            b = s;
            fb = fs;
            fa *= 0.5;
        }
        if (b - a).abs() < 1e-13 || fs.abs() <= 1e-15 * scale {
            break;
        }
    }
    let s = b;
    (s > 1e-9 && s < 1.0 - 1e-9).then_some(s)
}

/// Where in [0, 1] the interpolant has its minimum, for slopes d0 < 0 ≤ d1: the root of its
/// derivative, a quadratic q(s) with q(0) = d0 < 0 ≤ q(1) = d1, so exactly one root lies in
/// [0, 1]. Third order in the step, where the linear interpolation of the slope (the fallback
/// for data that give no root) is second.
pub fn minimum(y0: f64, d0: f64, y1: f64, d1: f64) -> f64 {
    let linear = d0 / (d0 - d1);
    let dp = y1 - y0;
    // q(s) = a s² + b s + c.
    let a = 3.0 * (d0 + d1) - 6.0 * dp;
    let b = 6.0 * dp - 4.0 * d0 - 2.0 * d1;
    let c = d0;
    let inside = |s: f64| s.is_finite() && (0.0..=1.0).contains(&s);
    let s = if a.abs() <= 1e-12 * (b.abs() + c.abs()) {
        -c / b
    } else {
        let disc = b * b - 4.0 * a * c;
        // The two roots without cancellation; the one in [0, 1] (the nearer to the linear
        // estimate should rounding put both there).
        let r = -0.5 * (b + b.signum() * disc.max(0.0).sqrt());
        match (r / a, c / r) {
            (s1, s2) if inside(s1) && inside(s2) => {
                if (s1 - linear).abs() <= (s2 - linear).abs() {
                    s1
                } else {
                    s2
                }
            }
            (s1, _) if inside(s1) => s1,
            (_, s2) => s2,
        }
    };
    if inside(s) { s } else { linear }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interpolant_reproduces_a_cubic() {
        let p = |s: f64| 0.7 * s * s * s - 1.3 * s * s + 0.2 * s - 0.4;
        let dp = |s: f64| 2.1 * s * s - 2.6 * s + 0.2;
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            assert!((value(p(0.0), dp(0.0), p(1.0), dp(1.0), s) - p(s)).abs() < 1e-15);
        }
    }

    #[test]
    fn root_finds_the_root_of_the_cubic() {
        // p(s) = (s − 0.3)(s + 1)(s − 2): p(0) = 0.6, p(1) = −1.4, p'(0) = −1.3, p'(1) = −2.3.
        // Its only root in (0, 1) is 0.3.
        let p = |s: f64| (s - 0.3) * (s + 1.0) * (s - 2.0);
        let dp = |s: f64| 3.0 * s * s - 2.6 * s - 1.7;
        let s = root(p(0.0), dp(0.0), p(1.0), dp(1.0)).expect("a root");
        assert!((s - 0.3).abs() < 1e-12, "{s}");
        // No sign change, or non-finite data: no root.
        assert_eq!(root(1.0, 0.0, 2.0, 0.0), None);
        assert_eq!(root(f64::NAN, 0.0, -1.0, 0.0), None);
        assert_eq!(root(0.0, 1.0, -1.0, 0.0), None);
    }

    #[test]
    fn the_minimum_of_a_cubic_is_exact() {
        // φ(t) = (t − 0.37)² (t + 2) on a step [0, 0.5]: minimum at 0.37 (the other stationary
        // point, −1.08, is outside), φ̇ = (t − 0.37)(3t + 3.63); slopes per unit of the step.
        let phi = |t: f64| (t - 0.37) * (t - 0.37) * (t + 2.0);
        let rate = |t: f64| (t - 0.37) * (3.0 * t + 3.63);
        let h = 0.5;
        let s = minimum(phi(0.0), h * rate(0.0), phi(h), h * rate(h));
        assert!((s * h - 0.37).abs() < 1e-12, "{}", s * h);
        // A quadratic (a = 0): the linear case, also exact.
        let s = minimum(1.0, -2.0, 1.0, 2.0);
        assert!((s - 0.5).abs() < 1e-15);
        // Non-finite data falls back to the linear interpolation of the slope, inside [0, 1].
        let s = minimum(f64::NAN, -1.0, 0.0, 3.0);
        assert!((s - 0.25).abs() < 1e-15);
    }
}
