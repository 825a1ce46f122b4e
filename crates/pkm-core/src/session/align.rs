//! Aligning signals recorded on their own clocks: the latest row at or before a time, linear
//! interpolation between rows, and the lag that best aligns two signals.

/// Index of the latest of `times` (sorted) at or before `t`.
pub fn at_or_before(times: &[f64], t: f64) -> Option<usize> {
    times.partition_point(|&x| x <= t).checked_sub(1)
}

/// Linear interpolation of four-column rows at each of `queries` (sorted ascending), in one
/// pass; `None` outside the rows' time span.
pub fn interpolate_sorted(
    times: &[f64],
    rows: &[[f64; 4]],
    queries: &[f64],
) -> Vec<Option<[f64; 4]>> {
    let mut out = Vec::with_capacity(queries.len());
    let mut k = 0usize;
    for &t in queries {
        if times.is_empty() || t < times[0] || t > times[times.len() - 1] {
            out.push(None);
            continue;
        }
        while k + 1 < times.len() && times[k + 1] < t {
            k += 1;
        }
        if k + 1 >= times.len() || times[k + 1] == times[k] {
            out.push(Some(rows[k]));
            continue;
        }
        let w = ((t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
        let (a, b) = (rows[k], rows[k + 1]);
        out.push(Some(std::array::from_fn(|i| a[i] + w * (b[i] - a[i]))));
    }
    out
}

/// Per-column rms and max |·| of `target − interpolated(source at t + lag)` over the rows of
/// `target` whose shifted time lies inside `source`'s span, with the number of rows used.
pub fn difference_stats(
    target_t: &[f64],
    target: &[[f64; 4]],
    source_t: &[f64],
    source: &[[f64; 4]],
    lag_s: f64,
) -> ([f64; 4], [f64; 4], usize) {
    let shifted: Vec<f64> = target_t.iter().map(|t| t + lag_s).collect();
    let at = interpolate_sorted(source_t, source, &shifted);
    let mut sq = [0.0; 4];
    let mut max = [0.0f64; 4];
    let mut n = 0usize;
    for (row, s) in target.iter().zip(&at) {
        let Some(s) = s else { continue };
        n += 1;
        for i in 0..4 {
            let d = row[i] - s[i];
            sq[i] += d * d;
            max[i] = max[i].max(d.abs());
        }
    }
    let rms = sq.map(|s| {
        if n > 0 {
            (s / n as f64).sqrt()
        } else {
            f64::NAN
        }
    });
    (rms, max, n)
}

/// Most target rows a lag search compares: a longer recording is searched on every k-th row
/// (a lag is a property of the whole recording; 20,000 rows are over three minutes at 100 Hz).
pub const LAG_SEARCH_ROWS: usize = 20_000;

/// The lag in `[-max_lag_s, max_lag_s]` (to 1 ms) that minimizes the mean square of
/// `target(t) − source(t + lag)` over the four columns: a 10 ms scan, then 1 ms around the best,
/// on at most [`LAG_SEARCH_ROWS`] evenly spread target rows.
pub fn best_lag(
    target_t: &[f64],
    target: &[[f64; 4]],
    source_t: &[f64],
    source: &[[f64; 4]],
    max_lag_s: f64,
) -> f64 {
    let stride = target_t.len().div_ceil(LAG_SEARCH_ROWS).max(1);
    let (target_t, target): (Vec<f64>, Vec<[f64; 4]>) = target_t
        .iter()
        .zip(target)
        .step_by(stride)
        .map(|(t, r)| (*t, *r))
        .unzip();
    let (target_t, target) = (&target_t[..], &target[..]);
    let cost = |lag: f64| {
        let (rms, _, n) = difference_stats(target_t, target, source_t, source, lag);
        if n == 0 {
            f64::INFINITY
        } else {
            rms.iter().map(|r| r * r).sum::<f64>()
        }
    };
    let scan = |centre: f64, step: f64, half: i64| {
        (-half..=half)
            .map(|k| centre + k as f64 * step)
            .filter(|l| l.abs() <= max_lag_s + 1e-12)
            .map(|l| (l, cost(l)))
            .fold(
                (centre, f64::INFINITY),
                |b, c| if c.1 < b.1 { c } else { b },
            )
    };
    let coarse = scan(0.0, 0.01, (max_lag_s / 0.01).round() as i64);
    let fine = scan(coarse.0, 0.001, 10);
    (fine.0 * 1000.0).round() / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_lag_recover_a_shift() {
        let times: Vec<f64> = (0..500).map(|k| k as f64 * 0.01).collect();
        let f = |t: f64| [t.sin(), (2.0 * t).cos(), t, 0.5 * t * t];
        let rows: Vec<[f64; 4]> = times.iter().map(|&t| f(t)).collect();
        assert_eq!(at_or_before(&times, 0.015), Some(1));
        assert_eq!(at_or_before(&times, 0.02), Some(2));
        assert_eq!(at_or_before(&times, -0.1), None);
        let q = interpolate_sorted(&times, &rows, &[0.005, 4.99, 5.5]);
        assert!((q[0].unwrap()[2] - 0.005).abs() < 1e-12);
        assert!(q[1].is_none() || q[1].unwrap()[2] <= 4.99 + 1e-12);
        assert!(q[2].is_none());
        // A target that is the source 0.137 s earlier: source(t + 0.137) = target(t).
        let target_t: Vec<f64> = (0..300).map(|k| 0.5 + k as f64 * 0.0097).collect();
        let target: Vec<[f64; 4]> = target_t.iter().map(|&t| f(t + 0.137)).collect();
        let lag = best_lag(&target_t, &target, &times, &rows, 0.5);
        assert!((lag - 0.137).abs() <= 0.001, "{lag}");
    }
}
