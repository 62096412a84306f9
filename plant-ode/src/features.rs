//! Features on any ground (`[[terrain.features]]`): steps, curbs, ditches and bumps, added to
//! the ground's heights, and [`TerrainSpec`], a terrain with its features.
//!
//! Frames: world, as the terrain's; `direction_deg` is the heading (counter-clockwise from +x)
//! in which a robot crosses the feature: a step rises toward it, a curb's and a ditch's strip
//! lie across it.

use crate::PlantError;
use crate::terrain::{Grid, Ground, Terrain};
use serde::{Deserialize, Serialize};

/// The shape of a feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureKind {
    /// An edge: `height` is added everywhere beyond the line through `at` across
    /// `direction_deg` (negative: a step down).
    Step,
    /// A raised strip `across` wide (vertical faces), from the line through `at` on.
    Curb,
    /// A trough `across` wide centred on `at`: `height (1 + cos(2 pi s / across)) / 2` at a
    /// distance `s` from its centre line (`height` negative: its depth).
    Ditch,
    /// A round hump of diameter `across` centred on `at`: `height (1 + cos(2 pi r / across)) / 2`.
    Bump,
}

/// One feature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feature {
    /// Its shape.
    pub kind: FeatureKind,
    /// A point on its edge (step, curb) or its centre (ditch, bump), world x, y \[m\].
    pub at: [f64; 2],
    /// Height added \[m\] (negative lowers).
    pub height: f64,
    /// The heading that crosses it \[deg\] (0 = along +x).
    #[serde(default)]
    pub direction_deg: f64,
    /// Width across \[m\] (curb, ditch) or diameter (bump).
    #[serde(default = "default_across")]
    pub across: f64,
    /// Extent along its edge \[m\], centred on `at` (default: unbounded).
    #[serde(default)]
    pub length: Option<f64>,
}

fn default_across() -> f64 {
    0.15
}

impl Feature {
    /// The height the feature adds at `(x, y)` \[m\].
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let d = self.direction_deg.to_radians();
        let (dx, dy) = (x - self.at[0], y - self.at[1]);
        // along the crossing direction, and along the edge
        let s = dx * d.cos() + dy * d.sin();
        let t = -dx * d.sin() + dy * d.cos();
        if self.kind != FeatureKind::Bump && self.length.is_some_and(|l| t.abs() > l / 2.0) {
            return 0.0;
        }
        match self.kind {
            FeatureKind::Step => {
                if s >= 0.0 {
                    self.height
                } else {
                    0.0
                }
            }
            FeatureKind::Curb => {
                if (0.0..=self.across).contains(&s) {
                    self.height
                } else {
                    0.0
                }
            }
            FeatureKind::Ditch => bell(s, self.across) * self.height,
            FeatureKind::Bump => bell(dx.hypot(dy), self.across) * self.height,
        }
    }
}

/// `(1 + cos(2 pi s / w)) / 2` for `|s| <= w / 2`, else 0.
fn bell(s: f64, w: f64) -> f64 {
    if s.abs() <= w / 2.0 {
        0.5 * (1.0 + (std::f64::consts::TAU * s / w).cos())
    } else {
        0.0
    }
}

/// Where a plane with features is sampled: `x = [min, max]`, `y = [min, max]` \[m\] (world), at
/// `cell` \[m\]. Off it there is no ground (as off every sampled ground).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeaturesArea {
    /// x range \[m\].
    pub x: [f64; 2],
    /// y range \[m\].
    pub y: [f64; 2],
    /// Grid spacing \[m\].
    #[serde(default = "default_area_cell")]
    pub cell: f64,
}

fn default_area_cell() -> f64 {
    0.02
}

/// The `[terrain]` table: the ground's kind and its keys, and the features on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainSpec {
    /// The ground.
    #[serde(flatten)]
    pub kind: Terrain,
    /// Steps, curbs, ditches, bumps (world frame).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub features: Vec<Feature>,
    /// Where a plane with features (`flat`, `tilted`, `slope`) is sampled; sampled kinds have
    /// their own extent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub features_area: Option<FeaturesArea>,
}

impl From<Terrain> for TerrainSpec {
    fn from(kind: Terrain) -> Self {
        Self {
            kind,
            features: Vec::new(),
            features_area: None,
        }
    }
}

/// The most features one terrain takes.
pub const MAX_FEATURES: usize = 1000;

impl TerrainSpec {
    /// [`Terrain::check`], and the features' values.
    pub fn check(&self, limits: &crate::limits::Limits) -> Result<(), String> {
        self.kind.check(limits)?;
        let r = crate::limits::check_range;
        if self.features.len() > MAX_FEATURES {
            return Err(format!(
                "features: {} features, at most {MAX_FEATURES}",
                self.features.len()
            ));
        }
        for (k, feature) in self.features.iter().enumerate() {
            let f = |n: &str| format!("features[{k}].{n}");
            r(&f("at[0]"), feature.at[0], -1e6, 1e6, "m")?;
            r(&f("at[1]"), feature.at[1], -1e6, 1e6, "m")?;
            r(&f("height"), feature.height, -10.0, 10.0, "m")?;
            r(
                &f("direction_deg"),
                feature.direction_deg,
                -360.0,
                360.0,
                "deg",
            )?;
            r(&f("across"), feature.across, 1e-3, 1e4, "m")?;
            if let Some(l) = feature.length {
                r(&f("length"), l, 1e-3, 1e6, "m")?;
            }
        }
        let plane = matches!(
            self.kind,
            Terrain::Flat | Terrain::Tilted { .. } | Terrain::Slope { .. }
        );
        match (&self.features_area, plane, self.features.is_empty()) {
            (Some(a), true, false) => {
                r("features_area.cell", a.cell, 0.005, 10.0, "m")?;
                r("features_area.x[0]", a.x[0], -1e6, 1e6, "m")?;
                r("features_area.x[1]", a.x[1], a.x[0] + 2.0 * a.cell, 1e6, "m (above x[0] by two cells)")?;
                r("features_area.y[0]", a.y[0], -1e6, 1e6, "m")?;
                r("features_area.y[1]", a.y[1], a.y[0] + 2.0 * a.cell, 1e6, "m (above y[0] by two cells)")?;
                let n = ((a.x[1] - a.x[0]) / a.cell + 1.0) * ((a.y[1] - a.y[0]) / a.cell + 1.0);
                if n > limits.terrain_cells as f64 {
                    return Err(format!(
                        "features_area.cell: the grid has {n:.3e} points, more than limits.terrain_cells = {}; raise it in [limits] if you mean it",
                        limits.terrain_cells
                    ));
                }
                Ok(())
            }
            (None, true, false) => Err(
                "features_area: missing: a plane with features is sampled over features_area = { x = [min, max], y = [min, max], cell = 0.02 } [m]; off it there is no ground"
                    .into(),
            ),
            (Some(_), false, _) => Err(
                "features_area: only a plane (flat, tilted, slope) with features takes one; sampled ground has its own extent"
                    .into(),
            ),
            (Some(_), true, true) => {
                Err("features_area: given without features".into())
            }
            _ => Ok(()),
        }
    }

    /// The ground with its features: a plane with features sampled over `features_area`, a
    /// grid with the features' heights added to its samples.
    pub fn ground_limited(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> Result<Ground, PlantError> {
        let ground = self.kind.ground_limited(base, limits)?;
        if self.features.is_empty() {
            return Ok(ground);
        }
        let add = |x: f64, y: f64| self.features.iter().map(|f| f.height_at(x, y)).sum::<f64>();
        Ok(match ground {
            Ground::Grid(mut g) => {
                for j in 0..g.ny {
                    for i in 0..g.nx {
                        let (x, y) = (g.x0 + i as f64 * g.dx, g.y0 + j as f64 * g.dy);
                        g.h[j * g.nx + i] += add(x, y);
                    }
                }
                Ground::Grid(g)
            }
            Ground::Plane { .. } => {
                let Some(a) = &self.features_area else {
                    return Err(PlantError::Config(
                        "terrain.features_area: missing (a plane with features is sampled over it)"
                            .into(),
                    ));
                };
                let nx = ((a.x[1] - a.x[0]) / a.cell).round() as usize + 1;
                let ny = ((a.y[1] - a.y[0]) / a.cell).round() as usize + 1;
                Ground::Grid(Grid::sample(
                    nx,
                    ny,
                    [a.x[1] - a.x[0], a.y[1] - a.y[0]],
                    [(a.x[0] + a.x[1]) / 2.0, (a.y[0] + a.y[1]) / 2.0],
                    |_, _, x, y| ground.height(x, y) + add(x, y),
                ))
            }
            Ground::Planks(_) => {
                return Err(PlantError::Config(
                    "terrain.features: planks take no features (give the step as a plank)".into(),
                ));
            }
        })
    }

    /// [`TerrainSpec::ground_limited`] at the default limits.
    pub fn ground(&self, base: Option<&std::path::Path>) -> Result<Ground, PlantError> {
        self.ground_limited(base, &crate::limits::Limits::default())
    }

    /// [`Terrain::extent`], or the features' area for a plane with features.
    pub fn extent(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> Result<Option<[f64; 4]>, PlantError> {
        match (&self.features_area, self.features.is_empty()) {
            (Some(a), false) => Ok(Some([a.x[0], a.x[1], a.y[0], a.y[1]])),
            _ => self.kind.extent(base, limits),
        }
    }

    /// [`Terrain::describe`], with the features counted by kind.
    pub fn describe(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> String {
        let mut s = self.kind.describe(base, limits);
        for f in &self.features {
            s.push_str(
                &format!(
                    "; {:?} of {} m at ({}, {}) crossed toward {} deg",
                    f.kind, f.height, f.at[0], f.at[1], f.direction_deg
                )
                .to_lowercase(),
            );
        }
        s
    }

    /// The file the terrain reads, if any.
    pub fn file_path_mut(&mut self) -> Option<&mut std::path::PathBuf> {
        self.kind.file_path_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::{Feature, FeatureKind, FeaturesArea, TerrainSpec};
    use crate::terrain::{Ground, Terrain};

    fn feature(kind: FeatureKind, height: f64, direction_deg: f64) -> Feature {
        Feature {
            kind,
            at: [2.0, 0.0],
            height,
            direction_deg,
            across: 0.2,
            length: Some(1.0),
        }
    }

    /// Each shape where it should be: a step rises beyond its edge toward its direction, a curb
    /// only over its strip, a ditch and a bump follow their cosine (full at the centre, half a
    /// quarter-width off, none beyond), nothing past the step's length; turned 90 deg the step
    /// rises toward +y.
    #[test]
    fn features_have_their_shapes() {
        let step = feature(FeatureKind::Step, 0.04, 0.0);
        assert_eq!(step.height_at(1.99, 0.0), 0.0);
        assert_eq!(step.height_at(2.01, 0.3), 0.04);
        assert_eq!(step.height_at(5.0, 0.6), 0.0, "beyond its length");
        let up_y = Feature {
            at: [0.0, 1.0],
            length: None,
            ..feature(FeatureKind::Step, 0.04, 90.0)
        };
        assert_eq!(up_y.height_at(7.0, 1.01), 0.04);
        assert_eq!(up_y.height_at(7.0, 0.99), 0.0);
        let curb = feature(FeatureKind::Curb, 0.1, 0.0);
        assert_eq!(curb.height_at(2.1, 0.0), 0.1);
        assert_eq!(curb.height_at(2.21, 0.0), 0.0);
        assert_eq!(curb.height_at(1.99, 0.0), 0.0);
        let ditch = feature(FeatureKind::Ditch, -0.06, 0.0);
        assert!((ditch.height_at(2.0, 0.0) + 0.06).abs() < 1e-15);
        assert!((ditch.height_at(2.05, 0.0) + 0.03).abs() < 1e-12);
        assert_eq!(ditch.height_at(2.11, 0.0), 0.0);
        let bump = feature(FeatureKind::Bump, 0.05, 0.0);
        assert!((bump.height_at(2.0, 0.05) - 0.025).abs() < 1e-12);
        assert_eq!(bump.height_at(2.0, 0.11), 0.0);
    }

    /// Flat ground with a step is sampled over its area (the step where it should be, the
    /// extent the area's); a grid gets the features added to its samples; a plane without an
    /// area, and an area on a grid, are refused by the check.
    #[test]
    fn features_sample_a_plane_and_add_to_a_grid() {
        let mut spec = TerrainSpec::from(Terrain::Flat);
        spec.features.push(Feature {
            length: None,
            ..feature(FeatureKind::Step, 0.04, 0.0)
        });
        let e = spec.check(&Default::default()).unwrap_err();
        assert!(e.starts_with("features_area: missing"), "{e}");
        spec.features_area = Some(FeaturesArea {
            x: [-1.0, 5.0],
            y: [-1.0, 1.0],
            cell: 0.02,
        });
        spec.check(&Default::default()).unwrap();
        let g = spec.ground(None).unwrap();
        assert!(matches!(g, Ground::Grid(_)));
        assert_eq!(g.height(1.9, 0.0), 0.0);
        assert!((g.height(2.1, 0.0) - 0.04).abs() < 1e-12);
        assert_eq!(
            spec.extent(None, &Default::default()).unwrap(),
            Some([-1.0, 5.0, -1.0, 1.0])
        );
        let rough = Terrain::Procedural {
            size_x: 6.0,
            size_y: 2.0,
            center_x: 2.0,
            center_y: 0.0,
            cell: 0.02,
            amplitude: 0.01,
            wavelength: 1.0,
            waves: 4,
            seed: 1,
            flat_radius: 0.0,
            flat_blend: 1.0,
            flat_center: [0.0, 0.0],
            direction_deg: 0.0,
            direction_spread_deg: 180.0,
        };
        let bare = rough.ground(None).unwrap();
        let mut with = TerrainSpec::from(rough);
        with.features = spec.features.clone();
        let g = with.ground(None).unwrap();
        assert!((g.height(3.0, 0.5) - bare.height(3.0, 0.5) - 0.04).abs() < 1e-12);
        assert_eq!(g.height(1.0, 0.5), bare.height(1.0, 0.5));
        with.features_area = spec.features_area.clone();
        let e = with.check(&Default::default()).unwrap_err();
        assert!(e.contains("only a plane"), "{e}");
    }
}
