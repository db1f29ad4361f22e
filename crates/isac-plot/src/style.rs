//! Shared look of every figure: the embedded font, colours by identity, a
//! heat colour map, and the conversion of plotters' errors.

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::sync::Once;

/// Register DejaVu Sans (embedded) as plotters' `sans-serif`; idempotent.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_err() {
            tracing::error!("plot: the embedded font did not load; figures will lack text");
        }
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A plotters error as an anyhow error.
pub fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// The colour of identity `id` (tracks by id, SAPIENT objects by hash):
/// ten hues, then the same ten lighter, indexed by `id` modulo 20, so
/// neighbouring ids differ in hue. The dashboard uses the same palette.
pub fn id_colour(id: u64) -> RGBColor {
    const P: [(u8, u8, u8); 20] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (23, 190, 207),
        (188, 189, 34),
        (127, 127, 127),
        (107, 174, 214),
        (253, 174, 107),
        (116, 196, 118),
        (242, 142, 140),
        (188, 168, 216),
        (196, 156, 148),
        (247, 182, 210),
        (127, 216, 227),
        (219, 219, 141),
        (176, 176, 176),
    ];
    let (r, g, b) = P[(id % P.len() as u64) as usize];
    RGBColor(r, g, b)
}

/// The colour of a truth target (by its index in the scenario).
pub fn truth_colour(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 5] = [
        (60, 60, 60),
        (120, 60, 0),
        (0, 90, 120),
        (110, 0, 110),
        (0, 110, 40),
    ];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

/// A stable small number for a string id (FNV-1a), for colours.
pub fn hash_id(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x1000_0000_01b3);
    }
    h
}

/// `c` faded towards white: `alpha` 1 is `c`, 0 is white.
pub fn fade(c: RGBColor, alpha: f64) -> RGBColor {
    let a = alpha.clamp(0.0, 1.0);
    let mix = |v: u8| (255.0 - (255.0 - v as f64) * a).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// A perceptually ordered dark-blue -> green -> yellow map of `v` in [0, 1].
pub fn heat(v: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 5] = [
        (0.0, (68.0, 1.0, 84.0)),
        (0.25, (59.0, 82.0, 139.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (0.75, (94.0, 201.0, 98.0)),
        (1.0, (253.0, 231.0, 37.0)),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    for w in STOPS.windows(2) {
        let (a, ca) = w[0];
        let (b, cb) = w[1];
        if v <= b {
            let f = (v - a) / (b - a);
            let l = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
            return RGBColor(l(ca.0, cb.0), l(ca.1, cb.1), l(ca.2, cb.2));
        }
    }
    RGBColor(253, 231, 37)
}

/// `(min, max)` of `values` padded by `pad` of the span (at least 1 wide).
pub fn padded(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(1.0);
    (lo - pad * span, hi + pad * span)
}

/// A tick label without a trailing `.0` for whole values (`40`, `-2.5`).
pub fn round_tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{:.0}", v.round() + 0.0)
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Whether `path` asks for SVG (its extension is `svg`); PNG otherwise.
pub fn is_svg(path: &std::path::Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
}

/// Draw `$draw` (an expression using the drawing area `$root`) into
/// `$path`, SVG or PNG by its extension, and present it. PNG text goes
/// through [`crate::text::CrispText`].
macro_rules! render {
    ($path:expr, $size:expr, $root:ident => $draw:expr) => {{
        let path: &std::path::Path = $path;
        if $crate::style::is_svg(path) {
            let $root = plotters::prelude::SVGBackend::new(path, $size).into_drawing_area();
            $draw?;
            $root.present().map_err($crate::style::pe)?;
        } else {
            let $root = $crate::text::CrispText(plotters::prelude::BitMapBackend::new(path, $size))
                .into_drawing_area();
            $draw?;
            $root.present().map_err($crate::style::pe)?;
        }
    }};
}
pub(crate) use render;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbouring_ids_get_distinct_colours() {
        for id in 0..200u64 {
            assert_ne!(id_colour(id), id_colour(id + 1), "ids {id}, {}", id + 1);
            assert_ne!(id_colour(id), id_colour(id + 10), "ids {id}, {}", id + 10);
        }
        assert_eq!(id_colour(3), id_colour(23));
    }

    #[test]
    fn whole_ticks_have_no_decimals() {
        assert_eq!(round_tick(40.0), "40");
        assert_eq!(round_tick(-0.0), "0");
        assert_eq!(round_tick(-2.5), "-2.5");
        assert_eq!(round_tick(0.25), "0.25");
    }
}
