//! Text drawn with correct glyph placement on the bitmap backend.
//!
//! plotters 0.3.7 rasterizes each glyph of an `ab_glyph` font at the pen
//! position without its left side bearing and truncates the pen to whole
//! pixels per glyph, so narrow glyphs (`1`, `a`, `.`) sit off their advance
//! and text reads "track 1 0" or "t = 25.2 8 s". [`CrispText`] wraps a
//! backend and lays text out itself: every glyph at its fractional pen
//! position (advance plus kerning), its outline placed by its own bounds.

use ab_glyph::{point, Font, FontRef, Glyph, PxScale, ScaleFont};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::FontStyle;
use plotters_backend::{BackendColor, BackendCoord, BackendStyle, BackendTextStyle};
use plotters_backend::{DrawingBackend, DrawingErrorKind};

/// The embedded font for `style` (bold or regular DejaVu Sans).
fn font_for(style: FontStyle) -> FontRef<'static> {
    let bytes = match style {
        FontStyle::Bold => dejavu::sans::bold(),
        _ => dejavu::sans::regular(),
    };
    // The embedded DejaVu is a valid font; a failure here is a build defect.
    FontRef::try_from_slice(bytes).expect("embedded DejaVu Sans parses")
}

/// Glyphs of `text` at `size_px`, pen at x = 0, baseline at the ascent;
/// returns them with the layout's width and height, px.
pub fn layout(text: &str, size_px: f64, style: FontStyle) -> (Vec<Glyph>, f32, f32) {
    let font = font_for(style);
    let scaled = font.as_scaled(PxScale::from(size_px as f32));
    let ascent = scaled.ascent();
    let mut x = 0.0f32;
    let mut prev = None;
    let mut glyphs = Vec::with_capacity(text.len());
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        glyphs.push(id.with_scale_and_position(scaled.scale(), point(x, ascent)));
        x += scaled.h_advance(id);
        prev = Some(id);
    }
    (glyphs, x, ascent - scaled.descent())
}

/// Ink coverage of `text` as `(x, y, coverage)` relative to the layout's
/// top-left corner.
pub fn rasterize(text: &str, size_px: f64, style: FontStyle) -> Vec<(i32, i32, f32)> {
    let font = font_for(style);
    let (glyphs, _, _) = layout(text, size_px, style);
    let mut out = Vec::new();
    for g in glyphs {
        if let Some(o) = font.outline_glyph(g) {
            let b = o.px_bounds();
            o.draw(|x, y, c| out.push((b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, c)));
        }
    }
    out
}

/// A backend whose text is laid out by [`layout`]; everything else goes
/// to the wrapped backend unchanged.
pub struct CrispText<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for CrispText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_line(a, b, s)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_rect(a, b, s, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_path(path, s)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.draw_circle(c, r, s, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.fill_polygon(v, s)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<B::ErrorType>> {
        let (_, w, h) = layout(text, style.size(), style.style());
        Ok((w.ceil() as u32, h.ceil() as u32))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<B::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let (_, w, h) = layout(text, style.size(), style.style());
        let (w, h) = (w.round() as i32, h.round() as i32);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let (bw, bh) = self.get_size();
        for (x, y, c) in rasterize(text, style.size(), style.style()) {
            let (x, y) = trans.transform(x + dx, y + dy);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if c <= 0.0 || x < 0 || y < 0 || x >= bw as i32 || y >= bh as i32 {
                continue;
            }
            let px = BackendColor {
                alpha: colour.alpha * c.min(1.0) as f64,
                rgb: colour.rgb,
            };
            self.0.draw_pixel((x, y), px)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Ink columns of `text` drawn at `size` px through a drawing area.
    fn ink_columns(text: &str, size: f64) -> Vec<bool> {
        let (w, h) = (500u32, 70u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = CrispText(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
            root.draw(&Text::new(text, (10, 10), ("sans-serif", size).into_font()))
                .unwrap();
            root.present().unwrap();
        }
        (0..w as usize)
            .map(|x| (0..h as usize).any(|y| buf[(y * w as usize + x) * 3] < 160))
            .collect()
    }

    /// The outline's horizontal extent from the pen, px (font units scaled).
    fn ink_x(font: &FontRef<'static>, id: ab_glyph::GlyphId, size: f64) -> (f32, f32) {
        let k = font.as_scaled(PxScale::from(size as f32)).h_scale_factor();
        let b = font.outline(id).expect("an outline").bounds;
        (b.min.x * k, b.max.x * k)
    }

    /// The ink span of `text` by the font's metrics alone: the advances
    /// and kerning, less the first glyph's left and the last's right bearing.
    fn designed_span(text: &str, size: f64) -> f32 {
        let font = font_for(FontStyle::Normal);
        let f = font.as_scaled(PxScale::from(size as f32));
        let ids: Vec<_> = text.chars().map(|c| f.glyph_id(c)).collect();
        let mut adv: f32 = ids.iter().map(|&i| f.h_advance(i)).sum();
        adv += ids.windows(2).map(|w| f.kern(w[0], w[1])).sum::<f32>();
        let last = *ids.last().unwrap();
        adv - ink_x(&font, ids[0], size).0 - (f.h_advance(last) - ink_x(&font, last, size).1)
    }

    #[test]
    fn text_ink_spans_the_sum_of_its_glyph_advances() {
        for s in ["track 10", "map", "t = 25.28 s", "111"] {
            let cols = ink_columns(s, 24.0);
            let a = cols.iter().position(|c| *c).unwrap();
            let b = cols.iter().rposition(|c| *c).unwrap();
            let span = (b - a + 1) as f32;
            let want = designed_span(s, 24.0);
            assert!(
                (span - want).abs() <= 2.0,
                "{s:?}: ink spans {span} px, the font's advances give {want:.1} px"
            );
        }
    }

    /// Blank runs between the ink of consecutive glyphs, px, by the
    /// font's metrics: right bearing + kerning + next left bearing.
    fn designed_gaps(text: &str, size: f64) -> Vec<f32> {
        let font = font_for(FontStyle::Normal);
        let f = font.as_scaled(PxScale::from(size as f32));
        let ids: Vec<_> = text.chars().map(|c| f.glyph_id(c)).collect();
        ids.windows(2)
            .map(|w| {
                let a = ink_x(&font, w[0], size);
                let b = ink_x(&font, w[1], size);
                (f.h_advance(w[0]) - a.1) + f.kern(w[0], w[1]) + b.0
            })
            .collect()
    }

    /// Blank runs inside the ink of `cols`.
    fn measured_gaps(cols: &[bool]) -> Vec<usize> {
        let a = cols.iter().position(|c| *c).unwrap();
        let b = cols.iter().rposition(|c| *c).unwrap();
        let mut out = Vec::new();
        let mut gap = 0;
        for c in &cols[a..=b] {
            if *c {
                if gap > 0 {
                    out.push(gap);
                }
                gap = 0;
            } else {
                gap += 1;
            }
        }
        out
    }

    #[test]
    fn glyphs_sit_at_their_advances() {
        // Digits and letters whose ink does not overlap: every blank run
        // between two glyphs is the font's own spacing, within a pixel.
        for s in ["10", "28", "map"] {
            let want = designed_gaps(s, 32.0);
            let got = measured_gaps(&ink_columns(s, 32.0));
            assert_eq!(got.len(), want.len(), "{s:?}: gaps {got:?}, font {want:?}");
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (*g as f32 - w).abs() <= 1.5,
                    "{s:?}: gaps {got:?} px, the font's {want:?}"
                );
            }
        }
    }

    #[test]
    fn the_estimated_size_is_the_layout() {
        let (_, w, h) = layout("track 10", 20.0, FontStyle::Normal);
        assert!(w > 60.0 && w < 90.0, "width {w}");
        assert!(h > 18.0 && h < 26.0, "height {h}");
    }
}
