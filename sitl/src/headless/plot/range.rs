//! Axis ranges and tick labels: the y range fitted to the finite values of a chart, and tick
//! label text suited to a range.
//!
//! May use `std` only.

/// y range over the finite `y` of the points whose x lies in `x_range`, padded by 5 % of the
/// span; a flat signal gets a band of 5 % of its magnitude, an empty or zero one (-1, 1) resp.
/// (lo - 1, hi + 1).
pub fn fit_range<'a>(
    points: impl IntoIterator<Item = &'a (f64, f64)>,
    x_range: (f64, f64),
) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (x, y) in points {
        if y.is_finite() && *x >= x_range.0 && *x <= x_range.1 {
            lo = lo.min(*y);
            hi = hi.max(*y);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-12 || span == 0.0 {
        let pad = if mag > 0.0 { mag * 0.05 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Tick label text suited to the axis range `lo..hi`: scientific for tiny or huge values,
/// otherwise enough decimals for a tenth of the span with trailing zeros dropped; values that are
/// zero to within rounding print as "0".
pub fn tick_format(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let mag = lo.abs().max(hi.abs());
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let sci = !(1e-2..1e5).contains(&mag);
    let decimals = ((-(span / 10.0).log10()).ceil() + 1.0).clamp(0.0, 8.0) as usize;
    move |v: &f64| {
        if v.abs() <= span * 1e-9 {
            "0".to_string()
        } else if sci {
            format!("{v:.2e}")
        } else {
            let text = format!("{v:.decimals$}");
            if text.contains('.') {
                text.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                text
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        let f = tick_format(-2e-6, 3e-6);
        assert_eq!(f(&1e-6), "1.00e-6");
        assert_eq!(f(&0.0), "0");
        assert_eq!(f(&-2e-22), "0");
        let f = tick_format(0.0, 20.0);
        assert_eq!(f(&12.5), "12.5");
        assert_eq!(f(&15.0), "15");
        let f = tick_format(14.7, 15.22);
        assert_eq!(f(&15.05), "15.05");
        assert_eq!(f(&14.7), "14.7");
    }

    #[test]
    fn ranges() {
        let (lo, hi) = fit_range(&[(0.0, 0.0), (1.0, 0.0)], (0.0, 1.0));
        assert!(lo < 0.0 && hi > 0.0);
        assert_eq!(fit_range(&[(0.0, f64::NAN)], (0.0, 1.0)), (-1.0, 1.0));
        let (lo, hi) = fit_range(&[(0.0, 0.0), (1.0, 10.0), (5.0, 100.0)], (0.0, 1.0));
        assert_eq!((lo, hi), (-0.5, 10.5));
    }
}
