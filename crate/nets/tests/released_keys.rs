//! The `released` module trees declare exactly the official state_dict keys and shapes
//! (../shared/parity/official-full-keys.tsv), key for key, without allocating any weight.

mod common;

use std::collections::BTreeMap;

use squadgen_nets::info::all_specs;
use squadgen_nets::NetsConfig;

#[test]
fn released_specs_equal_official_keys() {
    let tsv = std::fs::read_to_string(common::parity_dir().join("official-full-keys.tsv"))
        .expect("read tsv");
    let mut official: BTreeMap<String, BTreeMap<String, Vec<usize>>> = BTreeMap::new();
    for line in tsv.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let cols: Vec<&str> = line.split('\t').collect();
        assert!(cols.len() >= 4, "bad line {line}");
        let model = cols[0].split('(').next().unwrap().to_string();
        let shape: Vec<usize> = cols[2].split('x').map(|d| d.parse().expect("shape")).collect();
        assert_eq!(cols[3], "float32");
        let prev = official.entry(model).or_default().insert(cols[1].to_string(), shape);
        assert!(prev.is_none(), "duplicate key {}", cols[1]);
    }
    assert_eq!(official.len(), 3, "models in tsv: {:?}", official.keys());
    for (name, specs) in all_specs(&NetsConfig::released()).unwrap() {
        let want = official.get(&name).unwrap_or_else(|| panic!("model {name} not in tsv"));
        let ours: BTreeMap<String, Vec<usize>> =
            specs.specs.iter().map(|s| (s.key.clone(), s.shape.clone())).collect();
        assert_eq!(ours.len(), specs.specs.len(), "{name}: duplicate keys in our specs");
        let missing: Vec<_> = want.keys().filter(|k| !ours.contains_key(*k)).collect();
        let extra: Vec<_> = ours.keys().filter(|k| !want.contains_key(*k)).collect();
        let misshaped: Vec<_> =
            want.iter().filter(|(k, s)| ours.get(*k).is_some_and(|o| o != *s)).collect();
        assert!(
            missing.is_empty() && extra.is_empty() && misshaped.is_empty(),
            "{name}: missing {missing:?}\nextra {extra:?}\nmis-shaped {misshaped:?}"
        );
        assert_eq!(&ours, want);
    }
}
