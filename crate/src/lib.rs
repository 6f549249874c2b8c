pub mod mesh;
pub mod io;
