//! Fuzz the environment map reader: any bytes give a map whose pixels are usable radiances,
//! or an error, never a panic or an allocation past the pixel cap.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(map) = drawloom_render::EnvMap::from_exr_bytes(data) {
        let (_, value, pdf) = map.sample(0.3, 0.7);
        assert!(value.is_finite() && pdf.is_finite() && pdf >= 0.0);
    }
});
