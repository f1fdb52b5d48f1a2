//! Prescribed motion of working surfaces: conveyor belts, rotating drums and pulleys,
//! translating gates, and the time window in which a surface exists.

use super::Conveyor;
use crate::math::{DQuat, DVec3};
use parry3d_f64::math::Pose;

/// How a working surface moves. Units: velocities m/s, angular velocity rad/s, points m.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Motion {
    /// It does not move.
    #[default]
    Fixed,
    /// A conveyor belt: the surface stays put and its material moves at `velocity`; the
    /// tangential part at the contact enters the relative velocity.
    Belt {
        /// Belt velocity, m/s.
        velocity: DVec3,
    },
    /// A conveyor belt's loop: the surface stays put in `frame` and its material moves at
    /// `speed` along the loop of `conveyor` (see [`Conveyor::velocity`]).
    Conveyor {
        /// The belt's shape in its own frame.
        conveyor: Conveyor,
        /// Its frame in the world.
        frame: Pose,
        /// Belt speed along the carrying strand's +x, m/s.
        speed: f64,
    },
    /// Rigid rotation about the axis through `axis_point` along unit `axis`.
    Rotating {
        /// A point on the axis, m.
        axis_point: DVec3,
        /// Unit axis.
        axis: DVec3,
        /// Angular speed about `axis`, rad/s (right-handed).
        angular_velocity: f64,
    },
    /// Rigid translation at `velocity`.
    Translating {
        /// Velocity, m/s.
        velocity: DVec3,
    },
}

impl Motion {
    /// True when the surface's pose changes with time (a belt moves its material, not its pose).
    pub fn moves_pose(&self) -> bool {
        matches!(self, Motion::Rotating { .. } | Motion::Translating { .. })
    }

    /// The pose at time `t` (s) of a surface whose pose at t = 0 is `pose0`.
    pub fn pose_at(&self, pose0: &Pose, t: f64) -> Pose {
        match *self {
            Motion::Fixed | Motion::Belt { .. } | Motion::Conveyor { .. } => *pose0,
            Motion::Rotating { axis_point, axis, angular_velocity } => {
                let q = DQuat::from_axis_angle(axis, angular_velocity * t);
                Pose::from_parts(axis_point + q * (pose0.translation - axis_point), q * pose0.rotation)
            }
            Motion::Translating { velocity } => Pose::from_parts(pose0.translation + velocity * t, pose0.rotation),
        }
    }

    /// Velocity (m/s) of the surface's material at world point `p` with unit contact
    /// normal `n`.
    ///
    /// # Example
    /// ```
    /// use sypka::{surfaces::Motion, math::DVec3};
    /// let belt = Motion::Belt { velocity: DVec3::new(2.0, 0.0, 1.0) };
    /// assert_eq!(belt.velocity_at(DVec3::ZERO, DVec3::Z), DVec3::new(2.0, 0.0, 0.0));
    /// let drum = Motion::Rotating { axis_point: DVec3::ZERO, axis: DVec3::Y, angular_velocity: 2.0 };
    /// assert!((drum.velocity_at(DVec3::new(0.0, 0.0, -0.5), DVec3::Z) - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-15);
    /// ```
    #[inline]
    pub fn velocity_at(&self, p: DVec3, n: DVec3) -> DVec3 {
        match *self {
            Motion::Fixed => DVec3::ZERO,
            Motion::Belt { velocity } => velocity - n * velocity.dot(n),
            Motion::Conveyor { conveyor, frame, speed } => {
                let v = frame.rotation * conveyor.velocity(frame.inverse_transform_point(p), speed);
                v - n * v.dot(n)
            }
            Motion::Rotating { axis_point, axis, angular_velocity } => (axis * angular_velocity).cross(p - axis_point),
            Motion::Translating { velocity } => velocity,
        }
    }

    /// Angular velocity of the surface's material at world point `p`, rad/s.
    #[inline]
    pub fn angular_velocity_at(&self, p: DVec3) -> DVec3 {
        match *self {
            Motion::Rotating { axis, angular_velocity, .. } => axis * angular_velocity,
            Motion::Conveyor { conveyor, frame, speed } => frame.rotation * conveyor.spin(frame.inverse_transform_point(p), speed),
            _ => DVec3::ZERO,
        }
    }

    /// The largest surface speed within distance `reach` (m) of the axis, m/s.
    pub fn max_speed(&self, reach: f64) -> f64 {
        match *self {
            Motion::Fixed => 0.0,
            Motion::Belt { velocity } | Motion::Translating { velocity } => velocity.length(),
            Motion::Conveyor { speed, .. } => speed.abs(),
            Motion::Rotating { angular_velocity, .. } => angular_velocity.abs() * reach,
        }
    }
}

/// The time window in which a surface exists, s: `from` ≤ t < `until`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Active {
    /// Start, s.
    pub from: f64,
    /// End, s.
    pub until: f64,
}

impl Default for Active {
    fn default() -> Self {
        Active { from: f64::NEG_INFINITY, until: f64::INFINITY }
    }
}

impl Active {
    /// Whether the surface exists at `t`.
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        t >= self.from && t < self.until
    }
}
