//! wakegait-io: case files and their validation, and the result writers (CSV, JSON, VTK,
//! binary glTF).
//! Every file is written atomically (temporary file, then rename).

pub mod atomic;
pub mod config;
pub mod design_config;
pub mod evaluations;
pub mod gltf;
pub mod results;
pub mod vtk;
