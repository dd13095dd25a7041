//! Tone mapping: linear radiance to display values in `[0, 1]`, before the sRGB encoding of a
//! PNG. EXR output stays linear and is never tone-mapped.
//!
//! - [`Tonemap::Filmic`] (the default) leaves everything below `0.6` as it is, so that the
//!   cloth's colours under ordinary light are those a clamp would give, and rolls the rest off
//!   along an exponential shoulder that meets the line with the same slope and reaches 1 only
//!   at infinity: `y = t + (1 − t)(1 − e^{−(x − t)/(1 − t)})` for `x > t`, `t = 0.6`. A lamp
//!   seen directly, or a window behind the cloth, keeps its shape instead of a flat white bar.
//!   Per channel, so that what is very bright goes to white, as film does.
//! - [`Tonemap::Aces`]: Narkowicz's fit of the ACES reference rendering transform,
//!   `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, for those who want that look (it
//!   darkens and adds contrast to the mid-tones).
//! - [`Tonemap::Clamp`]: values over 1 clip, as before tone mapping existed.

use drawloom_cloth::Rgb;

/// How linear values become display values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tonemap {
    /// Clip at 1.
    Clamp,
    /// Linear to 0.6, then an exponential shoulder to 1.
    #[default]
    Filmic,
    /// Narkowicz's ACES fit.
    Aces,
}

/// Where the filmic shoulder begins.
const SHOULDER: f32 = 0.6;

impl Tonemap {
    /// The names the command line takes.
    pub const NAMES: [&'static str; 3] = ["clamp", "filmic", "aces"];

    /// The curve by name.
    pub fn from_name(name: &str) -> Option<Tonemap> {
        match name {
            "clamp" => Some(Tonemap::Clamp),
            "filmic" => Some(Tonemap::Filmic),
            "aces" => Some(Tonemap::Aces),
            _ => None,
        }
    }

    /// One channel.
    #[inline]
    pub fn curve(self, x: f32) -> f32 {
        let x = if x.is_finite() { x.max(0.0) } else { 0.0 };
        match self {
            Tonemap::Clamp => x.min(1.0),
            Tonemap::Filmic => {
                if x <= SHOULDER {
                    x
                } else {
                    let room = 1.0 - SHOULDER;
                    SHOULDER + room * (1.0 - (-(x - SHOULDER) / room).exp())
                }
            }
            Tonemap::Aces => {
                ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
            }
        }
    }

    /// A colour, channel by channel.
    #[inline]
    pub fn apply(self, c: Rgb) -> Rgb {
        Rgb::new(self.curve(c.x), self.curve(c.y), self.curve(c.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_rise_from_zero_to_at_most_one() {
        for t in [Tonemap::Clamp, Tonemap::Filmic, Tonemap::Aces] {
            let mut last = -1.0;
            for k in 0..=10_000 {
                let x = k as f32 / 1000.0;
                let y = t.curve(x);
                assert!((0.0..=1.0).contains(&y), "{t:?}({x}) = {y}");
                assert!(y >= last, "{t:?} falls at {x}");
                last = y;
            }
            assert_eq!(t.curve(f32::NAN), 0.0);
            assert_eq!(t.curve(-1.0), 0.0);
        }
    }

    /// The filmic curve keeps what a clamp keeps below its shoulder, meets it smoothly, and
    /// still tells highlights apart far beyond 1.
    #[test]
    fn filmic_keeps_the_mid_tones_and_rolls_the_highlights_off() {
        let f = Tonemap::Filmic;
        for x in [0.0, 0.18, 0.5, 0.6] {
            assert_eq!(f.curve(x), x);
        }
        let slope = (f.curve(0.6 + 1e-3) - f.curve(0.6)) / 1e-3;
        assert!((slope - 1.0).abs() < 0.01, "slope {slope}");
        assert!(f.curve(2.0) < f.curve(4.0) && f.curve(4.0) < 1.0);
        assert!(f.curve(1.0) < 1.0 && f.curve(1.0) > 0.8);
    }
}
