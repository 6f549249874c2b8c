//! Field files as `extract --fields` reads them (`.npz`: zip + npy, stored or deflated;
//! `.safetensors`): no input may panic, and fields that read have one value per face, CDF and
//! DCDF clamped to [0, 1].
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::extract::FileFields;

fuzz_target!(|data: &[u8]| {
    // A few mesh sizes, so that the row-count checks pass or fail (the seeds in
    // tests/data/fields are for two faces, with one vertex row or none).
    for (faces, vertices) in [(1, 0), (2, 0), (2, 1), (3, 5)] {
        for name in ["fields.npz", "fields.safetensors"] {
            if let Ok(f) = FileFields::from_named_bytes(name, data, faces, vertices) {
                assert_eq!(f.values.len(), faces);
                for v in &f.values {
                    assert!((0.0..=1.0).contains(&v.cdf) && (0.0..=1.0).contains(&v.dcdf), "{v:?}");
                }
            }
        }
    }
    // The npy and zip layers on their own: fuzz_npz.
});
