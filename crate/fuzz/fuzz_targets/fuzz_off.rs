//! OFF reader: no input may panic; whatever reads has finite coordinates and faces of at least
//! three vertices, and writes and reads back to the same mesh.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_off, write_off};

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_off("fuzz.off", data) {
        assert!(mesh.positions.iter().all(|p| p.is_finite()), "non-finite coordinate read");
        assert!(mesh.faces().all(|f| f.len() >= 3), "face of fewer than 3 vertices read");
        let text = write_off("fuzz.off", &mesh).expect("a mesh the reader produced is writable");
        let back = read_off("fuzz.off", &text).expect("written OFF reads back");
        assert_eq!(back.faces().collect::<Vec<_>>(), mesh.faces().collect::<Vec<_>>());
        assert_eq!(back.num_vertices(), mesh.num_vertices());
        for (a, b) in back.positions.iter().zip(&mesh.positions) {
            for (x, y) in a.to_array().into_iter().zip(b.to_array()) {
                assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()), "{x} != {y}");
            }
        }
    }
});
