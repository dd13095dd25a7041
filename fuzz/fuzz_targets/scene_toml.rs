//! Fuzz the scene reader: any text must give a scene or an error that names the file, never a
//! panic, a hang or an allocation past the limits (run with small caps: see `run.sh`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.toml");
    if let Err(e) = drawloom_render::parse_scene(text, path) {
        assert!(e.to_string().starts_with("fuzz.toml"), "{e}");
    }
});
