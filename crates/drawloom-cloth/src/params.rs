//! Every parameter of the cloth model, with its default and where it comes from in the paper.
//!
//! | parameter | default | meaning | paper |
//! |---|---|---|---|
//! | `crimp_deg` | 30 | the angle at which a float dives under the crossing thread, at the cell's edge; the yarn bends from flat to it over the half cell at each end of a float. So long floats are mostly flat (sharp highlights) and plain weave all bend (broad ones): the spread of normals the paper's `σ_x` stands for comes from here | §4.2, `σ_x` of eq. 3 |
//! | `specular` | 0.2 | normal-incidence specular reflectance of a yarn (several fibre layers, more than one interface's 0.04); Schlick to 1 at grazing | eq. 1, 5: `F` |
//! | `specular_tint` | 0.8 | how much the base reflectance takes the thread colour (0 white, 1 the colour): of a yarn's 0.2, one fibre surface's 0.04 is white and the rest has passed through dyed fibre; at 0.5 the sheen kept colours at 56 % of their chroma under a uniform sky | eq. 1: `F(·, λ)` |
//! | `warp_depth` | 0.25 | how far the warp lies below the weft, in mean thread thicknesses: seen at a slant across the wefts, the raised wefts hide that much of it (shot colour), in both models alike | §4.2, after eq. 2 |
//! | `twist_angle_deg` | 25 | angle of the fibres to the yarn axis | §4.2, close-up |
//! | `twist` | Z | twist direction, S or Z | §4.2, close-up |
//! | `fibre_sigma` | 0.15 | spread (rad) of facet normals about a fibre | eq. 5 |
//! | `flatness` | 0.6 | how flat the yarn cross-section is (1 round); scales the normal's turn across the thread | §4.2 ("cylindrical") |
//! | `shadow` | 0.5 | depth of the shadow mask at the ends of floats and beside gaps (0 none) | §4.2, after eq. 5 |
//! | `tau` | 1.0 | optical thickness `τ` of a yarn | eq. 6 |
//! | `density` | 1.2 | fibre density `ρ` at the yarn's centre (modulated by the twist) | eq. 6 |
//! | `hg_g1`, `hg_g2`, `hg_w` | 0.05, −0.05, 0.2 | the two-lobe Henyey–Greenstein of the light through threads (dry material) | eq. 7 |
//! | `fibre_kr` | 0.6 | reflection coefficient `k_r` of stray fibres | eq. 4 |
//! | `fibre_density` | 4.0 | stray fibres per mm² | §4.2, close-up |
//! | `fibre_length_mm` | 0.8 | length of a stray fibre | §4.2, close-up |
//! | `fibre_width_mm` | 0.012 | width of a stray fibre | §4.2, close-up |
//! | `thickness_scale` | 1.0 | cloth thickness as a multiple of the mean thread thickness; it hides gaps seen at an angle | §4.3, gaps |
//! | `near_cells`, `far_cells` | 0.5, 2.0 | footprint radii (cells) below which only the close-up model is used, above which only the distant one; blended in `log2` between | §5, step 2 |

/// S or Z twist: the direction the fibres lean, seen along the yarn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Twist {
    /// Fibres lean like the middle of an `S`.
    S,
    /// Fibres lean like the middle of a `Z`.
    Z,
}

/// Parameters of a cloth material. See the module documentation for each one.
#[derive(Clone, Debug, PartialEq)]
pub struct ClothParams {
    /// The angle (degrees) at which a float dives under the crossing thread.
    pub crimp_deg: f32,
    /// Normal-incidence specular reflectance of a yarn.
    pub specular: f32,
    /// How much the specular reflectance takes the thread colour.
    pub specular_tint: f32,
    /// How far the warp lies below the weft, in mean thread thicknesses.
    pub warp_depth: f32,
    /// Fibre angle to the yarn axis, degrees.
    pub twist_angle_deg: f32,
    /// Twist direction.
    pub twist: Twist,
    /// Facet spread about a fibre, radians.
    pub fibre_sigma: f32,
    /// Flatness of the yarn cross-section.
    pub flatness: f32,
    /// Depth of the shadow mask.
    pub shadow: f32,
    /// Optical thickness `τ`.
    pub tau: f32,
    /// Fibre density `ρ`.
    pub density: f32,
    /// Forward Henyey–Greenstein asymmetry.
    pub hg_g1: f32,
    /// Backward Henyey–Greenstein asymmetry.
    pub hg_g2: f32,
    /// Forward lobe weight.
    pub hg_w: f32,
    /// Stray fibre reflection coefficient `k_r`.
    pub fibre_kr: f32,
    /// Stray fibres per mm².
    pub fibre_density: f32,
    /// Stray fibre length, mm.
    pub fibre_length_mm: f32,
    /// Stray fibre width, mm.
    pub fibre_width_mm: f32,
    /// Cloth thickness over the mean thread thickness.
    pub thickness_scale: f32,
    /// Footprint radius (cells) below which only the close-up model is used.
    pub near_cells: f32,
    /// Footprint radius (cells) above which only the distant model is used.
    pub far_cells: f32,
    /// Seed of the stray fibres' hash.
    pub seed: u32,
}

impl Default for ClothParams {
    fn default() -> Self {
        ClothParams {
            crimp_deg: 30.0,
            specular: 0.2,
            specular_tint: 0.8,
            warp_depth: 0.25,
            twist_angle_deg: 25.0,
            twist: Twist::Z,
            fibre_sigma: 0.15,
            flatness: 0.6,
            shadow: 0.5,
            tau: 1.0,
            density: 1.2,
            hg_g1: 0.05,
            hg_g2: -0.05,
            hg_w: 0.2,
            fibre_kr: 0.6,
            fibre_density: 4.0,
            fibre_length_mm: 0.8,
            fibre_width_mm: 0.012,
            thickness_scale: 1.0,
            near_cells: 0.5,
            far_cells: 2.0,
            seed: 0,
        }
    }
}

/// A parameter that cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    /// A value outside the parameter's range.
    OutOfRange {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f32,
        /// The range it must lie in.
        range: &'static str,
    },
    /// No parameter has this name.
    Unknown {
        /// The name given.
        name: String,
    },
    /// The value does not parse.
    BadValue {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::OutOfRange { name, value, range } => {
                write!(f, "{name} = {value} is outside {range}")
            }
            ParamError::Unknown { name } => write!(
                f,
                "unknown cloth parameter {name:?} (known: {})",
                ClothParams::NAMES.join(", ")
            ),
            ParamError::BadValue {
                name,
                value,
                expected,
            } => write!(f, "{name} = {value:?}: expected {expected}"),
        }
    }
}

impl std::error::Error for ParamError {}

impl ClothParams {
    /// Check every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let check = |name, value: f32, lo: f32, hi: f32, range| {
            if value.is_finite() && value >= lo && value <= hi {
                Ok(())
            } else {
                Err(ParamError::OutOfRange { name, value, range })
            }
        };
        check("crimp_deg", self.crimp_deg, 0.0, 70.0, "[0, 70] degrees")?;
        check("specular", self.specular, 0.0, 1.0, "[0, 1]")?;
        check("specular_tint", self.specular_tint, 0.0, 1.0, "[0, 1]")?;
        check("warp_depth", self.warp_depth, 0.0, 2.0, "[0, 2]")?;
        check(
            "twist_angle_deg",
            self.twist_angle_deg,
            0.0,
            60.0,
            "[0, 60] degrees",
        )?;
        check(
            "fibre_sigma",
            self.fibre_sigma,
            0.02,
            1.5,
            "[0.02, 1.5] radians",
        )?;
        check("flatness", self.flatness, 0.0, 1.0, "[0, 1]")?;
        check("shadow", self.shadow, 0.0, 1.0, "[0, 1]")?;
        check("tau", self.tau, 0.0, 100.0, "[0, 100]")?;
        check("density", self.density, 0.0, 100.0, "[0, 100]")?;
        check("hg_g1", self.hg_g1, 0.0, 0.99, "[0, 0.99]")?;
        check("hg_g2", self.hg_g2, -0.99, 0.0, "[-0.99, 0]")?;
        check("hg_w", self.hg_w, 0.0, 1.0, "[0, 1]")?;
        check("fibre_kr", self.fibre_kr, 0.0, 1.0, "[0, 1]")?;
        check(
            "fibre_density",
            self.fibre_density,
            0.0,
            1000.0,
            "[0, 1000] per mm²",
        )?;
        check(
            "fibre_length_mm",
            self.fibre_length_mm,
            0.0,
            10.0,
            "[0, 10] mm",
        )?;
        check(
            "fibre_width_mm",
            self.fibre_width_mm,
            0.0,
            0.5,
            "[0, 0.5] mm",
        )?;
        check(
            "thickness_scale",
            self.thickness_scale,
            0.0,
            10.0,
            "[0, 10]",
        )?;
        check("near_cells", self.near_cells, 0.0, 100.0, "[0, 100]")?;
        check(
            "far_cells",
            self.far_cells,
            self.near_cells,
            1000.0,
            "[near_cells, 1000]",
        )?;
        Ok(())
    }

    /// Every parameter's name, as [`ClothParams::set`] takes them.
    pub const NAMES: [&'static str; 22] = [
        "crimp_deg",
        "specular",
        "specular_tint",
        "warp_depth",
        "twist_angle_deg",
        "twist",
        "fibre_sigma",
        "flatness",
        "shadow",
        "tau",
        "density",
        "hg_g1",
        "hg_g2",
        "hg_w",
        "fibre_kr",
        "fibre_density",
        "fibre_length_mm",
        "fibre_width_mm",
        "thickness_scale",
        "near_cells",
        "far_cells",
        "seed",
    ];

    /// Set a parameter by name from text (`twist` takes `S` or `Z`, `seed` a whole number, the
    /// rest numbers). The range is checked by
    /// [`ClothParams::validate`].
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let v = value.trim();
        let number = || -> Result<f32, ParamError> {
            v.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ParamError::BadValue {
                    name: name.to_string(),
                    value: value.to_string(),
                    expected: "a number",
                })
        };
        match name {
            "crimp_deg" => self.crimp_deg = number()?,
            "specular" => self.specular = number()?,
            "specular_tint" => self.specular_tint = number()?,
            "warp_depth" => self.warp_depth = number()?,
            "twist_angle_deg" => self.twist_angle_deg = number()?,
            "twist" => {
                self.twist = match v {
                    "S" | "s" => Twist::S,
                    "Z" | "z" => Twist::Z,
                    _ => {
                        return Err(ParamError::BadValue {
                            name: name.to_string(),
                            value: value.to_string(),
                            expected: "S or Z",
                        });
                    }
                }
            }
            "fibre_sigma" => self.fibre_sigma = number()?,
            "flatness" => self.flatness = number()?,
            "shadow" => self.shadow = number()?,
            "tau" => self.tau = number()?,
            "density" => self.density = number()?,
            "hg_g1" => self.hg_g1 = number()?,
            "hg_g2" => self.hg_g2 = number()?,
            "hg_w" => self.hg_w = number()?,
            "fibre_kr" => self.fibre_kr = number()?,
            "fibre_density" => self.fibre_density = number()?,
            "fibre_length_mm" => self.fibre_length_mm = number()?,
            "fibre_width_mm" => self.fibre_width_mm = number()?,
            "thickness_scale" => self.thickness_scale = number()?,
            "near_cells" => self.near_cells = number()?,
            "far_cells" => self.far_cells = number()?,
            "seed" => {
                self.seed = v.parse::<u32>().map_err(|_| ParamError::BadValue {
                    name: name.to_string(),
                    value: value.to_string(),
                    expected: "a whole number",
                })?
            }
            _ => {
                return Err(ParamError::Unknown {
                    name: name.to_string(),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_named_parameter_can_be_set() {
        for name in ClothParams::NAMES {
            let mut p = ClothParams::default();
            let value = match name {
                "twist" => "S",
                "seed" => "7",
                "far_cells" => "3",
                _ => "0.375",
            };
            p.set(name, value).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_ne!(p, ClothParams::default(), "{name} changed nothing");
        }
        let mut p = ClothParams::default();
        assert!(matches!(
            p.set("glossiness", "1"),
            Err(ParamError::Unknown { .. })
        ));
        assert!(matches!(
            p.set("tau", "thick"),
            Err(ParamError::BadValue { .. })
        ));
        p.set("tau", "-1").unwrap();
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange { name: "tau", .. })
        ));
    }
}
