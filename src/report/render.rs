//! SVG → PNG with resvg: the PNG beside each figure is the SVG plotters wrote, rendered by a
//! real SVG renderer (anti-aliased, strokes of their exact width at any angle), so the two
//! files show the same picture.
//!
//! Owns: [`svg_to_png`]. Text is rendered with the DejaVu Sans font embedded in the binary
//! (`plot::FONT`), loaded into usvg's font database as the `sans-serif` family; no system
//! font is read.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

/// usvg options with the embedded font as the only font (and the generic `sans-serif`).
fn options() -> &'static usvg::Options<'static> {
    static OPT: OnceLock<usvg::Options<'static>> = OnceLock::new();
    OPT.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(super::plot::FONT.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        usvg::Options {
            font_family: "DejaVu Sans".into(),
            fontdb: Arc::new(db),
            ..usvg::Options::default()
        }
    })
}

/// Render the SVG document `svg` at its own size (1 px per SVG unit) onto white; the PNG bytes.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    let tree = usvg::Tree::from_str(svg, options()).map_err(|e| format!("SVG parse: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pix = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| format!("empty image {}×{}", size.width(), size.height()))?;
    pix.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pix.as_mut());
    pix.encode_png().map_err(|e| format!("PNG encode: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Darkness (0 = white, 1 = black) of every pixel of column `x`.
    fn column(pix: &tiny_skia::Pixmap, x: u32) -> Vec<f64> {
        (0..pix.height())
            .map(|y| {
                let p = pix.pixel(x, y).expect("inside");
                1.0 - f64::from(p.red()) / 255.0
            })
            .collect()
    }

    fn render(svg: &str) -> tiny_skia::Pixmap {
        tiny_skia::Pixmap::decode_png(&svg_to_png(svg).expect("renders")).expect("decodes")
    }

    /// A 2 px line comes out 2 px wide, horizontal or diagonal: the darkness summed across a
    /// column is the width over cos θ (anti-aliasing spreads it over neighbouring rows but keeps
    /// the sum; ±0.1 px covers the coverage rounding of 8-bit alpha).
    #[test]
    fn two_px_lines_are_two_px_wide_at_any_angle() {
        let mut svg = String::new();
        {
            use plotters::prelude::*;
            let root = SVGBackend::with_string(&mut svg, (200, 200)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            for y in [40, 61] {
                root.draw(&PathElement::new(
                    vec![(10, y), (190, y)],
                    BLACK.stroke_width(2),
                ))
                .unwrap();
            }
            // Slope 3/4: cos θ = 0.8.
            root.draw(&PathElement::new(
                vec![(10, 90), (170, 210)],
                BLACK.stroke_width(2),
            ))
            .unwrap();
            root.present().unwrap();
        }
        let pix = render(&svg);
        for x in [30, 100, 150] {
            let col = column(&pix, x);
            let horiz: f64 = col[30..75].iter().sum();
            assert!((horiz - 4.0).abs() < 0.1, "x = {x}: two lines sum {horiz}");
            let rows_full = col[30..75].iter().filter(|&&d| d > 0.95).count();
            assert_eq!(
                rows_full, 4,
                "x = {x}: each horizontal line covers 2 full rows"
            );
            let diag: f64 = col[80..].iter().sum();
            assert!((diag - 2.5).abs() < 0.1, "x = {x}: diagonal sums {diag}");
        }
    }

    /// Text is drawn with the embedded font (no system font): a label leaves dark pixels.
    #[test]
    fn text_uses_the_embedded_font() {
        let svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"120\" height=\"40\">\
                   <text x=\"5\" y=\"30\" font-family=\"sans-serif\" font-size=\"24\">F1 f1</text></svg>";
        let pix = render(svg);
        let dark = (0..pix.width())
            .flat_map(|x| column(&pix, x))
            .filter(|&d| d > 0.5)
            .count();
        assert!(dark > 100, "{dark} dark pixels: the text was not drawn");
    }
}
