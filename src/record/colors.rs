//! Particle and wear colours: a perceptual blue → cyan → yellow → red ramp for scalars and
//! a ten-colour palette for categories.

use serde::{Deserialize, Serialize};

/// What colours the particles in the 3D scene (`output.color_by`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ColorBy {
    /// Speed, 0 → the scenario's expected speed (default).
    #[default]
    Speed,
    /// Material (species), one palette colour each.
    Material,
    /// Radius, smallest → largest that can occur.
    Size,
    /// Particle id (tells neighbours apart; shows mixing).
    Id,
}

/// The scalar ramp at `s` ∈ [0, 1] (clamped): blue, cyan, yellow, red; RGB in [0, 1].
///
/// # Example
/// ```
/// use sypka::record::ramp;
/// assert_eq!(ramp(-1.0), ramp(0.0));
/// assert!(ramp(0.0)[2] > 0.8 && ramp(1.0)[0] > 0.9 && ramp(1.0)[2] < 0.2);
/// ```
pub fn ramp(s: f64) -> [f64; 3] {
    let s = if s.is_finite() { s.clamp(0.0, 1.0) } else { 0.0 };
    const STOPS: [(f64, [f64; 3]); 4] =
        [(0.0, [0.10, 0.25, 0.90]), (0.33, [0.10, 0.85, 0.90]), (0.66, [0.95, 0.90, 0.10]), (1.0, [0.95, 0.10, 0.05])];
    for w in STOPS.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if s <= b {
            let u = (s - a) / (b - a);
            return [ca[0] + u * (cb[0] - ca[0]), ca[1] + u * (cb[1] - ca[1]), ca[2] + u * (cb[2] - ca[2])];
        }
    }
    STOPS[3].1
}

/// Category colour `k` from a ten-colour palette (Tableau 10).
pub fn category(k: usize) -> [f64; 3] {
    const P: [[f64; 3]; 10] = [
        [0.31, 0.47, 0.65],
        [0.95, 0.56, 0.16],
        [0.88, 0.34, 0.35],
        [0.46, 0.72, 0.70],
        [0.35, 0.63, 0.31],
        [0.93, 0.79, 0.28],
        [0.69, 0.48, 0.63],
        [1.00, 0.62, 0.65],
        [0.61, 0.46, 0.37],
        [0.73, 0.69, 0.67],
    ];
    P[k % P.len()]
}

/// An id's colour: a hashed hue, so that neighbouring ids differ.
pub fn id_color(id: u32) -> [f64; 3] {
    let h = (id.wrapping_mul(2_654_435_761) >> 8) as f64 / (1u32 << 24) as f64;
    ramp(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_continuous_and_monotone_in_red_minus_blue() {
        let mut prev = ramp(0.0);
        let mut prev_rb = prev[0] - prev[2];
        for k in 1..=1000 {
            let c = ramp(k as f64 / 1000.0);
            let jump = (0..3).map(|i| (c[i] - prev[i]).abs()).fold(0.0, f64::max);
            assert!(jump < 0.01, "jump {jump} at {k}");
            let rb = c[0] - c[2];
            assert!(rb >= prev_rb - 1e-12, "red − blue must grow along the ramp");
            prev = c;
            prev_rb = rb;
        }
        assert!(ramp(f64::NAN) == ramp(0.0));
    }

    #[test]
    fn palette_and_ids_give_distinct_neighbours() {
        for k in 0..9 {
            assert_ne!(category(k), category(k + 1));
            assert_ne!(id_color(k as u32), id_color(k as u32 + 1));
        }
        assert_eq!(category(3), category(13));
    }
}
