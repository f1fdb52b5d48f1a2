//! Mass-flow sensors: a plane, rectangle or disk that counts the mass of particle centres
//! crossing it (signed: along its normal counts +, against it −), with a flow rate over a
//! sliding time window, and the motion of what crosses along the normal in the window: its
//! mass-weighted mean velocity, mean speed and the speed's spread (EDEM's and Rocky's
//! mass-weighted averages over the particles crossing a plane).

use crate::math::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The shape of a sensor surface. Lengths m; `normal` unit, the counted direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorShape {
    /// An unbounded plane.
    Plane {
        /// A point on it, m.
        point: DVec3,
        /// Counted direction.
        normal: DVec3,
    },
    /// A rectangle with edges along `u` and n × u.
    Rectangle {
        /// Centre, m.
        center: DVec3,
        /// Counted direction.
        normal: DVec3,
        /// Unit in-plane direction of the first half extent.
        u: DVec3,
        /// Half extents along u and n × u, m.
        half_extents: (f64, f64),
    },
    /// A disk.
    Disk {
        /// Centre, m.
        center: DVec3,
        /// Counted direction.
        normal: DVec3,
        /// Radius, m.
        radius: f64,
    },
}

impl SensorShape {
    fn frame(&self) -> (DVec3, DVec3) {
        match *self {
            SensorShape::Plane { point, normal } => (point, normal),
            SensorShape::Rectangle { center, normal, .. } | SensorShape::Disk { center, normal, .. } => (center, normal),
        }
    }

    /// +1 when the segment x0 → x1 crosses along the normal inside the shape, −1 against
    /// it, 0 otherwise.
    #[inline]
    pub fn crossing(&self, x0: DVec3, x1: DVec3) -> i32 {
        let (c, n) = self.frame();
        let (s0, s1) = ((x0 - c).dot(n), (x1 - c).dot(n));
        let dir = if s0 < 0.0 && s1 >= 0.0 {
            1
        } else if s0 >= 0.0 && s1 < 0.0 {
            -1
        } else {
            return 0;
        };
        let x = x0 + (x1 - x0) * (s0 / (s0 - s1));
        let inside = match *self {
            SensorShape::Plane { .. } => true,
            SensorShape::Rectangle { u, half_extents, .. } => {
                let d = x - c;
                d.dot(u).abs() <= half_extents.0 && d.dot(n.cross(u)).abs() <= half_extents.1
            }
            SensorShape::Disk { radius, .. } => (x - c).length_squared() <= radius * radius,
        };
        if inside {
            dir
        } else {
            0
        }
    }
}

/// The crossings of every sensor by particles `first..` moving from `x0` to `x1`:
/// (particle, sensor, ±1) appended to `found`, each sensor's in ascending particle order.
pub fn crossings(sensors: &[FlowSensor], first: usize, (x0, x1): (&[DVec3], &[DVec3]), found: &mut Vec<(u32, u16, i8)>) {
    for (k, s) in sensors.iter().enumerate() {
        for (i, (&a, &b)) in x0.iter().zip(x1).enumerate() {
            let c = s.shape.crossing(a, b);
            if c != 0 {
                found.push(((first + i) as u32, k as u16, c as i8));
            }
        }
    }
}

/// A mass-flow sensor with its accumulators.
#[derive(Clone, Debug)]
pub struct FlowSensor {
    /// Name (topic `/sensors/<name>`).
    pub name: String,
    /// Geometry.
    pub shape: SensorShape,
    /// Averaging window of the flow rate, s.
    pub window: f64,
    /// On a belt's cross-section: the belt's frame, for the load profile.
    pub profile: Option<BeltProfile>,
    /// The accumulators (saved in checkpoints).
    pub state: SensorState,
}

/// A belt's cross-section as a profile sensor sees it: the load's centroid across the
/// belt, its distribution in bins, its mass per metre and its speed along the belt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeltProfile {
    /// A point on the belt's centreline at the section, m.
    pub centre: DVec3,
    /// Unit vector across the belt (the belt's direction × its normal), −.
    pub across: DVec3,
    /// Unit vector along the belt's motion, −.
    pub along: DVec3,
    /// Half the belt's width, m.
    pub half_width: f64,
    /// Bins across the width.
    pub bins: usize,
    /// The belt's speed, m/s.
    pub belt_speed: f64,
}

/// A flow sensor's accumulators.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SensorState {
    /// Net mass crossed since t = 0, kg.
    pub cumulative_mass: f64,
    /// Net particles crossed since t = 0.
    pub particles: i64,
    /// The steps with crossings still inside the window.
    pub events: VecDeque<Crossed>,
}

/// What crossed a sensor in one step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Crossed {
    /// Simulated time, s.
    pub time: f64,
    /// Net mass (along the normal − against it), kg.
    pub mass: f64,
    /// Mass that crossed along the normal, kg.
    pub forward_mass: f64,
    /// Its momentum Σ m v, kg·m/s.
    pub momentum: [f64; 3],
    /// Σ m |v|, kg·m/s.
    pub speed_mass: f64,
    /// Σ m |v|², kg·m²/s².
    pub speed2_mass: f64,
    /// Belt profiles: Σ m × the offset across the belt, kg·m.
    #[serde(default)]
    pub offset_mass: f64,
    /// Belt profiles: the mass in each bin across the belt, kg.
    #[serde(default)]
    pub bins: Vec<f64>,
}

/// One `/sensors/<name>` sample. Units: `time` s, `mass_flow_rate` kg/s over `window` s,
/// `cumulative_mass` kg.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlowSample {
    /// Simulated time, s.
    pub time: f64,
    /// Net mass crossed in the last `window` seconds over `window`, kg/s.
    pub mass_flow_rate: f64,
    /// Net mass crossed since t = 0, kg.
    pub cumulative_mass: f64,
    /// Net particles crossed since t = 0.
    pub particles: i64,
    /// Averaging window, s.
    pub window: f64,
    /// Mass that crossed along the normal in the window, kg.
    pub window_mass: f64,
    /// Its mass-weighted mean velocity, x, m/s (0 when nothing crossed).
    pub mean_vx: f64,
    /// Its mass-weighted mean velocity, y, m/s.
    pub mean_vy: f64,
    /// Its mass-weighted mean velocity, z, m/s.
    pub mean_vz: f64,
    /// Its mass-weighted mean speed, m/s.
    pub mean_speed: f64,
    /// The mass-weighted standard deviation of its speed, m/s.
    pub speed_spread: f64,
    /// On a belt's cross-section: the load profile.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub belt: Option<BeltSample>,
}

/// What a belt profile sensor adds to its sample, of the mass that crossed in the window.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BeltSample {
    /// The load's centroid across the belt from the centreline, m (+ along the `across`
    /// direction: the belt's direction × its normal, to the left looking downstream).
    pub centroid_offset: f64,
    /// The load's share in each bin across the belt, from −half width to +half width, −.
    pub cross_belt: Vec<f64>,
    /// Mass per metre of belt, kg/m: the mass-flow rate over the speed along the belt.
    pub mass_per_metre: f64,
    /// The mass-weighted mean speed along the belt, m/s.
    pub along_speed: f64,
    /// The belt's speed, m/s.
    pub belt_speed: f64,
    /// 1 − along_speed / belt_speed: how far the load lags the belt, − (0 while nothing
    /// crossed).
    pub slip: f64,
}

impl FlowSensor {
    /// A sensor with empty accumulators.
    pub fn new(name: &str, shape: SensorShape, window: f64) -> Self {
        FlowSensor { name: name.into(), shape, window, profile: None, state: SensorState::default() }
    }

    /// Adds one step's crossings `(sphere, ±1)`, in ascending order (the order the sums
    /// are taken in), at time `t` (s), from the particle store `p`: the masses (a clump
    /// member's share of its clump's), the velocities they crossed with, the positions just
    /// after; a clump is counted as a particle when its first member crosses.
    pub fn record(&mut self, found: impl Iterator<Item = (usize, i8)>, p: &crate::particles::Particles, t: f64) {
        let (m, v, x) = (&p.mass, &p.velocity, &p.position);
        let mut step = Crossed { time: t, ..Crossed::default() };
        let mut momentum = DVec3::ZERO;
        let mut any = false;
        for (i, c) in found {
            any = true;
            step.mass += c as f64 * m[i];
            self.state.particles += (p.member[i] == 0) as i64 * c as i64;
            if c > 0 {
                let speed = v[i].length();
                step.forward_mass += m[i];
                momentum += v[i] * m[i];
                step.speed_mass += m[i] * speed;
                step.speed2_mass += m[i] * speed * speed;
                if let Some(b) = &self.profile {
                    let offset = (x[i] - b.centre).dot(b.across);
                    step.offset_mass += m[i] * offset;
                    let k = ((offset + b.half_width) / (2.0 * b.half_width) * b.bins as f64).floor();
                    // The bins only for a step with a crossing along the normal (most have none).
                    step.bins.resize(b.bins, 0.0);
                    step.bins[(k.max(0.0) as usize).min(b.bins - 1)] += m[i];
                }
            }
        }
        if any {
            step.momentum = momentum.to_array();
            self.state.cumulative_mass += step.mass;
            self.state.events.push_back(step);
        }
        while self.state.events.front().is_some_and(|e| e.time <= t - self.window) {
            self.state.events.pop_front();
        }
    }

    /// The sample at time `t`.
    pub fn sample(&self, t: f64) -> FlowSample {
        let (mut net, mut fwd, mut p, mut s1, mut s2, mut off) = (0.0, 0.0, DVec3::ZERO, 0.0, 0.0, 0.0);
        let mut bins = vec![0.0; self.profile.map_or(0, |b| b.bins)];
        for e in self.state.events.iter().filter(|e| e.time > t - self.window) {
            net += e.mass;
            fwd += e.forward_mass;
            p += DVec3::from_array(e.momentum);
            s1 += e.speed_mass;
            s2 += e.speed2_mass;
            off += e.offset_mass;
            for (b, x) in bins.iter_mut().zip(&e.bins) {
                *b += x;
            }
        }
        let per = |x: f64| if fwd > 0.0 { x / fwd } else { 0.0 };
        let (v, speed) = (p * per(1.0), per(s1));
        FlowSample {
            time: t,
            mass_flow_rate: net / self.window,
            cumulative_mass: self.state.cumulative_mass,
            particles: self.state.particles,
            window: self.window,
            window_mass: fwd,
            mean_vx: v.x,
            mean_vy: v.y,
            mean_vz: v.z,
            mean_speed: speed,
            speed_spread: (per(s2) - speed * speed).max(0.0).sqrt(),
            belt: self.profile.map(|b| {
                let along = v.dot(b.along);
                BeltSample {
                    centroid_offset: per(off),
                    cross_belt: bins.iter().map(|&m| per(m)).collect(),
                    mass_per_metre: if along > 0.0 { fwd / self.window / along } else { 0.0 },
                    along_speed: along,
                    belt_speed: b.belt_speed,
                    slip: if b.belt_speed > 0.0 && fwd > 0.0 { 1.0 - along / b.belt_speed } else { 0.0 },
                }
            }),
        }
    }
}
