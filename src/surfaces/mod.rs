//! Working surfaces: planes, boxes, cylinders and triangle meshes, held as rapier
//! colliders on fixed (or kinematic) rigid bodies; contact geometry against them from
//! parry queries and analytic formulas. The only module that touches rapier and parry.

mod conveyor;
mod liner_grid;
mod mesh_contacts;
pub mod mesh_io;
mod motion;
mod shape;
mod surface_contact;
mod surface_set;

pub use conveyor::Conveyor;
pub use liner_grid::{BoxGrid, CylinderGrid};
pub use mesh_contacts::{sphere_mesh_contacts, MeshScratch};
pub use motion::{Active, Motion};
pub use shape::SurfaceShape;
pub use surface_contact::SurfaceContact;
pub use surface_set::{mesh_shape, SurfaceSet, WorkingSurface};
