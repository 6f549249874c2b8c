//! STL reader (ascii and binary): no input may panic; a mesh that reads writes as binary STL.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_stl, write_stl};

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_stl("fuzz.stl", data) {
        let bytes = write_stl("fuzz.stl", &mesh).expect("a mesh the reader produced is writable");
        read_stl("fuzz.stl", &bytes).expect("written STL reads back");
    }
});
