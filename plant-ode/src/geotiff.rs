//! GeoTIFF elevation rasters (`terrain.kind = "geotiff"`): one band of 8/16/32-bit integer or
//! 32/64-bit float samples, georeferenced by the GeoTIFF tags ModelPixelScale (33550) and
//! ModelTiepoint (33922), nodata from GDAL's GDAL_NODATA tag (42113), the raster type
//! (pixel-is-area, the default, or pixel-is-point) from the GeoKeyDirectory (34735).
//!
//! Frames: the file's map coordinates (x east, y north, metres: a projected CRS; geographic
//! degrees are not converted and must be given as `pixel_size` in metres) and its raster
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
    })
}

/// Fill nodata (NaN) samples of a `w` x `h` grid from their valid 4-neighbours, ring by ring
/// (each pass gives every missing sample next to a valid one the mean of those neighbours).
/// False if nothing is valid.
pub fn fill_nodata(samples: &mut [f64], w: usize, h: usize) -> bool {
    if samples.iter().all(|v| v.is_nan()) {
        return false;
    }
    loop {
        let mut next = samples.to_vec();
        let mut missing = 0;
        for r in 0..h {
            for c in 0..w {
                if !samples[r * w + c].is_nan() {
                    continue;
                }
                let (mut sum, mut n) = (0.0, 0);
                let mut add = |rr: usize, cc: usize| {
                    let v = samples[rr * w + cc];
                    if !v.is_nan() {
                        sum += v;
                        n += 1;
                    }
                };
                if r > 0 {
                    add(r - 1, c);
                }
                if r + 1 < h {
                    add(r + 1, c);
                }
                if c > 0 {
                    add(r, c - 1);
                }
                if c + 1 < w {
                    add(r, c + 1);
                }
                if n > 0 {
                    next[r * w + c] = sum / n as f64;
                } else {
                    missing += 1;
                }
            }
        }
        samples.copy_from_slice(&next);
        if missing == 0 {
            return true;
        }
    }
}
