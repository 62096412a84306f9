//! Terrain descriptions (serde, shared with scenario files) and their ground-height functions.

use crate::{PlantError, rng::Rng};
use controller::frame::euler_rotation;
use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One inclined plank (a static box), as in the paper's second experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plank {
    /// Centre of the top face, x \[m\] (world).
    pub x: f64,
    /// Centre of the top face, y \[m\].
    pub y: f64,
    /// Height of the top face's centre \[m\].
    #[serde(default)]
    pub z: f64,
    /// Length along x \[m\].
    #[serde(default = "default_plank_length")]
    pub length: f64,
    /// Width along y \[m\].
    #[serde(default = "default_plank_width")]
    pub width: f64,
    /// Slope about y \[deg\] (REP-103 pitch: positive lowers the +x end).
    #[serde(default)]
    pub pitch_deg: f64,
    /// Slope about x \[deg\].
    #[serde(default)]
    pub roll_deg: f64,
}

fn default_plank_length() -> f64 {
    1.0
}
fn default_plank_width() -> f64 {
    0.5
}

/// The ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Terrain {
    /// The plane z = 0.
    Flat,
    /// A plane through the origin tilted by roll and pitch \[deg\] (ZYX, REP-103).
    Tilted {
        /// Roll \[deg\].
        roll_deg: f64,
        /// Pitch \[deg\].
        pitch_deg: f64,
    },
    /// Flat ground plus inclined planks.
    Planks {
        /// The planks.
        planks: Vec<Plank>,
    },
    /// A heightfield of seeded smooth noise (a sum of `waves` plane waves with random
    /// directions and phases).
    Procedural {
        /// Size along x \[m\].
        size_x: f64,
        /// Size along y \[m\].
        size_y: f64,
        /// Centre x \[m\].
        #[serde(default)]
        center_x: f64,
        /// Centre y \[m\].
        #[serde(default)]
        center_y: f64,
        /// Grid spacing \[m\].
        #[serde(default = "default_cell")]
        cell: f64,
        /// Peak amplitude of each wave \[m\].
        amplitude: f64,
        /// Shortest wavelength \[m\] (waves span 1x to 2x of it).
        wavelength: f64,
        /// Number of waves.
        #[serde(default = "default_waves")]
        waves: usize,
        /// Seed.
        #[serde(default)]
        seed: u64,
        /// A flat pad (height 0) of this radius \[m\] around `flat_center` where the team
        /// starts, blended into the noise over `flat_blend` \[m\]; 0 = none.
        #[serde(default)]
        flat_radius: f64,
        /// Blend width \[m\].
        #[serde(default = "default_blend")]
        flat_blend: f64,
        /// Centre of the pad (x, y) \[m\].
        #[serde(default)]
        flat_center: [f64; 2],
        /// Wave directions lie within `direction_spread_deg` of this heading \[deg\] (with the
        /// default spread of 180 every direction is equally likely).
        #[serde(default)]
        direction_deg: f64,
        /// Half-width of the wave directions' range \[deg\]: small values give ridges across
        /// `direction_deg`.
        #[serde(default = "default_spread")]
        direction_spread_deg: f64,
    },
    /// A heightfield from a grayscale PNG (like Gazebo's heightmap worlds): black = 0,
    /// white = `height` \[m\]; the image spans `size_x` by `size_y`, row 0 at +y.
    Png {
        /// The image (relative to the scenario file).
        path: PathBuf,
        /// Size along x \[m\].
        size_x: f64,
        /// Size along y \[m\].
        size_y: f64,
        /// Height of white \[m\].
        height: f64,
        /// Centre x \[m\].
        #[serde(default)]
        center_x: f64,
        /// Centre y \[m\].
        #[serde(default)]
        center_y: f64,
    },
    /// Elevation data as a GeoTIFF (one band; 8-32-bit integer or 32/64-bit float samples;
    /// see [`crate::geotiff`] for the tags and frames). The world origin is the map point
    /// `start` (default: the window's centre), at height 0: world `x = mx (X - start[0])`,
    /// `y = my (Y - start[1])`, `z = vertical_scale v (h - h(start))`, with X east and Y north
    /// in the file's map units and `mx`, `my`, `v` the metres per unit of its CRS
    /// ([`crate::geotiff::Crs`]: 1 for metres, 0.3048 for feet, degrees converted at the
    /// raster's latitude). `x_range`, `y_range`, `pixel_size`, `origin` and `start` are in the
    /// file's map units.
    Geotiff {
        /// The file (relative to the scenario file).
        path: PathBuf,
        /// Window along the map x (the file's units; default: the whole file); samples whose
        /// centres lie in it.
        #[serde(default)]
        x_range: Option<[f64; 2]>,
        /// Window along the map y (the file's units).
        #[serde(default)]
        y_range: Option<[f64; 2]>,
        /// Sample spacing x, y (the file's units), overriding the file's ModelPixelScale.
        #[serde(default)]
        pixel_size: Option<[f64; 2]>,
        /// Map coordinates (the file's units) of the tiepoint pixel's corner (pixel-is-area) or of sample
        /// (0, 0) (pixel-is-point), overriding the file's ModelTiepoint.
        #[serde(default)]
        origin: Option<[f64; 2]>,
        /// Heights are multiplied by this \[1\] (1: the file's units are metres).
        #[serde(default = "default_vertical_scale")]
        vertical_scale: f64,
        /// Map point (the file's units) where the team starts (the world origin).
        #[serde(default)]
        start: Option<[f64; 2]>,
        /// What to do with nodata samples: `refuse` the file (the default) or `fill` them from
        /// their valid neighbours.
        #[serde(default)]
        nodata: Nodata,
    },
    /// A plane rising at `grade_deg` toward the heading `direction_deg` (0 = +x, 90 = +y):
    /// `z = tan(grade) (x cos(direction) + y sin(direction))`. A route along `direction_deg`
    /// drives uphill, against it downhill, across it along the contour (cross slope).
    Slope {
        /// Grade \[deg\] (the angle of steepest ascent; negative falls toward `direction_deg`).
        grade_deg: f64,
        /// Heading of steepest ascent \[deg\] (world frame, counter-clockwise from +x).
        #[serde(default)]
        direction_deg: f64,
    },
    /// Rough ground of an ISO 8608 road class: an isotropic surface whose straight profiles
    /// have the displacement PSD `Gd(n) = Gd(n0) (n / n0)^-waviness` (one-sided, `n` in
    /// cycles/m, `n0 = 0.1` cycles/m) between `wavelength_min` and `wavelength_max`. Give
    /// either `class` (A-H: Gd(n0) at the class's geometric mean, 16e-6 m^3 for A, four times
    /// more each class) or `gd_n0` \[m^3\]. Made as `waves` cosines in seeded directions at
    /// log-spaced spatial frequencies; each cosine's power is its frequency slice's integral of
    /// the radial spectrum that projects onto the class PSD along every straight line
    /// (see [`iso8608_components`]).
    Iso8608 {
        /// Size along x \[m\].
        size_x: f64,
        /// Size along y \[m\].
        size_y: f64,
        /// Centre x \[m\].
        #[serde(default)]
        center_x: f64,
        /// Centre y \[m\].
        #[serde(default)]
        center_y: f64,
        /// Grid spacing \[m\].
        #[serde(default = "default_cell")]
        cell: f64,
        /// The ISO 8608 class (A-H).
        #[serde(default)]
        class: Option<IsoClass>,
        /// Gd(n0) \[m^3\] (instead of `class`).
        #[serde(default)]
        gd_n0: Option<f64>,
        /// The PSD's exponent w \[1\] (ISO 8608: 2).
        #[serde(default = "default_waviness")]
        waviness: f64,
        /// Shortest wavelength \[m\] (default: four grid cells).
        #[serde(default)]
        wavelength_min: Option<f64>,
        /// Longest wavelength \[m\] (default: the larger size).
        #[serde(default)]
        wavelength_max: Option<f64>,
        /// Number of cosines.
        #[serde(default = "default_fractal_waves")]
        waves: usize,
        /// Seed.
        #[serde(default)]
        seed: u64,
        /// Flat start pad radius \[m\] (0 = none).
        #[serde(default)]
        flat_radius: f64,
        /// Blend width \[m\].
        #[serde(default = "default_blend")]
        flat_blend: f64,
        /// Centre of the pad (x, y) \[m\].
        #[serde(default)]
        flat_center: [f64; 2],
    },
    /// Rough ground with a physical spectrum: an isotropic self-affine surface (von Karman
    /// spectrum, `S(k) ~ (1 + (k correlation_length)^2)^-(hurst + 1)`) of RMS height `rms`, by
    /// the spectral representation method (`waves` cosines at log-spaced wavenumbers from the
    /// terrain's size to the grid's Nyquist limit, seeded directions and phases), scaled so the
    /// amplitudes' RMS is exactly `rms`; optional flat start pad as for `procedural`.
    Fractal {
        /// Size along x \[m\].
        size_x: f64,
        /// Size along y \[m\].
        size_y: f64,
        /// Centre x \[m\].
        #[serde(default)]
        center_x: f64,
        /// Centre y \[m\].
        #[serde(default)]
        center_y: f64,
        /// Grid spacing \[m\].
        #[serde(default = "default_cell")]
        cell: f64,
        /// RMS height \[m\].
        rms: f64,
        /// Correlation length \[m\]: wavelengths much longer than it carry no more energy.
        correlation_length: f64,
        /// Hurst exponent \[1\] in [0, 1]: 1 smooth, 0.5 Brownian, near 0 rough at every scale.
        #[serde(default = "default_hurst")]
        hurst: f64,
        /// Number of cosines.
        #[serde(default = "default_fractal_waves")]
        waves: usize,
        /// Seed.
        #[serde(default)]
        seed: u64,
        /// Flat start pad radius \[m\] (0 = none).
        #[serde(default)]
        flat_radius: f64,
        /// Blend width \[m\].
        #[serde(default = "default_blend")]
        flat_blend: f64,
        /// Centre of the pad (x, y) \[m\].
        #[serde(default)]
        flat_center: [f64; 2],
    },
}

/// What a GeoTIFF's nodata samples become.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Nodata {
    /// A file with nodata inside the window is refused (with the count).
    #[default]
    Refuse,
    /// Filled from the valid neighbours, ring by ring.
    Fill,
}

/// The ISO 8608 road classes, A (very good) to H (very poor).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum IsoClass {
    /// Gd(n0) = 16e-6 m^3.
    #[serde(alias = "a")]
    A,
    /// 64e-6 m^3.
    #[serde(alias = "b")]
    B,
    /// 256e-6 m^3.
    #[serde(alias = "c")]
    C,
    /// 1024e-6 m^3.
    #[serde(alias = "d")]
    D,
    /// 4096e-6 m^3.
    #[serde(alias = "e")]
    E,
    /// 16384e-6 m^3.
    #[serde(alias = "f")]
    F,
    /// 65536e-6 m^3.
    #[serde(alias = "g")]
    G,
    /// 262144e-6 m^3.
    #[serde(alias = "h")]
    H,
}

impl IsoClass {
    /// Every class, A to H.
    pub const ALL: [IsoClass; 8] = [
        IsoClass::A,
        IsoClass::B,
        IsoClass::C,
        IsoClass::D,
        IsoClass::E,
        IsoClass::F,
        IsoClass::G,
        IsoClass::H,
    ];

    /// Gd(n0) \[m^3\] at the class's geometric mean (ISO 8608 Table 1: 16e-6 m^3 for A, each
    /// class four times the one before; the class's bounds are half and twice this).
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class's letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }
}

/// ISO 8608's reference spatial frequency n0 \[cycles/m\].
pub const ISO8608_N0: f64 = 0.1;

fn default_waviness() -> f64 {
    2.0
}

fn default_vertical_scale() -> f64 {
    1.0
}
fn default_hurst() -> f64 {
    0.8
}
fn default_fractal_waves() -> usize {
    300
}

fn default_cell() -> f64 {
    0.05
}
fn default_waves() -> usize {
    6
}
fn default_blend() -> f64 {
    1.0
}
fn default_spread() -> f64 {
    180.0
}

/// A sampled height grid: `h[iy * nx + ix]` at `x = x0 + ix * dx`, `y = y0 + iy * dy`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// Lowest x \[m\].
    pub x0: f64,
    /// Lowest y \[m\].
    pub y0: f64,
    /// Spacing x \[m\].
    pub dx: f64,
    /// Spacing y \[m\].
    pub dy: f64,
    /// Heights \[m\].
    pub h: Vec<f64>,
}

/// An upper bound of a [`Grid`]'s surface over any rectangle, from the maxima of blocks of
/// `BLOCK` x `BLOCK` cells: the collision callback skips ODE's heightfield collider for a geom
/// whose box lies above it (the triangulated surface inside a cell never rises above the
/// cell's highest sample, so the skipped call would have found nothing).
#[derive(Debug, Clone)]
pub struct HeightBound {
    /// The grid's lowest corner (x, y) and spacing (dx, dy) \[m\], and its samples along x, y
    /// (the heights themselves are only needed for the block maxima).
    origin: [f64; 2],
    spacing: [f64; 2],
    samples: [usize; 2],
    /// Blocks along x, y.
    bnx: usize,
    bny: usize,
    /// Highest sample of each block (its edges included) [m].
    bmax: Vec<f64>,
}

impl HeightBound {
    /// Cells per block side.
    pub const BLOCK: usize = 8;

    /// The bound for `grid`.
    pub fn new(grid: &Grid) -> Self {
        let b = Self::BLOCK;
        let cx = (grid.nx - 1).div_ceil(b).max(1);
        let cy = (grid.ny - 1).div_ceil(b).max(1);
        let mut bmax = vec![f64::NEG_INFINITY; cx * cy];
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                let h = grid.h[j * grid.nx + i];
                // a sample on a block's edge belongs to both blocks
                for bj in [j.saturating_sub(1) / b, j / b] {
                    for bi in [i.saturating_sub(1) / b, i / b] {
                        if bi < cx && bj < cy {
                            let m = &mut bmax[bj * cx + bi];
                            *m = m.max(h);
                        }
                    }
                }
            }
        }
        Self {
            origin: [grid.x0, grid.y0],
            spacing: [grid.dx, grid.dy],
            samples: [grid.nx, grid.ny],
            bnx: cx,
            bny: cy,
            bmax,
        }
    }

    /// The highest the surface gets over `[x0, x1] x [y0, y1]` \[m\] (an upper bound), or `None`
    /// when the rectangle is not inside the grid (there the caller asks ODE).
    pub fn max_over(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Option<f64> {
        let ([ox, oy], [dx, dy]) = (self.origin, self.spacing);
        let fx0 = (x0 - ox) / dx;
        let fx1 = (x1 - ox) / dx;
        let fy0 = (y0 - oy) / dy;
        let fy1 = (y1 - oy) / dy;
        let (nx, ny) = ((self.samples[0] - 1) as f64, (self.samples[1] - 1) as f64);
        // NaN fails these too
        if !(fx0 >= 0.0 && fx1 <= nx && fy0 >= 0.0 && fy1 <= ny && fx0 <= fx1 && fy0 <= fy1) {
            return None;
        }
        let b = Self::BLOCK as f64;
        let (bi0, bi1) = ((fx0 / b) as usize, ((fx1 / b) as usize).min(self.bnx - 1));
        let (bj0, bj1) = ((fy0 / b) as usize, ((fy1 / b) as usize).min(self.bny - 1));
        let mut m = f64::NEG_INFINITY;
        for bj in bj0..=bj1 {
            for bi in bi0..=bi1 {
                m = m.max(self.bmax[bj * self.bnx + bi]);
            }
        }
        Some(m)
    }
}

impl Grid {
    /// A grid of `nx` x `ny` samples spanning `size` \[m\] around `center`, sample (ix, iy) at
    /// (x, y) given by `f(ix, iy, x, y)`.
    pub fn sample(
        nx: usize,
        ny: usize,
        size: [f64; 2],
        center: [f64; 2],
        f: impl Fn(usize, usize, f64, f64) -> f64,
    ) -> Self {
        let (x0, y0) = (center[0] - size[0] / 2.0, center[1] - size[1] / 2.0);
        let (dx, dy) = (size[0] / (nx - 1) as f64, size[1] / (ny - 1) as f64);
        let mut h = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                h.push(f(i, j, x0 + i as f64 * dx, y0 + j as f64 * dy));
            }
        }
        Self {
            nx,
            ny,
            x0,
            y0,
            dx,
            dy,
            h,
        }
    }

    /// The cell holding `(x, y)` (clamped to the grid): its lower corner's indices and the
    /// position inside it, each in [0, 1].
    fn locate(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let fx = ((x - self.x0) / self.dx).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y - self.y0) / self.dy).clamp(0.0, (self.ny - 1) as f64);
        let ix = (fx.floor() as usize).min(self.nx - 2);
        let iy = (fy.floor() as usize).min(self.ny - 2);
        (ix, iy, fx - ix as f64, fy - iy as f64)
    }

    /// Bilinear height at `(x, y)` (clamped to the grid).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (ix, iy, tx, ty) = self.locate(x, y);
        let at = |i: usize, j: usize| self.h[j * self.nx + i];
        let a = at(ix, iy) * (1.0 - tx) + at(ix + 1, iy) * tx;
        let b = at(ix, iy + 1) * (1.0 - tx) + at(ix + 1, iy + 1) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// Height \[m\] and a continuous gradient [dh/dx, dh/dy] at `(x, y)`: the samples' central
    /// differences (one-sided at the border), interpolated bilinearly like the height. The
    /// height is the bilinear one ([`Grid::height`]); the gradient is smooth across cell edges,
    /// where the bilinear surface's own gradient jumps.
    pub fn height_and_slope(&self, x: f64, y: f64) -> (f64, [f64; 2]) {
        let (ix, iy, tx, ty) = self.locate(x, y);
        let at = |i: usize, j: usize| self.h[j * self.nx + i];
        let grad = |i: usize, j: usize| {
            let (i0, i1) = (i.saturating_sub(1), (i + 1).min(self.nx - 1));
            let (j0, j1) = (j.saturating_sub(1), (j + 1).min(self.ny - 1));
            [
                (at(i1, j) - at(i0, j)) / ((i1 - i0) as f64 * self.dx),
                (at(i, j1) - at(i, j0)) / ((j1 - j0) as f64 * self.dy),
            ]
        };
        let mix = |a: f64, b: f64, c: f64, d: f64| {
            (a * (1.0 - tx) + b * tx) * (1.0 - ty) + (c * (1.0 - tx) + d * tx) * ty
        };
        let (g00, g10, g01, g11) = (
            grad(ix, iy),
            grad(ix + 1, iy),
            grad(ix, iy + 1),
            grad(ix + 1, iy + 1),
        );
        let h = mix(
            at(ix, iy),
            at(ix + 1, iy),
            at(ix, iy + 1),
            at(ix + 1, iy + 1),
        );
        // outside the grid the height is clamped, so it does not change along that axis
        let inside = |v: f64, lo: f64, d: f64, n: usize| v >= lo && v <= lo + d * (n - 1) as f64;
        let gx = if inside(x, self.x0, self.dx, self.nx) {
            mix(g00[0], g10[0], g01[0], g11[0])
        } else {
            0.0
        };
        let gy = if inside(y, self.y0, self.dy, self.ny) {
            mix(g00[1], g10[1], g01[1], g11[1])
        } else {
            0.0
        };
        (h, [gx, gy])
    }

    /// Largest slope \[rad\] between neighbouring samples.
    pub fn max_slope(&self) -> f64 {
        let mut m: f64 = 0.0;
        for j in 0..self.ny {
            for i in 0..self.nx {
                let h = self.h[j * self.nx + i];
                if i + 1 < self.nx {
                    m = m.max(((self.h[j * self.nx + i + 1] - h) / self.dx).abs());
                }
                if j + 1 < self.ny {
                    m = m.max(((self.h[(j + 1) * self.nx + i] - h) / self.dy).abs());
                }
            }
        }
        m.atan()
    }
}

/// A terrain ready to build: analytic, or sampled.
#[derive(Debug, Clone, PartialEq)]
pub enum Ground {
    /// Plane with unit normal n through the origin.
    Plane {
        /// Unit normal, world frame.
        n: Vector3<f64>,
    },
    /// Flat plus planks.
    Planks(Vec<Plank>),
    /// A grid.
    Grid(Grid),
}

impl Plank {
    /// The plank's rotation (roll, then pitch; no yaw), plank frame to world frame.
    pub fn rotation(&self) -> Rotation3<f64> {
        euler_rotation(self.roll_deg.to_radians(), self.pitch_deg.to_radians(), 0.0)
    }
}

impl Terrain {
    /// Check the terrain's values and the grid it makes against `limits`; errors start with
    /// the field (`amplitude: ...`, without the `terrain.` prefix).
    pub fn check(&self, limits: &crate::limits::Limits) -> Result<(), String> {
        let r = crate::limits::check_range;
        let cells = |nx: f64, ny: f64| -> Result<(), String> {
            let n = nx * ny;
            if n.is_nan() || n > limits.terrain_cells as f64 {
                return Err(format!(
                    "cell: the grid has {nx:.0} x {ny:.0} = {n:.3e} points, more than limits.terrain_cells = {} (about {} MB at an estimated 24 bytes a point); raise it in [limits] if you mean it",
                    limits.terrain_cells,
                    limits.terrain_cells.saturating_mul(24) / 1_000_000
                ));
            }
            Ok(())
        };
        // a sampled grid of cosines (fractal, ISO 8608): its cell, size and centre
        let sampled = |cell: f64, size_x: f64, size_y: f64, cx: f64, cy: f64| {
            r("cell", cell, 0.005, 10.0, "m")?;
            r("size_x", size_x, 2.0 * cell, 1e5, "m (at least two cells)")?;
            r("size_y", size_y, 2.0 * cell, 1e5, "m (at least two cells)")?;
            cells(size_x / cell + 1.0, size_y / cell + 1.0)?;
            r("center_x", cx, -1e6, 1e6, "m")?;
            r("center_y", cy, -1e6, 1e6, "m")
        };
        // the flat start pad (procedural, fractal, ISO 8608)
        let pad = |radius: f64, blend: f64, center: [f64; 2]| {
            r("flat_radius", radius, 0.0, 1e5, "m")?;
            r("flat_blend", blend, 0.0, 1e5, "m")?;
            r("flat_center[0]", center[0], -1e6, 1e6, "m")?;
            r("flat_center[1]", center[1], -1e6, 1e6, "m")
        };
        match self {
            Terrain::Flat => Ok(()),
            Terrain::Tilted {
                roll_deg,
                pitch_deg,
            } => {
                r("roll_deg", *roll_deg, -80.0, 80.0, "deg")?;
                r("pitch_deg", *pitch_deg, -80.0, 80.0, "deg")
            }
            Terrain::Planks { planks } => {
                for (k, p) in planks.iter().enumerate() {
                    let f = |n: &str| format!("planks[{k}].{n}");
                    r(&f("x"), p.x, -1e6, 1e6, "m")?;
                    r(&f("y"), p.y, -1e6, 1e6, "m")?;
                    r(&f("z"), p.z, -100.0, 100.0, "m")?;
                    r(&f("length"), p.length, 0.01, 1e4, "m")?;
                    r(&f("width"), p.width, 0.01, 1e4, "m")?;
                    r(&f("pitch_deg"), p.pitch_deg, -80.0, 80.0, "deg")?;
                    r(&f("roll_deg"), p.roll_deg, -80.0, 80.0, "deg")?;
                }
                Ok(())
            }
            Terrain::Procedural {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                amplitude,
                wavelength,
                waves,
                flat_radius,
                flat_blend,
                flat_center,
                direction_deg,
                direction_spread_deg,
                ..
            } => {
                r("direction_deg", *direction_deg, -360.0, 360.0, "deg")?;
                r(
                    "direction_spread_deg",
                    *direction_spread_deg,
                    0.0,
                    180.0,
                    "deg",
                )?;
                r("cell", *cell, 1e-3, 100.0, "m")?;
                r("size_x", *size_x, 2.0 * cell, 1e5, "m (at least two cells)")?;
                r("size_y", *size_y, 2.0 * cell, 1e5, "m (at least two cells)")?;
                cells(size_x / cell + 1.0, size_y / cell + 1.0)?;
                r("center_x", *center_x, -1e6, 1e6, "m")?;
                r("center_y", *center_y, -1e6, 1e6, "m")?;
                r("amplitude", *amplitude, 0.0, 100.0, "m")?;
                r(
                    "wavelength",
                    *wavelength,
                    2.0 * cell,
                    1e6,
                    "m (a wave shorter than two grid cells cannot be represented)",
                )?;
                if *waves > 1000 {
                    return Err(format!("waves: {waves} must be in [0, 1000]"));
                }
                pad(*flat_radius, *flat_blend, *flat_center)
            }
            Terrain::Png {
                size_x,
                size_y,
                height,
                center_x,
                center_y,
                ..
            } => {
                r("size_x", *size_x, 0.01, 1e5, "m")?;
                r("size_y", *size_y, 0.01, 1e5, "m")?;
                r("height", *height, 0.0, 1000.0, "m")?;
                r("center_x", *center_x, -1e6, 1e6, "m")?;
                r("center_y", *center_y, -1e6, 1e6, "m")
            }
            Terrain::Geotiff {
                x_range,
                y_range,
                pixel_size,
                origin,
                vertical_scale,
                start,
                ..
            } => {
                if let Some([a, b]) = x_range {
                    r("x_range[0]", *a, -1e8, 1e8, "m")?;
                    r("x_range[1]", *b, -1e8, 1e8, "m")?;
                    if b <= a {
                        return Err(format!("x_range: [{a}, {b}] must be increasing"));
                    }
                }
                if let Some([a, b]) = y_range {
                    r("y_range[0]", *a, -1e8, 1e8, "m")?;
                    r("y_range[1]", *b, -1e8, 1e8, "m")?;
                    if b <= a {
                        return Err(format!("y_range: [{a}, {b}] must be increasing"));
                    }
                }
                if let Some(p) = pixel_size {
                    r("pixel_size[0]", p[0], 1e-7, 1e5, "(the file's map units)")?;
                    r("pixel_size[1]", p[1], 1e-7, 1e5, "(the file's map units)")?;
                }
                if let Some(p) = origin {
                    r("origin[0]", p[0], -1e8, 1e8, "m")?;
                    r("origin[1]", p[1], -1e8, 1e8, "m")?;
                }
                if let Some(p) = start {
                    r("start[0]", p[0], -1e8, 1e8, "m")?;
                    r("start[1]", p[1], -1e8, 1e8, "m")?;
                }
                r("vertical_scale", *vertical_scale, 0.0, 1e3, "")
            }
            Terrain::Slope {
                grade_deg,
                direction_deg,
            } => {
                r("grade_deg", *grade_deg, -80.0, 80.0, "deg")?;
                r("direction_deg", *direction_deg, -360.0, 360.0, "deg")
            }
            Terrain::Iso8608 {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                class,
                gd_n0,
                waviness,
                wavelength_min,
                wavelength_max,
                waves,
                flat_radius,
                flat_blend,
                flat_center,
                ..
            } => {
                sampled(*cell, *size_x, *size_y, *center_x, *center_y)?;
                match (class, gd_n0) {
                    (Some(_), Some(_)) => {
                        return Err("class: give either class or gd_n0, not both".into());
                    }
                    (None, None) => {
                        return Err(
                            "class: missing: give the ISO 8608 class (\"A\" to \"H\") or gd_n0 [m^3]"
                                .into(),
                        );
                    }
                    (None, Some(g)) => r("gd_n0", *g, 0.0, 1.0, "m^3")?,
                    (Some(_), None) => {}
                }
                r("waviness", *waviness, 1.0, 3.0, "")?;
                let lmin = wavelength_min.unwrap_or(4.0 * cell);
                r(
                    "wavelength_min",
                    lmin,
                    2.0 * cell,
                    1e5,
                    "m (a wave shorter than two grid cells cannot be represented)",
                )?;
                let lmax = wavelength_max.unwrap_or(size_x.max(*size_y));
                r(
                    "wavelength_max",
                    lmax,
                    lmin * 1.001,
                    1e6,
                    "m (longer than wavelength_min)",
                )?;
                if !(1..=1000).contains(waves) {
                    return Err(format!("waves: {waves} must be in [1, 1000]"));
                }
                pad(*flat_radius, *flat_blend, *flat_center)
            }
            Terrain::Fractal {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                rms,
                correlation_length,
                hurst,
                waves,
                flat_radius,
                flat_blend,
                flat_center,
                ..
            } => {
                sampled(*cell, *size_x, *size_y, *center_x, *center_y)?;
                r("rms", *rms, 0.0, 100.0, "m")?;
                r(
                    "correlation_length",
                    *correlation_length,
                    2.0 * cell,
                    1e5,
                    "m (at least two grid cells)",
                )?;
                r("hurst", *hurst, 0.0, 1.0, "")?;
                if !(1..=1000).contains(waves) {
                    return Err(format!("waves: {waves} must be in [1, 1000]"));
                }
                pad(*flat_radius, *flat_blend, *flat_center)
            }
        }
    }

    /// The rectangle `[x_min, x_max, y_min, y_max]` \[m\] (world frame) the ground covers, or
    /// `None` for ground without an edge (planes; planks lie on a plane). Off a sampled ground
    /// there is nothing to stand on: a robot driving off it falls.
    pub fn extent(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> Result<Option<[f64; 4]>, PlantError> {
        let around = |size_x: f64, size_y: f64, cx: f64, cy: f64| {
            Some([
                cx - size_x / 2.0,
                cx + size_x / 2.0,
                cy - size_y / 2.0,
                cy + size_y / 2.0,
            ])
        };
        Ok(match self {
            Terrain::Flat
            | Terrain::Tilted { .. }
            | Terrain::Slope { .. }
            | Terrain::Planks { .. } => None,
            Terrain::Procedural {
                size_x,
                size_y,
                center_x,
                center_y,
                ..
            }
            | Terrain::Png {
                size_x,
                size_y,
                center_x,
                center_y,
                ..
            }
            | Terrain::Fractal {
                size_x,
                size_y,
                center_x,
                center_y,
                ..
            }
            | Terrain::Iso8608 {
                size_x,
                size_y,
                center_x,
                center_y,
                ..
            } => around(*size_x, *size_y, *center_x, *center_y),
            Terrain::Geotiff { .. } => match self.ground_limited(base, limits)? {
                Ground::Grid(g) => Some([
                    g.x0,
                    g.x0 + (g.nx - 1) as f64 * g.dx,
                    g.y0,
                    g.y0 + (g.ny - 1) as f64 * g.dy,
                ]),
                _ => None,
            },
        })
    }

    /// The ground in a line, for reports (`metrics.json`'s `ground`): its kind and what
    /// defines it; an ISO 8608 ground with its profiles' RMS height over its band, a GeoTIFF
    /// with its CRS (read from the file, within `limits` as the plant read it) and how its
    /// units became metres.
    pub fn describe(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> String {
        match self {
            Terrain::Flat => "flat".into(),
            Terrain::Tilted {
                roll_deg,
                pitch_deg,
            } => format!("tilted plane: roll {roll_deg} deg, pitch {pitch_deg} deg"),
            Terrain::Slope {
                grade_deg,
                direction_deg,
            } => format!("slope: {grade_deg} deg rising toward {direction_deg} deg"),
            Terrain::Planks { planks } => format!("{} plank(s) on flat ground", planks.len()),
            Terrain::Procedural {
                amplitude,
                wavelength,
                seed,
                ..
            } => format!(
                "procedural: {amplitude} m waves of {wavelength}-{} m, seed {seed}",
                2.0 * wavelength
            ),
            Terrain::Png { path, height, .. } => {
                format!("png heightmap {} (white = {height} m)", path.display())
            }
            Terrain::Geotiff { path, .. } => {
                let full = match base {
                    Some(b) if path.is_relative() => b.join(path),
                    _ => path.clone(),
                };
                match crate::geotiff::read(&full, limits.terrain_cells, None, None) {
                    Ok(r) => format!("geotiff {}: {}", path.display(), r.crs.name),
                    Err(e) => format!("geotiff {}: {e}", path.display()),
                }
            }
            Terrain::Fractal {
                rms,
                correlation_length,
                hurst,
                seed,
                ..
            } => format!(
                "fractal: RMS {rms} m, correlation length {correlation_length} m, Hurst {hurst}, seed {seed}"
            ),
            Terrain::Iso8608 {
                size_x,
                size_y,
                cell,
                class,
                gd_n0,
                waviness,
                wavelength_min,
                wavelength_max,
                seed,
                ..
            } => {
                let gd = class.map_or(gd_n0.unwrap_or(0.0), IsoClass::gd_n0);
                let lmin = wavelength_min.unwrap_or(4.0 * cell);
                let lmax = wavelength_max.unwrap_or(size_x.max(*size_y));
                let which = class.map_or("Gd(n0) given".to_string(), |c| {
                    format!("class {}", c.letter())
                });
                format!(
                    "iso8608: {which} (Gd(n0) {:.0}e-6 m^3, w {waviness}), wavelengths {lmin}-{lmax} m: profile RMS {:.1} mm, seed {seed}",
                    gd * 1e6,
                    1e3 * iso8608_rms(gd, *waviness, [1.0 / lmax, 1.0 / lmin])
                )
            }
        }
    }

    /// The file this terrain reads, if any (relative paths against the scenario's folder).
    pub fn file_path_mut(&mut self) -> Option<&mut PathBuf> {
        match self {
            Terrain::Png { path, .. } | Terrain::Geotiff { path, .. } => Some(path),
            _ => None,
        }
    }

    /// Sample or set up the terrain. `base` resolves relative PNG paths. A PNG larger than
    /// the default `limits.terrain_cells` is refused (see [`Terrain::ground_limited`]).
    pub fn ground(&self, base: Option<&std::path::Path>) -> Result<Ground, PlantError> {
        self.ground_limited(base, &crate::limits::Limits::default())
    }

    /// As [`Terrain::ground`], with a PNG's pixel count bounded by `limits.terrain_cells`
    /// (checked from the header, before the image is decoded).
    pub fn ground_limited(
        &self,
        base: Option<&std::path::Path>,
        limits: &crate::limits::Limits,
    ) -> Result<Ground, PlantError> {
        Ok(match self {
            Terrain::Flat => Ground::Plane { n: Vector3::z() },
            Terrain::Tilted {
                roll_deg,
                pitch_deg,
            } => {
                let r = euler_rotation(roll_deg.to_radians(), pitch_deg.to_radians(), 0.0);
                Ground::Plane {
                    n: r * Vector3::z(),
                }
            }
            Terrain::Planks { planks } => Ground::Planks(planks.clone()),
            Terrain::Procedural {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                amplitude,
                wavelength,
                waves,
                seed,
                flat_radius,
                flat_blend,
                flat_center,
                direction_deg,
                direction_spread_deg,
            } => {
                if !(*cell > 0.0 && *size_x > 2.0 * cell && *size_y > 2.0 * cell) {
                    return Err(PlantError::Config(format!(
                        "terrain.procedural: size {size_x} x {size_y} m must span at least two cells of {cell} m"
                    )));
                }
                let nx = (size_x / cell).round() as usize + 1;
                let ny = (size_y / cell).round() as usize + 1;
                let mut rng = Rng(*seed ^ 0x7465_7272_6169_6e00);
                let comps: Vec<(f64, f64, f64, f64)> = (0..*waves)
                    .map(|_| {
                        let u = rng.uniform();
                        let dir = if *direction_spread_deg >= 180.0 {
                            // every direction (kept exactly as before the spread existed)
                            u * std::f64::consts::TAU
                        } else {
                            (direction_deg + (2.0 * u - 1.0) * direction_spread_deg).to_radians()
                        };
                        let lambda = wavelength * (1.0 + rng.uniform());
                        let phase = rng.uniform() * std::f64::consts::TAU;
                        let amp = amplitude * (0.5 + 0.5 * rng.uniform());
                        (dir, lambda, phase, amp)
                    })
                    .collect();
                Ground::Grid(Grid::sample(
                    nx,
                    ny,
                    [*size_x, *size_y],
                    [*center_x, *center_y],
                    |_, _, x, y| {
                        let noise = comps
                            .iter()
                            .map(|&(d, l, p, a)| {
                                a * ((x * d.cos() + y * d.sin()) * std::f64::consts::TAU / l + p)
                                    .sin()
                            })
                            .sum::<f64>();
                        // the start pad: smoothstep from 0 (inside) to 1 (outside the blend)
                        pad_weight(x, y, *flat_radius, *flat_blend, *flat_center) * noise
                    },
                ))
            }
            Terrain::Png {
                path,
                size_x,
                size_y,
                height,
                center_x,
                center_y,
            } => {
                let full = match base {
                    Some(b) if path.is_relative() => b.join(path),
                    _ => path.clone(),
                };
                let (w, hgt, px) = read_gray_png(&full, limits.terrain_cells)?;
                let (nx, ny) = (w, hgt);
                if nx < 2 || ny < 2 {
                    return Err(PlantError::Config(format!(
                        "{}: image must be at least 2 x 2 pixels",
                        full.display()
                    )));
                }
                // image row 0 is the far (+y) edge
                Ground::Grid(Grid::sample(
                    nx,
                    ny,
                    [*size_x, *size_y],
                    [*center_x, *center_y],
                    |i, j, _, _| px[(ny - 1 - j) * nx + i] * height,
                ))
            }
            Terrain::Geotiff {
                path,
                x_range,
                y_range,
                pixel_size,
                origin,
                vertical_scale,
                start,
                nodata,
            } => {
                let full = match base {
                    Some(b) if path.is_relative() => b.join(path),
                    _ => path.clone(),
                };
                geotiff_grid(
                    &full,
                    limits.terrain_cells,
                    (*x_range, *y_range),
                    (*pixel_size, *origin),
                    *vertical_scale,
                    *start,
                    *nodata,
                )?
            }
            Terrain::Slope {
                grade_deg,
                direction_deg,
            } => {
                let (g, d) = (grade_deg.to_radians(), direction_deg.to_radians());
                Ground::Plane {
                    n: Vector3::new(-g.tan() * d.cos(), -g.tan() * d.sin(), 1.0).normalize(),
                }
            }
            Terrain::Iso8608 {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                class,
                gd_n0,
                waviness,
                wavelength_min,
                wavelength_max,
                waves,
                seed,
                flat_radius,
                flat_blend,
                flat_center,
            } => {
                if !(*cell > 0.0 && *size_x > 2.0 * cell && *size_y > 2.0 * cell) {
                    return Err(PlantError::Config(format!(
                        "terrain.iso8608: size {size_x} x {size_y} m must span at least two cells of {cell} m"
                    )));
                }
                let gd = match (class, gd_n0) {
                    (Some(c), None) => c.gd_n0(),
                    (None, Some(g)) => *g,
                    _ => {
                        return Err(PlantError::Config(
                            "terrain.class: give either the ISO 8608 class or gd_n0".into(),
                        ));
                    }
                };
                let lmin = wavelength_min.unwrap_or(4.0 * cell);
                let lmax = wavelength_max.unwrap_or(size_x.max(*size_y));
                let comps =
                    iso8608_components(gd, *waviness, [1.0 / lmax, 1.0 / lmin], *waves, *seed);
                Ground::Grid(cosine_grid(
                    [*size_x, *size_y],
                    [*center_x, *center_y],
                    *cell,
                    &comps,
                    (*flat_radius, *flat_blend, *flat_center),
                ))
            }
            Terrain::Fractal {
                size_x,
                size_y,
                center_x,
                center_y,
                cell,
                rms,
                correlation_length,
                hurst,
                waves,
                seed,
                flat_radius,
                flat_blend,
                flat_center,
            } => {
                if !(*cell > 0.0 && *size_x > 2.0 * cell && *size_y > 2.0 * cell) {
                    return Err(PlantError::Config(format!(
                        "terrain.fractal: size {size_x} x {size_y} m must span at least two cells of {cell} m"
                    )));
                }
                let comps = fractal_components(
                    *rms,
                    *correlation_length,
                    *hurst,
                    *waves,
                    *seed,
                    size_x.max(*size_y),
                    *cell,
                );
                Ground::Grid(cosine_grid(
                    [*size_x, *size_y],
                    [*center_x, *center_y],
                    *cell,
                    &comps,
                    (*flat_radius, *flat_blend, *flat_center),
                ))
            }
        })
    }
}

/// A grid of `size` \[m\] around `center` at `cell` whose heights are the sum of the cosines
/// `comps` (`(kx, ky [rad/m], phase [rad], amplitude [m])`), weighted by the start pad
/// `(radius, blend, center)` (see [`pad_weight`]): the fractal and ISO 8608 grounds.
fn cosine_grid(
    size: [f64; 2],
    center: [f64; 2],
    cell: f64,
    comps: &[(f64, f64, f64, f64)],
    (radius, blend, pad): (f64, f64, [f64; 2]),
) -> Grid {
    let nx = (size[0] / cell).round() as usize + 1;
    let ny = (size[1] / cell).round() as usize + 1;
    Grid::sample(nx, ny, size, center, |_, _, x, y| {
        let h = comps
            .iter()
            .map(|&(kx, ky, p, a)| a * (kx * x + ky * y + p).cos())
            .sum::<f64>();
        pad_weight(x, y, radius, blend, pad) * h
    })
}

/// The start pad's weight: 0 inside `radius` of `center`, smoothstep to 1 over `blend`.
fn pad_weight(x: f64, y: f64, radius: f64, blend: f64, center: [f64; 2]) -> f64 {
    if radius > 0.0 {
        let r = (x - center[0]).hypot(y - center[1]);
        let u = ((r - radius) / blend.max(1e-9)).clamp(0.0, 1.0);
        u * u * (3.0 - 2.0 * u)
    } else {
        1.0
    }
}

/// The fractal surface's cosines `(kx, ky [rad/m], phase [rad], amplitude [m])`: wavenumbers
/// log-spaced from 2 pi / `size` to the grid's Nyquist pi / `cell`, each in a seeded direction,
/// the amplitude of each from the 2-D von Karman spectrum over its share of ln k
/// (`a^2 ~ S(k) k^2`), all scaled so that `sum a^2 / 2 = rms^2`.
fn fractal_components(
    rms: f64,
    correlation_length: f64,
    hurst: f64,
    waves: usize,
    seed: u64,
    size: f64,
    cell: f64,
) -> Vec<(f64, f64, f64, f64)> {
    let mut rng = Rng(seed ^ 0x6672_6163_7461_6c00);
    let (k0, k1) = (std::f64::consts::TAU / size, std::f64::consts::PI / cell);
    let mut comps: Vec<(f64, f64, f64, f64)> = (0..waves)
        .map(|j| {
            // stratified in ln k: one wave per equal slice, jittered inside it
            let u = (j as f64 + rng.uniform()) / waves as f64;
            let k = k0 * (k1 / k0).powf(u);
            let dir = rng.uniform() * std::f64::consts::TAU;
            let phase = rng.uniform() * std::f64::consts::TAU;
            let s = (1.0 + (k * correlation_length).powi(2)).powf(-(hurst + 1.0));
            (k * dir.cos(), k * dir.sin(), phase, (s * k * k).sqrt())
        })
        .collect();
    let power: f64 = comps.iter().map(|c| c.3 * c.3 / 2.0).sum();
    let scale = if power > 0.0 { rms / power.sqrt() } else { 0.0 };
    for c in &mut comps {
        c.3 *= scale;
    }
    comps
}

/// The RMS height \[m\] of ISO 8608 profiles over the spatial frequencies `band`
/// \[cycles/m\]: `sqrt(int Gd(n0) (n / n0)^-w dn)`.
pub fn iso8608_rms(gd_n0: f64, w: f64, [n1, n2]: [f64; 2]) -> f64 {
    (gd_n0 * ISO8608_N0.powf(w) * power_integral(w, n1, n2)).sqrt()
}

/// `int_a^b n^-w dn`.
fn power_integral(w: f64, a: f64, b: f64) -> f64 {
    if (w - 1.0).abs() < 1e-12 {
        (b / a).ln()
    } else {
        (b.powf(1.0 - w) - a.powf(1.0 - w)) / (1.0 - w)
    }
}

/// The ISO 8608 surface's cosines `(kx, ky [rad/m], phase [rad], amplitude [m])` for
/// `Gd(n) = gd_n0 (n / n0)^-w` over the spatial frequencies `band` \[cycles/m\].
///
/// A cosine of spatial frequency `m` in a uniformly random direction `theta` shows a straight
/// profile the frequency `m |cos theta|`, so an isotropic surface whose radial power density
/// is `P(m)` has profiles of PSD `G(n) = (2 / pi) int_n^inf P(m) / sqrt(m^2 - n^2) dm`. For
/// `P(m) = c m^-w` that is `G(n) = (2 / pi) c I(w) n^-w`, with `I(w) = int_0^(pi/2)
/// cos^(w-1)(t) dt` (1 for w = 2), so `c = pi gd_n0 n0^w / (2 I(w))` gives the profiles the
/// class's PSD inside the band, short of it near the band's top, where the cosines above the
/// band that a profile would see obliquely are missing (by `1 - sqrt(1 - (n / n_top)^2)`: 3 %
/// at a quarter of the top frequency, 13 % at half of it). Each
/// cosine takes one equal slice of `ln n` (jittered inside it) and the slice's integral of
/// `P` as its power `a^2 / 2`.
pub fn iso8608_components(
    gd_n0: f64,
    w: f64,
    band: [f64; 2],
    waves: usize,
    seed: u64,
) -> Vec<(f64, f64, f64, f64)> {
    let mut rng = Rng(seed ^ 0x6973_6f38_3630_3800);
    // I(w) by Simpson's rule: the integrand is smooth for w >= 1
    let steps = 256;
    let h = std::f64::consts::FRAC_PI_2 / steps as f64;
    let i_w = (0..=steps)
        .map(|j| {
            let c = if j == 0 || j == steps {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            c * (j as f64 * h).cos().powf(w - 1.0)
        })
        .sum::<f64>()
        * h
        / 3.0;
    let c = std::f64::consts::PI * gd_n0 * ISO8608_N0.powf(w) / (2.0 * i_w);
    let [n1, n2] = band;
    let ratio = n2 / n1;
    (0..waves)
        .map(|j| {
            let (a, b) = (
                n1 * ratio.powf(j as f64 / waves as f64),
                n1 * ratio.powf((j + 1) as f64 / waves as f64),
            );
            let m = a * (b / a).powf(rng.uniform());
            let dir = rng.uniform() * std::f64::consts::TAU;
            let phase = rng.uniform() * std::f64::consts::TAU;
            let k = std::f64::consts::TAU * m;
            let amp = (2.0 * c * power_integral(w, a, b)).sqrt();
            (k * dir.cos(), k * dir.sin(), phase, amp)
        })
        .collect()
}

/// The pixel sizes \[m\] a GeoTIFF may have once in metres: finer than a millimetre the
/// heightfield's cells are below ODE's contact scale, coarser than 10 km a robot stands on one
/// plane.
pub const GEOTIFF_PIXEL_M: [f64; 2] = [1e-3, 1e4];

/// A GeoTIFF's window as a grid in the world frame (see [`Terrain::Geotiff`]).
fn geotiff_grid(
    path: &std::path::Path,
    max_pixels: u64,
    (x_range, y_range): (Option<[f64; 2]>, Option<[f64; 2]>),
    (pixel_size, origin): (Option<[f64; 2]>, Option<[f64; 2]>),
    vertical_scale: f64,
    start: Option<[f64; 2]>,
    nodata: Nodata,
) -> Result<Ground, PlantError> {
    let err = |m: String| PlantError::Config(format!("terrain.path: {}: {m}", path.display()));
    let r = crate::geotiff::read(path, max_pixels, pixel_size, origin)?;
    // columns and rows whose sample centres lie in the window
    let pick = |n: usize, at: &dyn Fn(usize) -> f64, range: Option<[f64; 2]>| -> Vec<usize> {
        (0..n)
            .filter(|&i| range.is_none_or(|[a, b]| at(i) >= a && at(i) <= b))
            .collect()
    };
    let cols = pick(r.width, &|c| r.x0 + c as f64 * r.dx, x_range);
    let rows = pick(r.height, &|j| r.y0 - j as f64 * r.dy, y_range);
    if cols.len() < 2 || rows.len() < 2 {
        return Err(err(format!(
            "the window holds {} x {} samples (the file spans x {:.3} to {:.3}, y {:.3} to {:.3} m): at least 2 x 2 are needed",
            cols.len(),
            rows.len(),
            r.x0,
            r.x0 + (r.width - 1) as f64 * r.dx,
            r.y0 - (r.height - 1) as f64 * r.dy,
            r.y0
        )));
    }
    let (nx, ny) = (cols.len(), rows.len());
    // south to north: our rows increase in y
    let mut h: Vec<f64> = Vec::with_capacity(nx * ny);
    for &row in rows.iter().rev() {
        for &c in &cols {
            h.push(r.samples[row * r.width + c]);
        }
    }
    let missing = h.iter().filter(|v| v.is_nan()).count();
    if missing > 0 {
        match nodata {
            Nodata::Refuse => {
                return Err(err(format!(
                    "{missing} of the window's {} samples are nodata; set terrain.nodata = \"fill\" to fill them from their neighbours, or choose a window without them",
                    nx * ny
                )));
            }
            Nodata::Fill => {
                if !crate::geotiff::fill_nodata(&mut h, nx, ny) {
                    return Err(err("every sample in the window is nodata".into()));
                }
            }
        }
    }
    let map_x0 = r.x0 + cols[0] as f64 * r.dx;
    let map_y0 = r.y0 - rows[rows.len() - 1] as f64 * r.dy;
    let [sx, sy] = start.unwrap_or([
        map_x0 + (nx - 1) as f64 * r.dx / 2.0,
        map_y0 + (ny - 1) as f64 * r.dy / 2.0,
    ]);
    // map units to metres (the file's CRS)
    let [mx, my] = r.crs.metres_per_unit;
    let (dxm, dym) = (r.dx * mx, r.dy * my);
    let ok = GEOTIFF_PIXEL_M[0]..=GEOTIFF_PIXEL_M[1];
    // NaN is in no range
    if !(ok.contains(&dxm) && ok.contains(&dym)) {
        return Err(err(format!(
            "pixels of {dxm:.3e} x {dym:.3e} m ({}) must be in [{}, {}] m: check the file's ModelPixelScale and CRS, or give terrain.pixel_size in its units",
            r.crs.name, GEOTIFF_PIXEL_M[0], GEOTIFF_PIXEL_M[1]
        )));
    }
    let mut grid = Grid {
        nx,
        ny,
        x0: (map_x0 - sx) * mx,
        y0: (map_y0 - sy) * my,
        dx: r.dx * mx,
        dy: r.dy * my,
        h,
    };
    let h0 = grid.height(0.0, 0.0);
    let scale = vertical_scale * r.crs.vertical;
    for v in &mut grid.h {
        *v = scale * (*v - h0);
    }
    Ok(Ground::Grid(grid))
}

impl Ground {
    /// Ground height \[m\] at `(x, y)` (top of the highest surface there).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        match self {
            Ground::Plane { n } => -(n.x * x + n.y * y) / n.z,
            Ground::Planks(planks) => planks
                .iter()
                .filter_map(|p| {
                    let r = p.rotation();
                    // top plane through (p.x, p.y, p.z) with normal R z
                    let n = r * Vector3::z();
                    // local coordinates along the plank's x and y axes: R^T (u, 0)
                    let u = Vector3::new(x - p.x, y - p.y, 0.0);
                    let local = r.inverse() * u;
                    (local.x.abs() <= p.length / 2.0 && local.y.abs() <= p.width / 2.0)
                        .then(|| p.z - (n.x * u.x + n.y * u.y) / n.z)
                })
                .fold(0.0, f64::max),
            Ground::Grid(g) => g.height(x, y),
        }
    }
}

/// Gray levels in [0, 1], row-major, row 0 at the top of the image.
fn read_gray_png(
    path: &std::path::Path,
    max_pixels: u64,
) -> Result<(usize, usize, Vec<f64>), PlantError> {
    let err = |m: String| PlantError::Config(format!("{}: {m}", path.display()));
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    // 16-bit images keep their 16 bits (a real elevation map would arrive as stairs of 1/256
    // of the range otherwise); fewer bits are expanded to 8
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().map_err(|e| err(e.to_string()))?;
    let (iw, ih) = (reader.info().width as u64, reader.info().height as u64);
    if iw.saturating_mul(ih) > max_pixels {
        return Err(PlantError::Config(format!(
            "terrain.path: {} is {iw} x {ih} pixels, more than limits.terrain_cells = {max_pixels}; raise it in [limits] if you mean it",
            path.display()
        )));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| err("image too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| err(e.to_string()))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let ch = match info.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err(err("indexed PNG not expanded".into())),
    };
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let (bytes, full) = if wide { (2, 65535.0) } else { (1, 255.0) };
    let sample = |i: usize| -> f64 {
        if wide {
            f64::from(u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]]))
        } else {
            f64::from(buf[i])
        }
    };
    if buf.len() < w * h * ch * bytes {
        return Err(err("image data shorter than its size".into()));
    }
    // gray, or the mean of R, G, B (alpha ignored)
    let used = ch.min(3);
    let px = (0..w * h)
        .map(|k| (0..used).map(|c| sample(k * ch + c)).sum::<f64>() / (used as f64 * full))
        .collect();
    Ok((w, h, px))
}

#[cfg(test)]
mod tests {
    use super::{Grid, Ground, HeightBound, ISO8608_N0, IsoClass, Terrain};

    fn iso(class: IsoClass, size: f64, cell: f64, seed: u64) -> Grid {
        let t = Terrain::Iso8608 {
            size_x: size,
            size_y: size,
            center_x: 0.0,
            center_y: 0.0,
            cell,
            class: Some(class),
            gd_n0: None,
            waviness: 2.0,
            wavelength_min: None,
            wavelength_max: None,
            waves: 300,
            seed,
            flat_radius: 0.0,
            flat_blend: 1.0,
            flat_center: [0.0, 0.0],
        };
        t.check(&Default::default()).unwrap();
        match t.ground(None).unwrap() {
            Ground::Grid(g) => g,
            _ => unreachable!(),
        }
    }

    /// The one-sided PSD \[m^3\] of straight profiles (each `dx` apart), averaged over the
    /// profiles: Hann-windowed periodograms at the frequencies `m / (N dx)` \[cycles/m\].
    fn profile_psd(profiles: &[Vec<f64>], dx: f64) -> Vec<(f64, f64)> {
        let n = profiles[0].len();
        let win: Vec<f64> = (0..n)
            .map(|k| 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1) as f64).cos())
            .collect();
        let u = win.iter().map(|w| w * w).sum::<f64>() / n as f64;
        (1..n / 2)
            .map(|m| {
                let g = profiles
                    .iter()
                    .map(|p| {
                        let mean = p.iter().sum::<f64>() / n as f64;
                        let (mut re, mut im) = (0.0, 0.0);
                        for (k, (h, w)) in p.iter().zip(&win).enumerate() {
                            let a = std::f64::consts::TAU * (m * k) as f64 / n as f64;
                            re += (h - mean) * w * a.cos();
                            im -= (h - mean) * w * a.sin();
                        }
                        2.0 * (re * re + im * im) * dx / (n as f64 * u)
                    })
                    .sum::<f64>()
                    / profiles.len() as f64;
                (m as f64 / (n as f64 * dx), g)
            })
            .collect()
    }

    /// A slope rises at its grade toward its direction: 5 deg toward +x is the plane tilted
    /// by pitch -5 deg (REP-103: positive pitch lowers the +x end), toward +y roll 5 deg; across
    /// its direction it is level.
    #[test]
    fn a_slope_rises_toward_its_direction() {
        let slope = |g: f64, d: f64| {
            Terrain::Slope {
                grade_deg: g,
                direction_deg: d,
            }
            .ground(None)
            .unwrap()
        };
        let tilted = |r: f64, p: f64| {
            Terrain::Tilted {
                roll_deg: r,
                pitch_deg: p,
            }
            .ground(None)
            .unwrap()
        };
        let t5 = 5f64.to_radians().tan();
        for (x, y) in [(1.0, 0.0), (0.0, 1.0), (-2.0, 3.0)] {
            let up_x = slope(5.0, 0.0).height(x, y);
            assert!((up_x - t5 * x).abs() < 1e-12, "{up_x}");
            assert!((up_x - tilted(0.0, -5.0).height(x, y)).abs() < 1e-12);
            let up_y = slope(5.0, 90.0).height(x, y);
            assert!((up_y - t5 * y).abs() < 1e-12, "{up_y}");
            assert!((up_y - tilted(5.0, 0.0).height(x, y)).abs() < 1e-12);
        }
        let diagonal = slope(10.0, 45.0);
        assert!(diagonal.height(1.0, -1.0).abs() < 1e-12, "level across");
    }

    /// ISO 8608 ground has its class's PSD: estimated back from the generated heights (every
    /// 8th row along x and column along y of six 16 x 16 m class-D grids, seeds 1-6, cell
    /// 0.04 m: the band reaches 6.25 cycles/m), each octave band from 0.25 to 2 cycles/m
    /// (wavelengths 0.5-4 m) holds `Gd(n0) (n / n0)^-2` within 15 % along both axes (measured:
    /// 0.92-1.05); the classes are four times apart in power (twice in RMS).
    #[test]
    fn iso8608_ground_has_its_class_psd() {
        const SEEDS: u64 = 6;
        let gd = IsoClass::D.gd_n0();
        assert!((gd - 1024e-6).abs() < 1e-12);
        let (mut rows, mut cols) = (Vec::new(), Vec::new());
        let mut dx = 0.0;
        for seed in 1..=SEEDS {
            let g = iso(IsoClass::D, 16.0, 0.04, seed);
            dx = g.dx;
            rows.extend(
                (0..g.ny)
                    .step_by(8)
                    .map(|j| g.h[j * g.nx..(j + 1) * g.nx].to_vec()),
            );
            cols.extend(
                (0..g.nx)
                    .step_by(8)
                    .map(|i| (0..g.ny).map(|j| g.h[j * g.nx + i]).collect::<Vec<_>>()),
            );
        }
        for (axis, profiles) in [("x", rows), ("y", cols)] {
            let psd = profile_psd(&profiles, dx);
            let mut lo = 0.25;
            while lo < 2.0 {
                let band: Vec<f64> = psd
                    .iter()
                    .filter(|(n, _)| *n >= lo && *n < 2.0 * lo)
                    .map(|(n, est)| est / (gd * (n / ISO8608_N0).powi(-2)))
                    .collect();
                let ratio = band.iter().sum::<f64>() / band.len() as f64;
                assert!(
                    (ratio - 1.0).abs() < 0.15,
                    "along {axis}: the PSD over {lo}-{} cycles/m is {ratio:.3} of the class's",
                    2.0 * lo
                );
                lo *= 2.0;
            }
        }
        let rms = |g: &Grid| rms_of(g.h.iter().copied());
        let (c, d) = (
            rms(&iso(IsoClass::C, 16.0, 0.05, 1)),
            rms(&iso(IsoClass::D, 16.0, 0.05, 1)),
        );
        assert!((d / c - 2.0).abs() < 1e-9, "rms D {d} / C {c}");
    }

    fn fractal(rms: f64, hurst: f64, seed: u64) -> Grid {
        let t = Terrain::Fractal {
            size_x: 16.0,
            size_y: 16.0,
            center_x: 0.0,
            center_y: 0.0,
            cell: 0.05,
            rms,
            correlation_length: 1.0,
            hurst,
            waves: 300,
            seed,
            flat_radius: 0.0,
            flat_blend: 1.0,
            flat_center: [0.0, 0.0],
        };
        t.check(&Default::default()).unwrap();
        match t.ground(None).unwrap() {
            Ground::Grid(g) => g,
            _ => unreachable!(),
        }
    }

    fn rms_of(v: impl Iterator<Item = f64> + Clone) -> f64 {
        let n = v.clone().count() as f64;
        let mean = v.clone().sum::<f64>() / n;
        (v.map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt()
    }

    /// The fractal surface has the RMS height asked for (sampled over 16 x 16 correlation
    /// lengths: within 15 %), is the same for the same seed and another for another, and a
    /// lower Hurst exponent is rougher at short wavelengths (steeper slopes at the same RMS).
    #[test]
    fn fractal_terrain_has_its_rms_and_its_roughness() {
        let a = fractal(0.02, 0.8, 1);
        let rms = rms_of(a.h.iter().copied());
        assert!((rms / 0.02 - 1.0).abs() < 0.15, "rms {rms}");
        assert_eq!(a, fractal(0.02, 0.8, 1));
        assert_ne!(a.h, fractal(0.02, 0.8, 2).h);
        let slope_rms = |g: &Grid| {
            rms_of((0..g.ny).flat_map(|j| {
                (0..g.nx - 1).map(move |i| (g.h[j * g.nx + i + 1] - g.h[j * g.nx + i]) / g.dx)
            }))
        };
        let (smooth, rough) = (slope_rms(&a), slope_rms(&fractal(0.02, 0.2, 1)));
        assert!(
            rough > 1.5 * smooth,
            "slope rms {rough} (H 0.2) vs {smooth} (H 0.8)"
        );
    }

    fn grid(f: impl Fn(f64, f64) -> f64) -> Grid {
        Grid::sample(21, 11, [2.0, 1.0], [0.0, 0.0], |_, _, x, y| f(x, y))
    }

    /// On a plane the smooth contact's surface is the plane: height and slope exact (the
    /// central differences of a linear function are its gradient, at the border too).
    #[test]
    fn height_and_slope_of_a_plane_are_exact() {
        let g = grid(|x, y| 0.3 * x - 0.2 * y + 0.05);
        for &(x, y) in &[(0.0, 0.0), (0.537, -0.21), (-0.99, 0.49), (0.95, 0.33)] {
            let (h, s) = g.height_and_slope(x, y);
            assert!(
                (h - (0.3 * x - 0.2 * y + 0.05)).abs() < 1e-12,
                "{x} {y}: {h}"
            );
            assert!(
                (s[0] - 0.3).abs() < 1e-12 && (s[1] + 0.2).abs() < 1e-12,
                "{s:?}"
            );
            assert_eq!(h, g.height(x, y), "the same height as the bilinear surface");
        }
        // outside the grid the clamped height is flat along the clamped axis
        let (_, s) = g.height_and_slope(5.0, 0.1);
        assert_eq!(s[0], 0.0);
        assert!((s[1] + 0.2).abs() < 1e-12);
    }

    /// The collision skip's bound is an upper bound of the surface over every rectangle inside
    /// the grid, tight to the block, and refuses to answer outside it.
    #[test]
    fn height_bound_is_never_below_the_surface() {
        let g = fractal(0.04, 0.8, 3);
        let b = HeightBound::new(&g);
        let (sx, sy) = (g.dx * (g.nx - 1) as f64, g.dy * (g.ny - 1) as f64);
        let mut rng = crate::rng::Rng(7);
        let mut tight = 0;
        for _ in 0..4000 {
            let w = 0.02 + 2.5 * rng.uniform();
            let h = 0.02 + 2.5 * rng.uniform();
            let x0 = g.x0 + (sx - w) * rng.uniform();
            let y0 = g.y0 + (sy - h) * rng.uniform();
            let top = b.max_over(x0, x0 + w, y0, y0 + h).expect("inside the grid");
            // the surface's highest point in the rectangle: its corners and every sample inside
            let mut m = [(x0, y0), (x0 + w, y0), (x0, y0 + h), (x0 + w, y0 + h)]
                .iter()
                .map(|&(x, y)| g.height(x, y))
                .fold(f64::NEG_INFINITY, f64::max);
            let i0 = ((x0 - g.x0) / g.dx).ceil() as usize;
            let i1 = ((x0 + w - g.x0) / g.dx).floor() as usize;
            let j0 = ((y0 - g.y0) / g.dy).ceil() as usize;
            let j1 = ((y0 + h - g.y0) / g.dy).floor() as usize;
            for j in j0..=j1.min(g.ny - 1) {
                for i in i0..=i1.min(g.nx - 1) {
                    m = m.max(g.h[j * g.nx + i]);
                }
            }
            assert!(
                top >= m,
                "bound {top} below the surface's {m} over {x0} {y0} {w} {h}"
            );
            if top - m < 0.02 {
                tight += 1;
            }
        }
        assert!(
            tight > 1000,
            "the bound is loose: {tight} of 4000 within 2 cm"
        );
        // outside (or NaN) it does not answer: ODE is asked
        assert_eq!(b.max_over(g.x0 - 0.1, g.x0 + 0.5, g.y0, g.y0 + 0.5), None);
        assert_eq!(b.max_over(f64::NAN, g.x0 + 0.5, g.y0, g.y0 + 0.5), None);
    }

    /// The bilinear surface's own gradient jumps at a cell edge; the smooth slope does not (its
    /// values just left and right of the edge differ by O(eps)), and its height is continuous.
    #[test]
    fn slope_is_continuous_across_cell_edges() {
        let g = grid(|x, y| (3.0 * x).sin() * (2.0 * y).cos() * 0.1);
        let eps = 1e-9;
        let mut jumps = 0;
        for k in 1..20 {
            let x = -1.0 + k as f64 * 0.1;
            let (ha, sa) = g.height_and_slope(x - eps, 0.123);
            let (hb, sb) = g.height_and_slope(x + eps, 0.123);
            assert!((ha - hb).abs() < 1e-9);
            assert!(
                (sa[0] - sb[0]).abs() < 1e-6 && (sa[1] - sb[1]).abs() < 1e-6,
                "x {x}: {sa:?} {sb:?}"
            );
            // while the bilinear height's one-sided slopes differ there (except where the
            // surface has no curvature along x)
            let d = 1e-6;
            let left = (g.height(x - d, 0.123) - g.height(x - 2.0 * d, 0.123)) / d;
            let right = (g.height(x + 2.0 * d, 0.123) - g.height(x + d, 0.123)) / d;
            jumps += usize::from((left - right).abs() > 1e-3);
        }
        assert!(
            jumps >= 15,
            "the bilinear slope jumped at {jumps} of 19 edges"
        );
    }
}
