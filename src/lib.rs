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
//! **Time**: velocity Verlet (kick, drift, kick) with one step Δt for all particles; the
//! order of the stages is written once, in [`world`]'s `step.rs`. **Results** do not depend
//! on the number of threads (`--threads`), bit for bit.
//!
//! ## Using the library
//! - Build a world in code: [`world::World::new`] with [`materials::Material`]s and a
//!   [`contact::PairTable`], add surfaces ([`surfaces::SurfaceSet::add`]) and particles
//!   ([`world::World::add_particle`]), then [`world::World::step`]; read
//!   `world.particles.force`, `.velocity`, [`world::World::energy`]
//!   (`examples/drop_on_a_plate.rs`).
//! - Run a scenario file: [`scenario::load`], [`scenario::build`], then
//!   [`simulation::run`] with any [`record::Recorder`] (`examples/own_recorder.rs`).
//!
//! | module | holds |
//! |---|---|
//! | [`math`] | `Real = f64`, glam `DVec3` |
//! | [`lanes`] | the `Lanes` trait over f64 and two f64 lanes: what the contact law is written in |
//! | [`materials`] | materials and their moduli |
//! | [`particles`] | the structure-of-arrays particle store |
//! | [`contact`] | the contact law: slots, kernels, pair table, history |
//! | [`neighbours`] | the cell grid, the Verlet list, the pair histories and their upkeep |
//! | [`parallel`] | the thread team, thread ranges, ghost copies, CPU dispatch: all `unsafe` |
//! | [`surfaces`] | working surfaces (rapier colliders), mesh I/O and mesh contacts |
//! | [`integrate`] | time-step choice and guards |
//! | [`insertion`] | particle factories |
//! | [`sensors`] | mass-flow sensors |
//! | [`rng`] | the deterministic random generator |
//! | [`world`] | the world, its step and stages, checkpoints, energy |
//! | [`analysis`] | run statistics |
//! | [`record`] | recorders: MCAP (Foxglove), memory, layout, inspect |
//! | [`simulation`] | the run loop |
//! | [`scenario`] | RON scenario files → world |
//! | [`files`] | reading inputs and writing outputs without losing a file |
//! | [`mod@bench`] | the throughput bench bed |
//! | [`error`] | errors and exit codes |
//!
//! The layout, the step and the thread design: `docs/architecture.md`; the contact law
//! with its equations and sources: `docs/physics.md`.
#![deny(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod clump;
pub mod cluster;
pub mod contact;
pub mod digest;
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
pub mod sweep;
pub mod world;
