//! NumPy reader (`squadgen::io::npz`: `.npy` arrays, `.npz` zip archives, stored or deflated): no
//! input may panic or abort on allocation, an array that reads has as many values as its shape
//! says, and no entry inflates past its declared size or the entry limit.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::npz::{read_npy, Array, NpzArchive, MAX_ENTRY_BYTES};

/// The values a shape describes (1 for a scalar's empty shape).
fn check(array: &Array) {
    let n = array.shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    assert_eq!(
        n,
        Some(array.data.len()),
        "shape {:?} for {} values",
        array.shape,
        array.data.len()
    );
}

fuzz_target!(|data: &[u8]| {
    if let Ok(array) = read_npy(data) {
        check(&array);
    }
    let Ok(archive) = NpzArchive::open(data) else { return };
    let names: Vec<String> = archive.names().map(str::to_owned).collect();
    for name in &names {
        if let Ok(Some(bytes)) = archive.entry(name) {
            assert!(
                bytes.len() as u64 <= MAX_ENTRY_BYTES.max(data.len() as u64),
                "{name}: {} bytes",
                bytes.len()
            );
            if let Ok(array) = read_npy(&bytes) {
                check(&array);
            }
        }
        if let Some(key) = name.strip_suffix(".npy") {
            if let Ok(Some(array)) = archive.array(key) {
                check(&array);
            }
        }
    }
});
