//! GeoTIFF elevation rasters (`terrain.kind = "geotiff"`): one band of 8/16/32-bit integer or
//! 32/64-bit float samples, georeferenced by the GeoTIFF tags ModelPixelScale (33550) and
//! ModelTiepoint (33922), nodata from GDAL's GDAL_NODATA tag (42113), the raster type
//! (pixel-is-area, the default, or pixel-is-point) from the GeoKeyDirectory (34735).
//!
//! Frames: the file's map coordinates (x east, y north, in the CRS's units: metres or feet of a
//! projected CRS, degrees of longitude and latitude of a geographic one; see [`Crs`]) and its raster
//! (column right, row down, row 0 the northern edge). Sample (column c, row r) lies at
//! `x = X0 + (c - I + o) sx`, `y = Y0 - (r - J + o) sy` with the tiepoint (I, J) -> (X0, Y0),
//! the pixel scale (sx, sy) and o = 0.5 for pixel-is-area (the tiepoint is a pixel's corner,
//! the sample its centre), 0 for pixel-is-point.

use crate::PlantError;
use std::path::Path;
use tiff::decoder::{Decoder, DecodingResult, Limits as TiffLimits};
use tiff::tags::Tag;

/// The GeoTIFF tags levelsim reads.
pub const MODEL_PIXEL_SCALE: u16 = 33550;
/// ModelTiepointTag.
pub const MODEL_TIEPOINT: u16 = 33922;
/// GeoKeyDirectoryTag.
pub const GEO_KEY_DIRECTORY: u16 = 34735;
/// GDAL's nodata tag (ASCII).
pub const GDAL_NODATA: u16 = 42113;
/// GeoDoubleParamsTag (the GeoKeys' double values).
pub const GEO_DOUBLE_PARAMS: u16 = 34736;

/// Map coordinates of the raster's first sample must lie within this of the map's origin (in the
/// file's units: 1e8 m is 15 times the Earth's radius).
pub const MAX_MAP_COORDINATE: f64 = 1e8;

/// WGS 84's semi-major axis \[m\] and flattening: the ellipsoid a geographic raster's degrees
/// are converted on.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS 84's flattening \[1\].
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// The coordinate reference system a file's GeoKeyDirectory names, and how its units become
/// metres. A projected CRS's linear unit (ProjLinearUnitsGeoKey: metre, foot, US survey foot,
/// kilometre, or ProjLinearUnitSizeGeoKey) scales x and y; a geographic CRS in degrees is
/// converted at the raster's central latitude `phi` on WGS 84 (one degree north is
/// `pi / 180 M(phi)`, one degree east `pi / 180 N(phi) cos(phi)`, M and N the meridional and
/// prime-vertical radii: a local equirectangular frame, whose scale drifts by `tan(phi)` times
/// the window's extent in radians, 1.6e-4 over a kilometre at 45 deg); VerticalUnitsGeoKey scales
/// the heights. A file without a GeoKeyDirectory, or whose keys name no model type, is taken
/// to be in metres (and said so in [`Crs::name`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Crs {
    /// What the keys say, for reports: `EPSG:4326, geographic (degree), converted at latitude
    /// 47.3712 deg: 1 deg = 75,378 m east, 111,227 m north`.
    pub name: String,
    /// Metres per map unit along x (east) and y (north).
    pub metres_per_unit: [f64; 2],
    /// Metres per height unit.
    pub vertical: f64,
}

/// A linear unit's size \[m\] from its EPSG code, with its name.
fn linear_unit(code: u64) -> Option<(f64, &'static str)> {
    Some(match code {
        9001 => (1.0, "metre"),
        9002 => (0.3048, "foot"),
        9003 => (1200.0 / 3937.0, "US survey foot"),
        9036 => (1000.0, "kilometre"),
        _ => return None,
    })
}

/// The GeoKeys of a directory as (key, value) pairs: inline values, and doubles read from
/// `doubles` (GeoDoubleParamsTag) by their index.
fn geo_keys(keys: &[u64], doubles: &[f64]) -> Vec<(u64, f64)> {
    keys.get(4..)
        .unwrap_or(&[])
        .chunks_exact(4)
        .filter_map(|k| match k[1] {
            0 => Some((k[0], k[3] as f64)),
            l if l == u64::from(GEO_DOUBLE_PARAMS) => {
                doubles.get(k[3] as usize).map(|&v| (k[0], v))
            }
            _ => None,
        })
        .collect()
}

/// The CRS of a raster whose keys are `keys` and whose samples span the map rows `lat` (the
/// northern and southern rows' y, in the file's units: latitudes for a geographic CRS).
fn crs_of(keys: &[(u64, f64)], lat: [f64; 2]) -> Result<Crs, String> {
    let key = |id: u64| keys.iter().find(|k| k.0 == id).map(|k| k.1);
    let epsg = |id: u64| {
        key(id)
            .filter(|&c| c > 0.0 && c < 32767.0)
            .map(|c| format!("EPSG:{c:.0}, "))
            .unwrap_or_default()
    };
    // heights: VerticalUnitsGeoKey (metres when absent), named in the CRS unless metres
    let (vertical, vname) = match key(4099).map(|c| (c, linear_unit(c as u64))) {
        None => (1.0, String::new()),
        Some((_, Some((m, _)))) if m == 1.0 => (m, String::new()),
        Some((_, Some((m, name)))) => (m, format!(", heights in {name}")),
        Some((c, None)) => {
            return Err(format!(
                "VerticalUnitsGeoKey {c:.0} is not a unit levelsim knows (metre 9001, foot 9002, US survey foot 9003, kilometre 9036); convert the heights to metres, or give terrain.vertical_scale and strip the key"
            ));
        }
    };
    let model = key(1024)
        .or_else(|| key(3072).map(|_| 1.0))
        .or_else(|| key(2048).map(|_| 2.0));
    match model.map(|m| m as u64) {
        None => Ok(Crs {
            name: format!("no CRS in the file's GeoKeys: map units taken as metres{vname}"),
            metres_per_unit: [1.0, 1.0],
            vertical,
        }),
        Some(1) => {
            let (m, unit) = match (key(3076), key(3077)) {
                (_, Some(size)) if size > 0.0 && size.is_finite() => {
                    (size, "user unit".to_string())
                }
                (None, _) => (1.0, "metre".to_string()),
                (Some(c), _) => match linear_unit(c as u64) {
                    Some((m, n)) => (m, n.to_string()),
                    None => {
                        return Err(format!(
                            "{}a projected CRS in linear unit {c:.0} (ProjLinearUnitsGeoKey), which levelsim does not know (metre 9001, foot 9002, US survey foot 9003, kilometre 9036); reproject it to metres (gdalwarp -t_srs EPSG:<a metric CRS>)",
                            epsg(3072)
                        ));
                    }
                },
            };
            Ok(Crs {
                name: format!("{}projected ({unit}){vname}", epsg(3072)),
                metres_per_unit: [m, m],
                vertical,
            })
        }
        Some(2) => {
            if let Some(u) = key(2054).filter(|&u| u as u64 != 9102) {
                return Err(format!(
                    "{}a geographic CRS in angular unit {u:.0} (GeogAngularUnitsGeoKey), not degrees (9102); reproject it (gdalwarp -t_srs EPSG:4326, or to a metric CRS)",
                    epsg(2048)
                ));
            }
            let phi = (lat[0] + lat[1]) / 2.0;
            if !(lat[0].abs() <= 90.0 && lat[1].abs() <= 90.0 && phi.abs() <= 85.0) {
                return Err(format!(
                    "{}a geographic CRS, but its rows span y {:.6} to {:.6}, which are no latitudes within 85 deg of the equator; check the tie point, or reproject the file to a metric CRS",
                    epsg(2048),
                    lat[1],
                    lat[0]
                ));
            }
            let e2 = WGS84_F * (2.0 - WGS84_F);
            let sin = phi.to_radians().sin();
            let w = 1.0 - e2 * sin * sin;
            let (m_r, n_r) = (WGS84_A * (1.0 - e2) / w.powf(1.5), WGS84_A / w.sqrt());
            let per_deg = std::f64::consts::PI / 180.0;
            let (east, north) = (per_deg * n_r * phi.to_radians().cos(), per_deg * m_r);
            Ok(Crs {
                name: format!(
                    "{}geographic (degree), converted at latitude {phi:.4} deg on WGS 84: 1 deg = {east:.0} m east, {north:.0} m north{vname}",
                    epsg(2048)
                ),
                metres_per_unit: [east, north],
                vertical,
            })
        }
        Some(m) => Err(format!(
            "GTModelTypeGeoKey {m} (3 is geocentric) names no map levelsim can lay ground on; reproject it to a projected CRS in metres"
        )),
    }
}

/// One band of heights with its georeferencing.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Samples row-major from the northern row, as read (nodata as NaN).
    pub samples: Vec<f64>,
    /// Map x of column 0's samples \[m\].
    pub x0: f64,
    /// Map y of row 0's samples \[m\] (the northern edge).
    pub y0: f64,
    /// Column spacing \[m\].
    pub dx: f64,
    /// Row spacing \[m\] (positive; y decreases down the rows).
    pub dy: f64,
    /// Samples that were nodata (or not finite).
    pub nodata_count: usize,
    /// The file's CRS and its units in metres.
    pub crs: Crs,
}

/// Read `path` (at most `max_pixels` samples, checked from the header before decoding). The
/// pixel size and the origin (map coordinates of the tiepoint's pixel corner, or of sample
/// (0, 0) for pixel-is-point) given here override the file's tags.
pub fn read(
    path: &Path,
    max_pixels: u64,
    pixel_size: Option<[f64; 2]>,
    origin: Option<[f64; 2]>,
) -> Result<Raster, PlantError> {
    let err = |m: String| PlantError::Config(format!("terrain.path: {}: {m}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| err(e.to_string()))?;
    if !meta.is_file() {
        return Err(err("not a regular file".into()));
    }
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let mut dec = Decoder::new(std::io::BufReader::new(f))
        .map_err(|e| err(format!("not a TIFF file ({e})")))?;
    let (w, h) = dec.dimensions().map_err(|e| err(e.to_string()))?;
    if u64::from(w) * u64::from(h) > max_pixels {
        return Err(PlantError::Config(format!(
            "terrain.path: {} is {w} x {h} pixels, more than limits.terrain_cells = {max_pixels}; crop it (x_range and y_range read only a window of what is decoded) or raise it in [limits] if you mean it",
            path.display()
        )));
    }
    let (w, h) = (w as usize, h as usize);
    if w < 2 || h < 2 {
        return Err(err(format!("{w} x {h} pixels: at least 2 x 2 are needed")));
    }
    let mut limits = TiffLimits::default();
    limits.decoding_buffer_size = (w * h * 8).max(1 << 20);
    limits.intermediate_buffer_size = (w * h * 8).max(1 << 20);
    dec = dec.with_limits(limits);
    let f64s = |dec: &mut Decoder<_>, tag: u16| -> Result<Option<Vec<f64>>, PlantError> {
        match dec.find_tag(Tag::Unknown(tag)) {
            Ok(Some(v)) => v
                .into_f64_vec()
                .map(Some)
                .map_err(|e| err(format!("tag {tag}: {e}"))),
            Ok(None) => Ok(None),
            Err(e) => Err(err(format!("tag {tag}: {e}"))),
        }
    };
    let scale = f64s(&mut dec, MODEL_PIXEL_SCALE)?;
    let tie = f64s(&mut dec, MODEL_TIEPOINT)?;
    let keys = match dec.find_tag(Tag::Unknown(GEO_KEY_DIRECTORY)) {
        Ok(Some(v)) => v.into_u64_vec().unwrap_or_default(),
        _ => Vec::new(),
    };
    let doubles = f64s(&mut dec, GEO_DOUBLE_PARAMS)?.unwrap_or_default();
    let geo = geo_keys(&keys, &doubles);
    // GTRasterTypeGeoKey (1025): 1 = pixel is area (default), 2 = pixel is point
    let point = keys
        .get(4..)
        .unwrap_or(&[])
        .chunks_exact(4)
        .any(|k| k[0] == 1025 && k[1] == 0 && k[3] == 2);
    let nodata: Option<f64> = match dec.find_tag(Tag::Unknown(GDAL_NODATA)) {
        Ok(Some(v)) => {
            let s = v
                .into_string()
                .map_err(|e| err(format!("GDAL_NODATA: {e}")))?;
            let s = s.trim().trim_end_matches('\0');
            Some(
                s.parse::<f64>()
                    .map_err(|_| err(format!("GDAL_NODATA `{s}` is not a number")))?,
            )
        }
        _ => None,
    };
    let (sx, sy) = match (pixel_size, &scale) {
        (Some(p), _) => (p[0], p[1]),
        (None, Some(s)) if s.len() >= 2 => (s[0], s[1]),
        _ => {
            return Err(err(
                "no ModelPixelScale tag: give terrain.pixel_size = [dx, dy] in metres".into(),
            ));
        }
    };
    if !(sx > 0.0 && sy > 0.0 && sx.is_finite() && sy.is_finite()) {
        return Err(err(format!(
            "pixel size {sx} x {sy} must be positive and finite"
        )));
    }
    let o = if point { 0.0 } else { 0.5 };
    let (x0, y0) = match (origin, &tie) {
        (Some(p), _) => (p[0] + o * sx, p[1] - o * sy),
        (None, Some(t)) if t.len() >= 6 => (t[3] + (o - t[0]) * sx, t[4] - (o - t[1]) * sy),
        _ => (o * sx, -o * sy),
    };
    // NaN fails this too
    if !(x0.abs() <= MAX_MAP_COORDINATE && y0.abs() <= MAX_MAP_COORDINATE) {
        return Err(err(format!(
            "the raster's first sample lies at map ({x0}, {y0}) (from ModelTiepoint, or terrain.origin): both must be finite and within +-{MAX_MAP_COORDINATE:e} of the map's origin"
        )));
    }
    // one band: a second one, interleaved or in planes of its own, would be read as heights or
    // left out without a word
    if let Ok(Some(v)) = dec.find_tag(Tag::SamplesPerPixel) {
        let n = v.into_u64().unwrap_or(1);
        if n != 1 {
            let planar = matches!(
                dec.find_tag(Tag::PlanarConfiguration)
                    .ok()
                    .flatten()
                    .and_then(|v| v.into_u64().ok()),
                Some(2)
            );
            return Err(err(format!(
                "{n} bands ({}): one band of heights is supported; extract the elevation band (gdal_translate -b 1)",
                if planar {
                    "stored in planes of their own"
                } else {
                    "interleaved"
                }
            )));
        }
    }
    let crs = crs_of(&geo, [y0, y0 - (h - 1) as f64 * sy]).map_err(err)?;
    let data = dec
        .read_image()
        .map_err(|e| err(format!("cannot decode the samples ({e})")))?;
    let samples: Vec<f64> = match data {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
        _ => return Err(err("unsupported sample format".into())),
    };
    if samples.len() != w * h {
        return Err(err(format!(
            "{} samples for {w} x {h} pixels: one band is supported",
            samples.len()
        )));
    }
    let mut nodata_count = 0;
    let samples = samples
        .into_iter()
        .map(|v| {
            let bad = !v.is_finite() || nodata.is_some_and(|n| v == n);
            nodata_count += usize::from(bad);
            if bad { f64::NAN } else { v }
        })
        .collect();
    Ok(Raster {
        width: w,
        height: h,
        samples,
        x0,
        y0,
        dx: sx,
        dy: sy,
        nodata_count,
        crs,
    })
}

/// Fill nodata (NaN) samples of a `w` x `h` grid from their valid 4-neighbours, ring by ring
/// (each ring: every missing sample next to a valid or already filled one gets the mean of those
/// neighbours, all from the rings before it). Linear in the grid's size: each ring is found
/// from the one before (a breadth-first search from the valid samples), not by a scan of the
/// grid per ring. False if nothing is valid.
pub fn fill_nodata(samples: &mut [f64], w: usize, h: usize) -> bool {
    if samples.iter().all(|v| v.is_nan()) {
        return false;
    }
    let neighbours = |k: usize| {
        let (r, c) = (k / w, k % w);
        [
            (r > 0).then(|| k - w),
            (r + 1 < h).then(|| k + w),
            (c > 0).then(|| k - 1),
            (c + 1 < w).then(|| k + 1),
        ]
        .into_iter()
        .flatten()
    };
    // the first ring: missing samples next to a valid one
    let mut ring: Vec<usize> = (0..samples.len())
        .filter(|&k| samples[k].is_nan() && neighbours(k).any(|n| !samples[n].is_nan()))
        .collect();
    let mut queued: Vec<bool> = samples.iter().map(|v| !v.is_nan()).collect();
    for &k in &ring {
        queued[k] = true;
    }
    while !ring.is_empty() {
        // values from the rings before this one only (NaN still marks this ring and later)
        let values: Vec<f64> = ring
            .iter()
            .map(|&k| {
                let (mut sum, mut n) = (0.0, 0);
                for m in neighbours(k) {
                    if !samples[m].is_nan() {
                        sum += samples[m];
                        n += 1;
                    }
                }
                sum / n as f64
            })
            .collect();
        for (&k, v) in ring.iter().zip(values) {
            samples[k] = v;
        }
        let mut next = Vec::new();
        for &k in &ring {
            for m in neighbours(k) {
                if !queued[m] {
                    queued[m] = true;
                    next.push(m);
                }
            }
        }
        ring = next;
    }
    true
}
