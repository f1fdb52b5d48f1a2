//! # Sypka — bulk cargo as individual particles
//!
//! A discrete-element engine: every particle is a sphere with its own size, mass,
//! velocity and spin, following Newton–Euler under the contact forces of `docs/physics.md`.
//!
//! **Units** are SI everywhere (m, kg, s, N, Pa, rad). **Frame**: one world frame; gravity
//! is a scenario vector. **Signs** (`docs/physics.md` §0): a contact is between body i (always
//! a particle) and body j (a particle or a working surface); the normal `n` points from i
//! to j; the overlap δ > 0; `v_rel` is j's contact-point velocity seen from i, so
//! `v_n = v_rel·n < 0` while approaching; forces are those acting on i.
//!
//! | module | holds |
//! |---|---|
//! | [`math`] | `Real = f64`, glam `DVec3` |
//! | [`materials`] | materials and their moduli |
//! | [`particles`] | the structure-of-arrays particle store |
//! | [`contact`] | the contact law: slots, kernels, pair table, history |
//! | [`neighbours`] | the cell grid for particle–particle pairs |
//! | [`surfaces`] | working surfaces (rapier colliders), mesh I/O and mesh contacts |
//! | [`integrate`] | time-step choice and guards |
//! | [`insertion`] | particle factories |
//! | [`sensors`] | mass-flow sensors |
//! | [`rng`] | the deterministic random generator |
//! | [`world`] | the world and its velocity-Verlet step |
//! | [`analysis`] | run statistics |
//! | [`record`] | recorders: MCAP (Foxglove), memory |
//! | [`simulation`] | the run loop |
//! | [`scenario`] | RON scenario files → world |
//! | [`error`] | errors and exit codes |
#![warn(missing_docs)]

pub mod analysis;
pub mod bench;

pub mod contact;
pub mod error;
pub mod files;
pub mod insertion;
pub mod integrate;
pub mod lanes;
pub mod materials;
pub mod math;
pub mod neighbours;
pub mod parallel;
pub mod particles;
pub mod record;
pub mod rng;
pub mod scenario;
pub mod sensors;
pub mod simulation;
pub mod surfaces;

pub mod world;
