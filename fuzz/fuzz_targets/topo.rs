//! Fuzz the topological-map loader and route planning on what it accepts.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spair::nav::TopoMap;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(map) = TopoMap::parse(Path::new("fuzz.yaml"), text) {
        let names: Vec<String> = map.nodes.iter().map(|n| n.name.clone()).collect();
        if let (Some(a), Some(b)) = (names.first(), names.last()) {
            if let Ok(route) = map.route(a, b) {
                let _ = map.route_length(&route);
            }
        }
        let _ = TopoMap::parse(Path::new("fuzz.yaml"), &map.to_yaml());
    }
});
