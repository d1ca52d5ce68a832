//! Small plotters helpers shared by the simulator's and the gait's figures.
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The y range `(lo, hi)` of the finite values, padded by 5 % (at least
/// 1e-6), or `(-1, 1)` when there is none: a flat or empty curve still
/// gets a drawable axis.
pub fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        (lo, hi) = (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// Draw each named curve in its colour (cycling through `colors`) with a
/// legend entry, then the legend box.
pub fn labelled_lines<'c, DB, I, P>(
    chart: &mut ChartContext<'c, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    curves: I,
    colors: &[RGBColor],
    width: u32,
) -> Result<(), String>
where
    DB: DrawingBackend + 'c,
    I: IntoIterator<Item = (&'c str, P)>,
    P: IntoIterator<Item = (f64, f64)>,
{
    for (k, (name, pts)) in curves.into_iter().enumerate() {
        let c = colors[k % colors.len()];
        chart
            .draw_series(LineSeries::new(pts, c.stroke_width(width)))
            .map_err(|e| e.to_string())?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], c));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::padded_range;

    #[test]
    fn padded_range_skips_non_finite_values_and_handles_empty_input() {
        let (lo, hi) = padded_range([1.0, f64::NAN, 3.0]);
        assert!((lo - 0.9).abs() < 1e-12 && (hi - 3.1).abs() < 1e-12);
        assert_eq!(padded_range([f64::NAN]), (-1.0 - 0.1, 1.0 + 0.1));
        let (lo, hi) = padded_range([2.0, 2.0]);
        assert!(lo < 2.0 && hi > 2.0);
    }
}
