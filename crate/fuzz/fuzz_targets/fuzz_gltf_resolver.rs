//! The glTF resource resolver: whatever a buffer's URI says (percent escapes, `..`, slashes of
//! either kind, drive letters, NUL bytes, `file:` and `data:` forms), the reader asks the
//! resolver only for paths inside the glTF file's folder (relative, `/`-separated, without `.`
//! or `..` parts), and no URI panics.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::read_gltf_with_resources;
use std::cell::RefCell;

fuzz_target!(|data: &[u8]| {
    let Ok(uri) = std::str::from_utf8(data) else { return };
    let doc = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
"buffers":[{{"byteLength":36,"uri":"{}"}}],"bufferViews":[{{"buffer":0,"byteLength":36}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}]}}"#,
        json_string_body(uri)
    );
    let asked = RefCell::new(Vec::new());
    let resolve = |relative: &str, _: u64| {
        asked.borrow_mut().push(relative.to_owned());
        // Every other request is answered, so reads past the resolver are exercised too.
        (relative.len() % 2 == 0).then(|| {
            [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
                .iter()
                .flat_map(|c| c.to_le_bytes())
                .collect()
        })
    };
    let _ = read_gltf_with_resources("fuzz.gltf", doc.as_bytes(), &resolve);
    for path in asked.borrow().iter() {
        let b = path.as_bytes();
        let drive = b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':';
        assert!(
            !path.is_empty()
                && !path.starts_with('/')
                && !drive
                && !path.contains(['\\', '\0'])
                && path.split('/').all(|part| !matches!(part, "" | "." | "..")),
            "the resolver was asked for {path:?} (URI {uri:?})"
        );
    }
});

/// `text` escaped for the inside of a JSON string.
fn json_string_body(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out
}
