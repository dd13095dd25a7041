//! sRGB ↔ linear Rec. 709 RGB, the only colour conversions drawloom needs inside.

use drawloom_wif::Rgb8;

/// One sRGB-encoded component in `[0, 1]` to linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// One linear component to sRGB encoding, clamped to `[0, 1]`.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// An 8-bit sRGB colour to linear RGB (through a table: drafts have thousands of threads).
pub fn srgb8_to_linear(c: Rgb8) -> [f32; 3] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| std::array::from_fn(|v| srgb_to_linear(v as f32 / 255.0)));
    c.0.map(|v| table[usize::from(v)])
}

/// Linear RGB to 8-bit sRGB.
pub fn linear_to_srgb8(c: [f32; 3]) -> [u8; 3] {
    c.map(|v| (linear_to_srgb(v) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_every_byte() {
        for v in 0..=255u8 {
            let lin = srgb8_to_linear(Rgb8([v, v, v]));
            assert_eq!(linear_to_srgb8(lin), [v, v, v]);
        }
    }
}
