//! The pictures of `sypka report` (`report.rs`), drawn by Sypka itself as inline SVG: time
//! plots with axes, a legend under the curves and the averaging window shaded, and
//! orthographic views — a liner's triangles coloured by a field, particles as discs over
//! the surfaces — painted far to near (the painter's algorithm: every item is flat or a
//! disc, so depth order by centre is exact for the liners' own triangles and close enough
//! for a view).

use super::colors::{category, ramp};
use crate::math::DVec3;
use std::fmt::Write as _;

/// `#rrggbb` of an RGB colour in 0–1.
pub fn hex(c: [f64; 3]) -> String {
    let b = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", b(c[0]), b(c[1]), b(c[2]))
}

/// Ticks at 1, 2 or 5 × 10ⁿ covering `lo`–`hi`, about `n` of them.
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    (first..).map(|k| k as f64 * step).take_while(|x| *x <= hi + 1e-9 * span).collect()
}

/// A number for an axis label: short, without trailing zeros.
fn label(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if x.abs() >= 1e5 || x.abs() < 1e-3 {
        return format!("{x:.1e}");
    }
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// One curve of a time plot: its legend label and (t s, value) points.
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Points, in time order.
    pub points: Vec<(f64, f64)>,
}

/// A time plot of `curves` (y in `unit`), 640 × 260 px, the span `window` (s) shaded, the
/// legend under the axes.
pub fn time_plot(curves: &[Curve], unit: &str, window: (f64, f64)) -> String {
    let (w, h, left, right, top, bottom) = (640.0, 220.0, 64.0, 12.0, 10.0, 30.0);
    let all = || curves.iter().flat_map(|c| c.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (t0, t1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !t0.is_finite() {
        return "<p class=\"empty\">no samples</p>".into();
    }
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    if y1 - y0 < 1e-12 * y1.abs().max(1e-300) {
        (y0, y1) = (y0 - 0.5 * y0.abs().max(1e-9), y1 + 0.5 * y1.abs().max(1e-9));
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let x = |t: f64| left + (t - t0) / (t1 - t0) * (w - left - right);
    let y = |v: f64| top + (y1 - v) / (y1 - y0) * (h - top - bottom);
    let legend_rows = curves.len().div_ceil(3);
    let total = h + 18.0 * legend_rows as f64 + 6.0;
    let mut s = format!(r#"<svg class="plot" width="{w}" height="{total}" viewBox="0 0 {w} {total}">"#);
    let (a, b) = (x(window.0.max(t0)), x(window.1.min(t1)));
    if b > a {
        let _ = write!(s, r##"<rect x="{a:.1}" y="{top}" width="{:.1}" height="{:.1}" fill="#eef3f8"/>"##, b - a, h - top - bottom);
    }
    for v in ticks(y0, y1, 5) {
        let _ = write!(
            s,
            r##"<line x1="{left}" x2="{:.1}" y1="{yy:.1}" y2="{yy:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end" class="tick">{}</text>"##,
            w - right,
            left - 4.0,
            y(v) + 4.0,
            label(v),
            yy = y(v)
        );
    }
    for t in ticks(t0, t1, 8) {
        let _ = write!(s, r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" class="tick">{}</text>"#, x(t), h - bottom + 14.0, label(t));
    }
    let _ = write!(
        s,
        r##"<rect x="{left}" y="{top}" width="{:.1}" height="{:.1}" fill="none" stroke="#888"/><text x="{:.1}" y="{:.1}" text-anchor="end" class="tick">t [s]</text><text x="4" y="{}" class="tick">{unit}</text>"##,
        w - left - right,
        h - top - bottom,
        w - right,
        h - 2.0,
        top + 8.0
    );
    for (k, c) in curves.iter().enumerate() {
        let colour = hex(category(k));
        let pts: Vec<String> =
            c.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| format!("{:.1},{:.1}", x(p.0), y(p.1))).collect();
        let _ = write!(s, r#"<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{}"/>"#, pts.join(" "));
        let (lx, ly) = (left + 200.0 * (k % 3) as f64, h + 14.0 + 18.0 * (k / 3) as f64);
        let _ = write!(
            s,
            r#"<rect x="{lx:.1}" y="{:.1}" width="12" height="4" fill="{colour}"/><text x="{:.1}" y="{ly:.1}" class="legend">{}</text>"#,
            ly - 5.0,
            lx + 16.0,
            escape(&c.label)
        );
    }
    s.push_str("</svg>");
    s
}

/// Text safe inside HTML and SVG.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An orthographic camera looking along `dir`, with `up` as near screen-up as it can be.
#[derive(Clone, Copy, Debug)]
pub struct View {
    right: DVec3,
    up: DVec3,
    dir: DVec3,
}

impl View {
    /// Looking along `dir` (towards −`dir`'s origin side: what faces −`dir` is seen).
    pub fn along(dir: DVec3) -> Self {
        let dir = dir.normalize_or(DVec3::NEG_Z);
        let guess = if dir.z.abs() > 0.9 { DVec3::Y } else { DVec3::Z };
        let right = dir.cross(guess).normalize();
        View { right, up: right.cross(dir), dir }
    }

    /// Screen (x, y up) and depth (larger: farther) of `p`.
    fn project(&self, p: DVec3) -> (f64, f64, f64) {
        (p.dot(self.right), p.dot(self.up), p.dot(self.dir))
    }
}

/// A flat item of a view: a triangle (three corners) or a disc (centre, radius), filled.
#[derive(Clone, Debug)]
pub enum Item {
    /// Corners, m, fill and its opacity (0–1).
    Triangle([DVec3; 3], String, f64),
    /// Centre and radius, m, and fill.
    Disc(DVec3, f64, String),
}

/// The items seen by `view`, fitted into `width` px (height as the items need, at most
/// `width`), far to near.
pub fn ortho(items: &[Item], view: View, width: f64) -> String {
    let mut placed: Vec<(f64, &Item)> = Vec::with_capacity(items.len());
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    let mut grow = |x: f64, y: f64, r: f64| {
        lo = (lo.0.min(x - r), lo.1.min(y - r));
        hi = (hi.0.max(x + r), hi.1.max(y + r));
    };
    for it in items {
        let depth = match it {
            Item::Triangle(c, _, _) => {
                c.iter().for_each(|p| {
                    let (x, y, _) = view.project(*p);
                    grow(x, y, 0.0)
                });
                c.iter().map(|p| view.project(*p).2).sum::<f64>() / 3.0
            }
            Item::Disc(p, r, _) => {
                let (x, y, d) = view.project(*p);
                grow(x, y, *r);
                d
            }
        };
        placed.push((depth, it));
    }
    if !lo.0.is_finite() {
        return "<p class=\"empty\">nothing to draw</p>".into();
    }
    placed.sort_by(|a, b| b.0.total_cmp(&a.0));
    let span = (hi.0 - lo.0).max((hi.1 - lo.1) * 1e-3).max(1e-9);
    let scale = (width - 8.0) / span.max(hi.1 - lo.1);
    let height = ((hi.1 - lo.1) * scale + 8.0).min(width);
    let sx = |x: f64| 4.0 + (x - lo.0) * scale;
    let sy = |y: f64| 4.0 + (hi.1 - y) * scale;
    let mut s = format!(r#"<svg class="view" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}">"#);
    for (_, it) in placed {
        match it {
            Item::Triangle(c, fill, opacity) => {
                let p: Vec<String> = c
                    .iter()
                    .map(|p| {
                        let (x, y, _) = view.project(*p);
                        format!("{:.1},{:.1}", sx(x), sy(y))
                    })
                    .collect();
                let _ = write!(
                    s,
                    r#"<polygon points="{}" fill="{fill}" fill-opacity="{opacity}" stroke="{fill}" stroke-opacity="{opacity}" stroke-width="0.3"/>"#,
                    p.join(" ")
                );
            }
            Item::Disc(p, r, fill) => {
                let (x, y, _) = view.project(*p);
                let _ = write!(s, r#"<circle cx="{:.1}" cy="{:.1}" r="{:.2}" fill="{fill}"/>"#, sx(x), sy(y), (r * scale).max(0.6));
            }
        }
    }
    s.push_str("</svg>");
    s
}

/// A colour-bar legend of the ramp from 0 to `max` (in `unit`).
pub fn ramp_legend(max: f64, unit: &str) -> String {
    let mut s = String::from(r#"<svg class="legend" width="320" height="34" viewBox="0 0 320 34">"#);
    for k in 0..50 {
        let _ = write!(s, r#"<rect x="{}" y="2" width="6" height="12" fill="{}"/>"#, 10 + 6 * k, hex(ramp(k as f64 / 49.0)));
    }
    let _ = write!(
        s,
        r#"<text x="10" y="28" class="tick">0</text><text x="310" y="28" text-anchor="end" class="tick">{} {unit}</text></svg>"#,
        label(max)
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_span() {
        assert_eq!(ticks(0.0, 1.0, 5), [0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(ticks(-3.0, 7.0, 5), [-2.0, 0.0, 2.0, 4.0, 6.0]);
        assert_eq!(hex([1.0, 0.5, 0.0]), "#ff8000");
    }
}
