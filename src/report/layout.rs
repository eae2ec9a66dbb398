//! Pixel layout of one panel, computed before anything is drawn so that it can be tested: where
//! the legend goes (never over a data point or a line between two), where the labels of the
//! vertical marks go, and how far the y axis is raised when no free corner is left.
//!
//! Owns: [`Rect`], [`Mapping`] (data → pixels of the plotting area), [`Obstacles`] (what the
//! legend must not cover), [`place_legend`], [`mark_label_boxes`]. Pure functions; `plot` draws
//! what they return.

/// An axis-aligned rectangle in pixels of the plotting area (origin top left, y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left (px).
    pub x0: f64,
    /// Top (px).
    pub y0: f64,
    /// Right (px).
    pub x1: f64,
    /// Bottom (px).
    pub y1: f64,
}

impl Rect {
    /// The rectangle of corner (x, y) and size (w, h).
    pub fn at(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self {
            x0: x,
            y0: y,
            x1: x + w,
            y1: y + h,
        }
    }

    /// Whether two rectangles share interior points.
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Whether the point lies inside or on the border.
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }

    /// Whether the segment a–b meets the rectangle (Liang–Barsky clipping).
    pub fn hits_segment(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// The rectangle grown by `d` px on every side.
    pub fn grown(&self, d: f64) -> Self {
        Self {
            x0: self.x0 - d,
            y0: self.y0 - d,
            x1: self.x1 + d,
            y1: self.y1 + d,
        }
    }
}

/// Data coordinates → pixels of a plotting area of `w` × `h` px showing `x` × `y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    /// x range (data).
    pub x: (f64, f64),
    /// y range (data).
    pub y: (f64, f64),
    /// Width (px).
    pub w: f64,
    /// Height (px).
    pub h: f64,
}

impl Mapping {
    /// Pixel of the data point (x, y) (as plotters maps it: the last pixel is w − 1, h − 1).
    pub fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            (x - self.x.0) / (self.x.1 - self.x.0) * (self.w - 1.0),
            (self.y.1 - y) / (self.y.1 - self.y.0) * (self.h - 1.0),
        )
    }
}

/// What the legend must not cover, in data coordinates.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    /// Drawn lines (each a polyline; a single point is a marker).
    pub lines: Vec<Vec<(f64, f64)>>,
    /// Filled areas (bars): corners (x0, y0), (x1, y1).
    pub areas: Vec<((f64, f64), (f64, f64))>,
}

impl Obstacles {
    /// Largest y of all obstacles (None: there are none).
    fn y_max(&self) -> Option<f64> {
        let lines = self.lines.iter().flatten().map(|p| p.1);
        let areas = self.areas.iter().flat_map(|(a, b)| [a.1, b.1]);
        lines
            .chain(areas)
            .filter(|y| y.is_finite())
            .reduce(f64::max)
    }

    /// Whether any obstacle meets `r` (pixels, through `m`), with `pad` px of clearance (a
    /// line is drawn up to 2 px wide, a marker has a radius of 3 px).
    pub fn hit(&self, m: &Mapping, r: &Rect, pad: f64) -> bool {
        let g = r.grown(pad);
        let lines = self.lines.iter().any(|l| match l.as_slice() {
            [] => false,
            [p] => g.grown(3.0).contains(m.px(*p)),
            _ => l.windows(2).any(|w| g.hits_segment(m.px(w[0]), m.px(w[1]))),
        });
        lines
            || self.areas.iter().any(|(a, b)| {
                let (p, q) = (m.px(*a), m.px(*b));
                g.intersects(&Rect {
                    x0: p.0.min(q.0),
                    y0: p.1.min(q.1),
                    x1: p.0.max(q.0),
                    y1: p.1.max(q.1),
                })
            })
    }
}

/// Clearance between the legend box and the plotting area's border (px).
pub const INSET: f64 = 6.0;

/// Clearance between the legend box and any data (px).
pub const PAD: f64 = 3.0;

/// Where the legend goes: its box (px) and the y range to draw with (raised when no free
/// place was found inside the data's range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegendPlace {
    /// Box in pixels of the plotting area.
    pub rect: Rect,
    /// y range (data) the panel is drawn with.
    pub y: (f64, f64),
}

/// Place a legend box of `size` (px) inside the plotting area of `m`: the first of the four
/// corners, then the middles of the top, bottom, right and left edges, that covers no data and
/// no label (`labels`, px); else the first that covers no data; else the top right corner with
/// the y range raised so that all data lie below the box.
pub fn place_legend(
    m: Mapping,
    size: (f64, f64),
    data: &Obstacles,
    labels: &[Rect],
) -> LegendPlace {
    let (w, h) = (size.0, size.1);
    let (l, r) = (INSET, m.w - 1.0 - INSET - w);
    let (t, b) = (INSET, m.h - 1.0 - INSET - h);
    let (cx, cy) = ((m.w - w) / 2.0, (m.h - h) / 2.0);
    let spots = [
        (r, t),
        (l, t),
        (r, b),
        (l, b),
        (cx, t),
        (cx, b),
        (r, cy),
        (l, cy),
    ];
    let boxes: Vec<Rect> = spots
        .iter()
        .filter(|(x, y)| *x >= 0.0 && *y >= 0.0)
        .map(|&(x, y)| Rect::at(x, y, w, h))
        .collect();
    let free_of_labels = |q: &Rect| !labels.iter().any(|k| k.intersects(q));
    let pick = boxes
        .iter()
        .find(|q| free_of_labels(q) && !data.hit(&m, q, PAD))
        .or_else(|| boxes.iter().find(|q| !data.hit(&m, q, PAD)));
    if let Some(q) = pick {
        return LegendPlace { rect: *q, y: m.y };
    }
    // Raise the top of the y axis: the band of the legend's height (and clearance) at the top
    // is then above every obstacle. Pixel of y_max = (y1 − y_max)/(y1 − y0)·(h − 1) ≥ band.
    let rect = Rect::at(r.max(0.0), t, w, h);
    let band = t + h + PAD + 4.0;
    let frac = band / (m.h - 1.0);
    let y = match data.y_max() {
        Some(ym) if frac < 1.0 => (m.y.0, m.y.1.max((ym - frac * m.y.0) / (1.0 - frac))),
        _ => m.y,
    };
    LegendPlace { rect, y }
}

/// Width of the staggering step of mark labels: a label needs this much room beside the next
/// one on its level (px).
pub const MARK_LABEL_STEP: f64 = 15.0;

/// Boxes (px) of the labels of vertical marks at pixel abscissae `xs` with text sizes
/// `sizes` (width along the text, height), drawn rotated along the line, just right of it, from
/// the top down: a label goes on the first level (62 px apart, 4 levels, then around again)
/// whose last label is at least [`MARK_LABEL_STEP`] to its left. `xs` ascending.
pub fn mark_label_boxes(xs: &[f64], sizes: &[(f64, f64)]) -> Vec<Rect> {
    let mut last: Vec<f64> = Vec::new();
    let mut out = Vec::with_capacity(xs.len());
    for (&x, &(tw, th)) in xs.iter().zip(sizes) {
        let level = match last.iter().position(|&l| x - l >= MARK_LABEL_STEP) {
            Some(i) => i,
            None => {
                last.push(f64::NEG_INFINITY);
                last.len() - 1
            }
        };
        last[level] = x;
        let top = 4.0 + 62.0 * (level % 4) as f64;
        out.push(Rect::at(x + 1.0, top, th, tw));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> Mapping {
        Mapping {
            x: (0.0, 7000.0),
            y: (0.0, 100.0),
            w: 1000.0,
            h: 400.0,
        }
    }

    /// Every polyline sample and every segment of `d` stays out of the placed box.
    fn clear(m: &Mapping, d: &Obstacles, p: &LegendPlace) -> bool {
        let m2 = Mapping { y: p.y, ..*m };
        !d.hit(&m2, &p.rect, 0.0)
    }

    #[test]
    fn segment_hits() {
        let r = Rect::at(10.0, 10.0, 10.0, 10.0);
        assert!(r.hits_segment((0.0, 15.0), (30.0, 15.0)), "crossing");
        assert!(r.hits_segment((12.0, 12.0), (13.0, 13.0)), "inside");
        assert!(!r.hits_segment((0.0, 0.0), (30.0, 5.0)), "above");
        assert!(!r.hits_segment((0.0, 0.0), (9.0, 30.0)), "left of it");
        assert!(r.hits_segment((0.0, 0.0), (30.0, 30.0)), "diagonal");
    }

    #[test]
    fn legend_avoids_data_in_the_upper_right() {
        // A curve that peaks between 6000 and 7000 rpm (where the legend used to sit).
        let line: Vec<(f64, f64)> = (0..=70)
            .map(|i| {
                let x = f64::from(i) * 100.0;
                (x, if x > 5800.0 { 96.0 } else { 20.0 + x / 200.0 })
            })
            .collect();
        let d = Obstacles {
            lines: vec![line],
            areas: vec![],
        };
        let p = place_legend(map(), (220.0, 60.0), &d, &[]);
        assert!(clear(&map(), &d, &p));
        assert_eq!(p.y, map().y, "a free corner exists: no rescaling");
        assert!(p.rect.x0 < 500.0, "not at the right: {:?}", p.rect);
    }

    #[test]
    fn legend_raises_the_axis_when_data_fill_every_spot() {
        // Zig-zag over the whole area: no free corner or edge middle.
        let line: Vec<(f64, f64)> = (0..=700)
            .map(|i| (f64::from(i) * 10.0, if i % 2 == 0 { 2.0 } else { 98.0 }))
            .collect();
        let d = Obstacles {
            lines: vec![line],
            areas: vec![],
        };
        let p = place_legend(map(), (220.0, 60.0), &d, &[]);
        assert!(p.y.1 > 100.0, "raised: {:?}", p.y);
        assert!(clear(&map(), &d, &p), "{p:?}");
        // Without the raise the box would cover the data.
        let unraised = LegendPlace { y: map().y, ..p };
        assert!(!clear(&map(), &d, &unraised));
    }

    #[test]
    fn legend_prefers_a_spot_free_of_labels_and_avoids_bars() {
        let d = Obstacles {
            lines: vec![],
            areas: vec![((0.0, 0.0), (6900.0, 50.0))],
        };
        let label = Rect::at(700.0, 0.0, 300.0, 100.0);
        let p = place_legend(map(), (220.0, 60.0), &d, &[label]);
        assert!(clear(&map(), &d, &p));
        assert!(!p.rect.intersects(&label), "{p:?}");
    }

    #[test]
    fn close_mark_labels_go_to_other_levels() {
        let b = mark_label_boxes(&[100.0, 105.0, 130.0], &[(40.0, 11.0); 3]);
        assert_eq!(b[0].y0, b[2].y0, "15 px apart: same level");
        assert!(b[1].y0 > b[0].y1, "5 px apart: the next level down");
        assert!(!b[0].intersects(&b[1]) && !b[1].intersects(&b[2]));
    }
}
