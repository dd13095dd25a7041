//! Parsers for the command line's numbers, over the same ranges as the scene file's keys
//! ([`drawloom_render::limits`]): a flag outside its range is refused by clap with the value
//! and the range, before any work starts.

use drawloom_render::limits::{self, Range};

/// A whole number in `range`.
fn whole(text: &str, range: Range) -> Result<usize, String> {
    let v: u64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number from {}", range.describe()))?;
    if range.contains(v as f64) {
        Ok(v as usize)
    } else {
        Err(format!("expected a whole number from {}", range.describe()))
    }
}

/// A finite number in `range`.
fn real(text: &str, range: Range) -> Result<f32, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a number from {}", range.describe()))?;
    if range.contains(v) {
        Ok(v as f32)
    } else {
        Err(format!("expected a number from {}", range.describe()))
    }
}

pub fn seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("expected a whole number from 0 to {}", u64::MAX))
}

pub fn image_side(text: &str) -> Result<usize, String> {
    whole(text, limits::IMAGE_SIDE)
}

pub fn spp(text: &str) -> Result<usize, String> {
    whole(text, limits::SPP)
}

pub fn depth(text: &str) -> Result<usize, String> {
    whole(text, limits::MAX_DEPTH)
}

pub fn threads(text: &str) -> Result<usize, String> {
    whole(text, limits::THREADS)
}

pub fn sett(text: &str) -> Result<f64, String> {
    real(text, limits::SETT_PER_INCH).map(f64::from)
}

pub fn sett_cm(text: &str) -> Result<f64, String> {
    real(text, limits::SETT_PER_CM).map(f64::from)
}

pub fn thickness(text: &str) -> Result<f64, String> {
    real(text, limits::THICKNESS_RATIO).map(f64::from)
}

pub fn render_time(text: &str) -> Result<f32, String> {
    real(text, limits::RENDER_TIME)
}

pub fn exposure(text: &str) -> Result<f32, String> {
    real(text, limits::EXPOSURE)
}

pub fn footprint(text: &str) -> Result<f32, String> {
    real(
        text,
        Range {
            min: 1e-6,
            max: 1e6,
        },
    )
}

pub fn theta_degrees(text: &str) -> Result<f32, String> {
    real(
        text,
        Range {
            min: 0.0,
            max: 89.9,
        },
    )
}

/// `--repeats`: `N` or `NxM`, each 1 to 64.
pub fn repeats(text: &str) -> Result<[u32; 2], String> {
    let parts: Vec<&str> = text.split(['x', '×']).collect();
    let one = |t: &str| -> Result<u32, String> {
        match t.trim().parse::<u32>() {
            Ok(n) if (1..=64).contains(&n) => Ok(n),
            _ => Err(format!("`{t}`: a whole number of repeats, 1 to 64")),
        }
    };
    match parts.as_slice() {
        [n] => one(n).map(|n| [n, n]),
        [a, b] => Ok([one(a)?, one(b)?]),
        _ => Err(format!("`{text}`: give N or NxM")),
    }
}

/// `--light`: `sky`, or a lamp's angle from the normal in degrees, 0 to 89.
pub fn bake_light(text: &str) -> Result<drawloom_cloth::bake::BakeLight, String> {
    if text.eq_ignore_ascii_case("sky") {
        return Ok(drawloom_cloth::bake::BakeLight::Sky);
    }
    match text.trim().parse::<f32>() {
        Ok(d) if (0.0..=89.0).contains(&d) => {
            Ok(drawloom_cloth::bake::BakeLight::Lamp(d.to_radians()))
        }
        _ => Err(format!(
            "`{text}`: `sky`, or a lamp's angle from the normal, 0 to 89 degrees"
        )),
    }
}

/// `--mm-per-uv`: 0.01 to 10⁶ millimetres.
pub fn mm_per_uv(text: &str) -> Result<f32, String> {
    match text.trim().parse::<f32>() {
        Ok(v) if (0.01..=1e6).contains(&v) => Ok(v),
        _ => Err(format!(
            "`{text}`: millimetres a unit of UV spans, 0.01 to 10⁶"
        )),
    }
}

/// `--depth` of a PNG: 8 or 16 bits a channel.
pub fn png_depth(text: &str) -> Result<u8, String> {
    match text.trim() {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("`{text}`: 8 or 16 bits a channel")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_take_their_range_and_refuse_the_rest() {
        assert_eq!(spp("16"), Ok(16));
        for bad in ["0", "65537", "1e12", "-1", "x", ""] {
            assert!(spp(bad).is_err(), "{bad}");
        }
        assert_eq!(exposure("-2"), Ok(-2.0));
        for bad in ["NaN", "inf", "-inf", "65"] {
            assert!(exposure(bad).is_err(), "{bad}");
        }
        assert!(threads("100000").is_err());
        assert!(image_side("16385").is_err());
    }
}
