pub mod mesh;
pub mod io;
pub mod cdf;
pub mod layout;
