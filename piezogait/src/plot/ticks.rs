//! Axis ticks every figure shares (issue 17). Log axes span whole decades, every decade is
//! labelled, and labels read as numbers a paper prints ("0.01", "1000", "1e5"), never as
//! plotters' default "100000.0". Linear axes keep plotters' ticks but label them with
//! [`linear`]: the shortest decimal that tells the ticks apart ("250", "0.25", "1e-5"),
//! never "250.0", "1.0" or "0.30000000000000004".

/// The smallest span of whole decades holding `[lo, hi]` (both > 0), at least one decade
/// wide, so that the data always lies between two labelled ticks.
pub fn decade_span(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = (lo.min(hi), lo.max(hi));
    let a = lo.log10().floor();
    let mut b = hi.log10().ceil();
    if b <= a {
        b = a + 1.0;
    }
    (10f64.powf(a), 10f64.powf(b))
}

/// The labelled ticks of a log axis over `[lo, hi]` (as [`decade_span`] gives it): every
/// decade, and 2 and 5 times each when the axis spans at most two decades (one or two
/// labels alone would not let a reader place a value).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (decade(lo), decade(hi));
    let fine = b - a <= 2;
    let mut v = Vec::new();
    for k in a..=b {
        let d = 10f64.powi(k);
        v.push(d);
        if fine && k < b {
            v.extend([2.0 * d, 5.0 * d]);
        }
    }
    v
}

/// The unlabelled grid lines of a log axis: 2..9 times each decade below `hi`.
pub fn log_minor(lo: f64, hi: f64) -> Vec<f64> {
    let (a, b) = (decade(lo), decade(hi));
    (a..b)
        .flat_map(|k| (2..10).map(move |m| f64::from(m) * 10f64.powi(k)))
        .collect()
}

/// The decade exponent of `v` (v a power of ten, up to rounding).
fn decade(v: f64) -> i32 {
    v.log10().round() as i32
}

/// A tick label: plain digits from 0.001 to 1000 ("0.01", "2", "500"), `1e5`-style outside
/// that (`2e-5`, `1e4`); no trailing ".0".
pub fn label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        // Ticks are 1, 2 or 5 times a power of ten: four significant digits say them exactly.
        let s = format!("{:.*}", (3 - a.log10().floor() as i32).max(0) as usize, v);
        trim(&s)
    } else {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        format!("{}e{e}", trim(&format!("{m:.2}")))
    }
}

/// The label formatter of a linear axis over `range` (`ch.x_range()`, `ch.y_range()`):
/// [`linear_label`] of each tick, for `x_label_formatter(&f)` / `y_label_formatter(&f)`.
pub fn linear(range: std::ops::Range<f64>) -> impl Fn(&f64) -> String {
    move |v| linear_label(*v, range.start, range.end)
}

/// A tick label of a linear axis over `[lo, hi]`. Plotters puts at most a few dozen ticks on
/// an axis, so they lie at least 1/1000 of the span apart: printing to that resolution tells
/// every two apart and drops the floating-point residue of their computation (a tick at
/// `-0.3 + 3·0.1` is "0"). Trailing zeros go. Plain digits when the axis's largest value is
/// from 0.001 to below 10⁴ (the range [`label`] prints plainly), `2.5e4` / `1e-5` form
/// otherwise, for every tick of the axis alike.
pub fn linear_label(v: f64, lo: f64, hi: f64) -> String {
    let span = (hi - lo).abs();
    if !(v.is_finite() && span.is_finite() && span > 0.0) {
        return label(v);
    }
    let res_exp = span.log10().floor() as i32 - 3;
    if (v / 10f64.powi(res_exp)).round() == 0.0 {
        return "0".to_owned();
    }
    let scale = lo.abs().max(hi.abs());
    if (1e-3..1e4).contains(&scale) {
        trim(&format!("{v:.*}", (-res_exp).max(0) as usize))
    } else {
        let e = v.abs().log10().floor() as i32;
        let s = format!("{v:.*e}", (e - res_exp).max(0) as usize);
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{e}", trim(m))
    }
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) -> bool {
        (a.0 / b.0 - 1.0).abs() < 1e-12 && (a.1 / b.1 - 1.0).abs() < 1e-12
    }

    #[test]
    fn the_span_is_whole_decades_around_the_data() {
        assert!(close(decade_span(0.04, 2592.5), (0.01, 10_000.0)));
        assert!(close(decade_span(30.5, 66.8), (10.0, 100.0)));
        // Data on a decade still gets one decade of axis.
        assert!(close(decade_span(100.0, 100.0), (100.0, 1000.0)));
    }

    /// Issue 17: the compare chart's bottom decade had no label and its ticks read
    /// "100000.0".
    #[test]
    fn every_decade_is_labelled_in_plain_or_e_form() {
        let (lo, hi) = decade_span(0.003, 51_850.8);
        let labels: Vec<String> = log_ticks(lo, hi).into_iter().map(label).collect();
        assert_eq!(
            labels,
            [
                "0.001", "0.01", "0.1", "1", "10", "100", "1000", "1e4", "1e5"
            ]
        );
        assert!(labels.iter().all(|l| !l.ends_with(".0")));
    }

    #[test]
    fn a_narrow_axis_gets_1_2_5_labels() {
        let (lo, hi) = decade_span(30.5, 250.5);
        let labels: Vec<String> = log_ticks(lo, hi).into_iter().map(label).collect();
        assert_eq!(labels, ["10", "20", "50", "100", "200", "500", "1000"]);
        assert_eq!(log_minor(lo, hi).len(), 16);
    }

    #[test]
    fn labels_read_as_printed_numbers() {
        assert_eq!(label(100_000.0), "1e5");
        assert_eq!(label(2e-5), "2e-5");
        assert_eq!(label(0.001), "0.001");
        assert_eq!(label(5000.0), "5000");
        assert_eq!(label(0.5), "0.5");
        assert_eq!(label(1.0), "1");
    }

    #[test]
    fn linear_labels_are_the_shortest_that_tell_ticks_apart() {
        assert_eq!(linear_label(250.0, 0.0, 300.0), "250");
        assert_eq!(linear_label(1.0, 0.0, 1.0), "1");
        assert_eq!(linear_label(0.1 + 0.2, 0.0, 1.0), "0.3");
        assert_eq!(linear_label(0.25, 0.0, 1.0), "0.25");
        assert_eq!(linear_label(-0.25, -1.0, 1.0), "-0.25");
        assert_eq!(linear_label(-0.3 + 3.0 * 0.1, -0.3, 0.3), "0");
        assert_eq!(linear_label(0.1, -0.3, 0.3), "0.1");
        assert_eq!(linear_label(1e-5, 0.0, 5e-5), "1e-5");
        assert_eq!(linear_label(2.5e-5, 0.0, 5e-5), "2.5e-5");
        assert_eq!(linear_label(15_000.0, 0.0, 20_000.0), "1.5e4");
        assert_eq!(linear_label(5_000.0, 0.0, 20_000.0), "5e3");
        assert_eq!(linear_label(0.0, 0.0, 20_000.0), "0");
        assert_eq!(linear_label(0.2255, 0.2, 0.25), "0.2255");
        // A degenerate axis still labels its one value.
        assert_eq!(linear_label(3.0, 3.0, 3.0), "3");
    }

    /// On the ticks plotters itself picks, every label is distinct, has no trailing ".0" and
    /// no floating-point residue (at most 7 characters).
    #[test]
    fn plotters_ticks_label_distinctly_and_briefly() {
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        let ranges = [
            (0.0, 300.0),
            (0.0, 1.0),
            (-0.3, 0.3),
            (0.0, 5e-5),
            (0.19, 0.26),
            (-12.5, 87.5),
            (0.0, 20_000.0),
            (1.1, 1.3),
        ];
        for (lo, hi) in ranges {
            for n in [5, 10, 20] {
                let ticks = RangedCoordf64::from(lo..hi).key_points(n);
                let labels: Vec<String> = ticks.iter().map(|&v| linear_label(v, lo, hi)).collect();
                let mut distinct = labels.clone();
                distinct.sort();
                distinct.dedup();
                assert_eq!(distinct.len(), labels.len(), "{lo}..{hi}: {labels:?}");
                for l in &labels {
                    assert!(!l.ends_with(".0") && l.len() <= 7, "{lo}..{hi}: {labels:?}");
                }
            }
        }
    }
}
