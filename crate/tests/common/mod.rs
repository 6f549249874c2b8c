//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod shared;
pub use shared::shared_dir;
