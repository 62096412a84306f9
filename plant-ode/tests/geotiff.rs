//! GeoTIFF terrain: the files are written here with known tags, then read back through the
//! terrain (georeferencing, window, start, vertical scale, integer and float samples, nodata,
//! size limit) and driven on by a plant (the heights its wheels stand on are the file's).

use plant_ode::{Ground, Limits, Nodata, Plant, PlantConfig, Terrain};
use std::path::{Path, PathBuf};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("levelsim-geotiff-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Tags of a north-up raster: pixel (0, 0)'s corner at map (x0, y0), pixel size (sx, sy).
struct Geo {
    x0: f64,
    y0: f64,
    sx: f64,
    sy: f64,
    nodata: Option<&'static str>,
    point: bool,
    /// The tiepoint's raster coordinates (I, J): the pixel corner (or sample) at (x0, y0).
    ij: [f64; 2],
    /// More GeoKeys (key, value), inline.
    keys: &'static [(u16, u16)],
}

fn write_u16(path: &Path, w: u32, h: u32, data: &[u16], g: &Geo) {
    let f = std::fs::File::create(path).unwrap();
    let mut enc = TiffEncoder::new(std::io::BufWriter::new(f)).unwrap();
    let mut img = enc.new_image::<colortype::Gray16>(w, h).unwrap();
    tags(img.encoder(), g);
    img.write_data(data).unwrap();
}

fn write_f32(path: &Path, w: u32, h: u32, data: &[f32], g: &Geo) {
    let f = std::fs::File::create(path).unwrap();
    let mut enc = TiffEncoder::new(std::io::BufWriter::new(f)).unwrap();
    let mut img = enc.new_image::<colortype::Gray32Float>(w, h).unwrap();
    tags(img.encoder(), g);
    img.write_data(data).unwrap();
}

fn tags<W: std::io::Write + std::io::Seek, K: tiff::encoder::TiffKind>(
    e: &mut tiff::encoder::DirectoryEncoder<'_, W, K>,
    g: &Geo,
) {
    e.write_tag(Tag::Unknown(33550), &[g.sx, g.sy, 0.0][..])
        .unwrap();
    e.write_tag(
        Tag::Unknown(33922),
        &[g.ij[0], g.ij[1], 0.0, g.x0, g.y0, 0.0][..],
    )
    .unwrap();
    // GeoKeyDirectory: version 1.1.0, GTRasterTypeGeoKey = 1 (area) or 2 (point), then the
    // test's keys
    let raster = if g.point { 2u16 } else { 1 };
    let mut dir = vec![1u16, 1, 0, 1 + g.keys.len() as u16, 1025, 0, 1, raster];
    for &(k, v) in g.keys {
        dir.extend([k, 0, 1, v]);
    }
    e.write_tag(Tag::Unknown(34735), &dir[..]).unwrap();
    if let Some(n) = g.nodata {
        e.write_tag(Tag::Unknown(42113), n).unwrap();
    }
}

/// The terrain's keys other than the path (a struct, for `..Default::default()`).
struct Keys {
    x_range: Option<[f64; 2]>,
    y_range: Option<[f64; 2]>,
    pixel_size: Option<[f64; 2]>,
    origin: Option<[f64; 2]>,
    start: Option<[f64; 2]>,
    vertical_scale: f64,
    nodata: Nodata,
}

impl Default for Keys {
    fn default() -> Self {
        Keys {
            x_range: None,
            y_range: None,
            pixel_size: None,
            origin: None,
            start: None,
            vertical_scale: 1.0,
            nodata: Nodata::Refuse,
        }
    }
}

fn geotiff(path: &str, k: Keys) -> Terrain {
    Terrain::Geotiff {
        path: path.into(),
        x_range: k.x_range,
        y_range: k.y_range,
        pixel_size: k.pixel_size,
        origin: k.origin,
        vertical_scale: k.vertical_scale,
        start: k.start,
        nodata: k.nodata,
    }
}

fn terrain(path: &str) -> Terrain {
    geotiff(path, Keys::default())
}

fn grid(g: &Ground) -> &plant_ode::terrain::Grid {
    match g {
        Ground::Grid(g) => g,
        _ => panic!("a grid"),
    }
}

/// A 16-bit file with heights `value(c, r) = 100 + 3 c + 7 r` (in the file's units) at a UTM-like
/// origin: every sample lands where the tags put it, relative to the start point, its height
/// relative to the start's.
#[test]
fn integer_samples_land_where_the_tags_put_them() {
    let d = dir("u16");
    let (w, h) = (40u32, 30u32);
    let value = |c: u32, r: u32| 100 + 3 * c + 7 * r;
    let data: Vec<u16> = (0..h)
        .flat_map(|r| (0..w).map(move |c| value(c, r) as u16))
        .collect();
    let g = Geo {
        x0: 500_000.0,
        y0: 4_100_000.0,
        sx: 0.5,
        sy: 0.25,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_u16(&d.join("dem.tif"), w, h, &data, &g);
    // start at the centre of pixel (10, 20): map (500000 + 10.5 * 0.5, 4100000 - 20.5 * 0.25)
    let start = [500_005.25, 4_099_994.875];
    let t = geotiff(
        "dem.tif",
        Keys {
            start: Some(start),
            vertical_scale: 0.01,
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    let gr = grid(&ground);
    assert_eq!((gr.nx, gr.ny), (40, 30));
    assert_eq!((gr.dx, gr.dy), (0.5, 0.25));
    for (c, r) in [(0u32, 0u32), (10, 20), (39, 29), (17, 3)] {
        let x = 500_000.0 + (f64::from(c) + 0.5) * 0.5 - start[0];
        let y = 4_100_000.0 - (f64::from(r) + 0.5) * 0.25 - start[1];
        let want = 0.01 * (f64::from(value(c, r)) - f64::from(value(10, 20)));
        let got = ground.height(x, y);
        assert!(
            (got - want).abs() < 1e-9,
            "pixel ({c}, {r}): {got} vs {want}"
        );
    }
    // between samples: bilinear, i.e. exact on this plane
    let got = ground.height(0.25, -0.125);
    let want = 0.01 * (3.0 * 0.5 + 7.0 * 0.5);
    assert!((got - want).abs() < 1e-9, "{got} vs {want}");
}

/// 32-bit floats, a window in map metres and pixel-is-point (the tiepoint is the first sample).
#[test]
fn float_samples_a_window_and_pixel_is_point() {
    let d = dir("f32");
    let (w, h) = (50u32, 20u32);
    let value =
        |c: u32, r: u32| (f64::from(c) * 0.3).sin() as f32 * 2.0 + f64::from(r) as f32 * 0.01;
    let data: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| value(c, r)))
        .collect();
    let g = Geo {
        x0: 1000.0,
        y0: 2000.0,
        sx: 1.0,
        sy: 1.0,
        nodata: None,
        point: true,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_f32(&d.join("dem.tif"), w, h, &data, &g);
    let t = geotiff(
        "dem.tif",
        Keys {
            x_range: Some([1010.0, 1030.0]),
            y_range: Some([1985.0, 1995.0]),
            start: Some([1010.0, 1990.0]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    let gr = grid(&ground);
    // columns 10..=30, rows 5..=15 (y 1995 down to 1985)
    assert_eq!((gr.nx, gr.ny), (21, 11));
    assert_eq!((gr.x0, gr.y0), (0.0, -5.0));
    let h0 = f64::from(value(10, 10));
    for (c, r) in [(10u32, 10u32), (30, 5), (20, 15), (11, 12)] {
        let x = f64::from(c) + 1000.0 - 1010.0;
        let y = 2000.0 - f64::from(r) - 1990.0;
        let want = f64::from(value(c, r)) - h0;
        assert!((ground.height(x, y) - want).abs() < 1e-6, "({c}, {r})");
    }
    // the pixel size given overrides the tags
    let t = geotiff(
        "dem.tif",
        Keys {
            pixel_size: Some([2.0, 2.0]),
            ..Default::default()
        },
    );
    assert_eq!(grid(&t.ground(Some(&d)).unwrap()).dx, 2.0);
}

/// Nodata: refused by default (with the count), or filled from the neighbours.
#[test]
fn nodata_is_refused_or_filled() {
    let d = dir("nodata");
    let (w, h) = (8u32, 6u32);
    let mut data: Vec<f32> = vec![5.0; (w * h) as usize];
    data[(2 * w + 3) as usize] = -9999.0;
    data[(2 * w + 4) as usize] = -9999.0;
    let g = Geo {
        x0: 0.0,
        y0: 6.0,
        sx: 1.0,
        sy: 1.0,
        nodata: Some("-9999"),
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_f32(&d.join("holes.tif"), w, h, &data, &g);
    let e = terrain("holes.tif")
        .ground(Some(&d))
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 of the window's 48 samples are nodata"), "{e}");
    let t = geotiff(
        "holes.tif",
        Keys {
            nodata: Nodata::Fill,
            start: Some([0.5, 0.5]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    assert!(
        grid(&ground).h.iter().all(|v| *v == 0.0),
        "filled with the neighbours' 5 m"
    );
}

/// A tiepoint at raster (I, J) = (4, 2), not (0, 0): pixel (0, 0)'s corner is 4 pixels west
/// and 2 north of the tiepoint's map point (a sign error in either moves every sample).
#[test]
fn a_tiepoint_off_the_first_pixel_places_the_raster_by_it() {
    let d = dir("tiepoint");
    let (w, h) = (12u32, 10u32);
    let value = |c: u32, r: u32| (c + 10 * r) as u16;
    let data: Vec<u16> = (0..h)
        .flat_map(|r| (0..w).map(move |c| value(c, r)))
        .collect();
    let g = Geo {
        x0: 300.0,
        y0: 700.0,
        sx: 2.0,
        sy: 1.0,
        nodata: None,
        point: false,
        ij: [4.0, 2.0],
        keys: &[],
    };
    write_u16(&d.join("tie.tif"), w, h, &data, &g);
    // pixel (c, r)'s centre: x = 300 + (c - 4 + 0.5) 2, y = 700 - (r - 2 + 0.5) 1
    let centre = |c: u32, r: u32| {
        (
            300.0 + (f64::from(c) - 4.0 + 0.5) * 2.0,
            700.0 - (f64::from(r) - 2.0 + 0.5),
        )
    };
    let start = centre(6, 5);
    let t = geotiff(
        "tie.tif",
        Keys {
            start: Some([start.0, start.1]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    for (c, r) in [(0u32, 0u32), (4, 2), (11, 9), (7, 1)] {
        let (x, y) = centre(c, r);
        let want = f64::from(value(c, r)) - f64::from(value(6, 5));
        let got = ground.height(x - start.0, y - start.1);
        assert!(
            (got - want).abs() < 1e-9,
            "pixel ({c}, {r}): {got} vs {want}"
        );
    }
}

/// Filled nodata takes the mean of its valid 4-neighbours (ring by ring), not a global
/// figure: two holes side by side in the plane `c + 2 r` get (5 + 9 + 6) / 3 and
/// (6 + 10 + 9) / 3, where the plane has 7 and 8 and the field's mean is about 8.5.
#[test]
fn nodata_is_filled_from_its_neighbours() {
    let d = dir("fill");
    let (w, h) = (8u32, 6u32);
    let mut data: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| (c + 2 * r) as f32))
        .collect();
    data[(2 * w + 3) as usize] = -9999.0;
    data[(2 * w + 4) as usize] = -9999.0;
    let g = Geo {
        x0: 0.0,
        y0: 6.0,
        sx: 1.0,
        sy: 1.0,
        nodata: Some("-9999"),
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_f32(&d.join("plane.tif"), w, h, &data, &g);
    // start at pixel (0, 0)'s centre, height 0
    let t = geotiff(
        "plane.tif",
        Keys {
            nodata: Nodata::Fill,
            start: Some([0.5, 5.5]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    for (c, want) in [(3.0, 20.0 / 3.0), (4.0, 25.0 / 3.0)] {
        let got = ground.height(c, -2.0);
        assert!((got - want).abs() < 1e-6, "hole ({c}, 2): {got} vs {want}");
    }
    // the valid samples are untouched
    assert!((ground.height(5.0, -2.0) - 9.0).abs() < 1e-6);
}

/// A file larger than `limits.terrain_cells` is refused from its header, with its size named.
#[test]
fn a_file_too_large_for_the_limits_is_refused() {
    let d = dir("large");
    let (w, h) = (300u32, 200u32);
    let data = vec![0u16; (w * h) as usize];
    let g = Geo {
        x0: 0.0,
        y0: 0.0,
        sx: 1.0,
        sy: 1.0,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_u16(&d.join("big.tif"), w, h, &data, &g);
    let limits = Limits {
        terrain_cells: 50_000,
        ..Default::default()
    };
    let e = terrain("big.tif")
        .ground_limited(Some(&d), &limits)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("300 x 200 pixels") && e.contains("limits.terrain_cells = 50000"),
        "{e}"
    );
    let e = terrain("missing.tif")
        .ground(Some(&d))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.tif"), "{e}");
    std::fs::write(d.join("text.tif"), "not a tiff").unwrap();
    let e = terrain("text.tif")
        .ground(Some(&d))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a TIFF file"), "{e}");
}

/// A team standing on a GeoTIFF ramp: each wheel's contact is on the file's surface (the
/// chassis sits at the file's height under it plus the wheel geometry).
#[test]
fn a_team_stands_on_the_files_heights() {
    let d = dir("stand");
    let (w, h) = (121u32, 121u32);
    // 5 cm pixels, heights rising 0.1 m per metre east (0.005 per pixel), in millimetres
    let data: Vec<u16> = (0..h)
        .flat_map(|_| (0..w).map(|c| (1000 + 5 * c) as u16))
        .collect();
    let g = Geo {
        x0: 0.0,
        y0: 6.0,
        sx: 0.05,
        sy: 0.05,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_u16(&d.join("ramp.tif"), w, h, &data, &g);
    let t = geotiff(
        "ramp.tif",
        Keys {
            vertical_scale: 0.001,
            ..Default::default()
        },
    );
    let cfg = PlantConfig {
        terrain: t.into(),
        robots: vec![[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]],
        robot: Default::default(),
        payload: Default::default(),
        imu: Default::default(),
        actuator: Default::default(),
        lookahead: Default::default(),
        physics: Default::default(),
        start: [0.0, 0.0, 0.0],
        initial_length: 0.125,
        faults: Default::default(),
        limits: Default::default(),
    };
    let rb = cfg.robot.clone();
    let mut plant = Plant::new(cfg, Some(&d)).unwrap();
    for _ in 0..1000 {
        for i in 0..3 {
            plant.set_inputs(i, 25.0, 0.0, 0.0);
        }
        plant.step(0.001).unwrap();
    }
    for i in 0..3 {
        for wp in plant.wheel_positions(i) {
            let ground = plant.ground().height(wp[0], wp[1]);
            // the sphere's lowest point on a 0.1 slope sits r (1 / cos - 1) below its centre's
            // vertical: within a millimetre of the radius
            let gap = wp[2] - rb.wheel_radius - ground;
            assert!(
                gap.abs() < 2e-3,
                "robot {i} wheel at {wp:?}: {gap} m above the file's ground"
            );
        }
    }
}

/// A float file with only a tiepoint (pixel (0, 0)'s corner at map (0, h)) and no
/// ModelPixelScale: the pixel size must come from the scenario.
fn write_f32_without_scale(path: &Path, w: u32, h: u32, data: &[f32]) {
    let f = std::fs::File::create(path).unwrap();
    let mut enc = TiffEncoder::new(std::io::BufWriter::new(f)).unwrap();
    let mut img = enc.new_image::<colortype::Gray32Float>(w, h).unwrap();
    img.encoder()
        .write_tag(
            Tag::Unknown(33922),
            &[0.0, 0.0, 0.0, 0.0, f64::from(h), 0.0][..],
        )
        .unwrap();
    img.write_data(data).unwrap();
}

/// `terrain.origin` (the map point of pixel (0, 0)'s corner) overrides the file's tiepoint:
/// every sample lands where the origin puts it (a tiepoint 400 m away, ignored).
#[test]
fn the_origin_key_overrides_the_tiepoint() {
    let d = dir("origin");
    let (w, h) = (10u32, 8u32);
    let value = |c: u32, r: u32| (c + 10 * r) as f32 * 0.01;
    let data: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| value(c, r)))
        .collect();
    let g = Geo {
        x0: 500.0,
        y0: 800.0,
        sx: 1.0,
        sy: 1.0,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    write_f32(&d.join("o.tif"), w, h, &data, &g);
    // pixel (5, 3)'s centre is at (100 + 5.5, 200 - 3.5) by the origin
    let t = geotiff(
        "o.tif",
        Keys {
            origin: Some([100.0, 200.0]),
            start: Some([105.5, 196.5]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    let h0 = f64::from(value(5, 3));
    for (c, r) in [(5u32, 3u32), (0, 0), (9, 7), (2, 6), (8, 1)] {
        let (x, y) = (f64::from(c) - 5.0, 3.0 - f64::from(r));
        let want = f64::from(value(c, r)) - h0;
        let got = ground.height(x, y);
        assert!(
            (got - want).abs() < 1e-6,
            "pixel ({c}, {r}): {got} vs {want}"
        );
    }
}

/// The edges of nodata and georeferencing, each refused naming what to do: a NaN sample is
/// nodata without a nodata tag; a window of nothing but nodata is refused even with `fill`;
/// a GDAL_NODATA that is not a number is refused naming it; a file without ModelPixelScale is
/// refused unless `terrain.pixel_size` is given (then read at that size).
#[test]
fn nan_samples_all_nodata_a_bad_nodata_tag_and_a_missing_pixel_scale() {
    let d = dir("edges");
    let (w, h) = (8u32, 6u32);
    let plain = |nodata| Geo {
        x0: 0.0,
        y0: 6.0,
        sx: 1.0,
        sy: 1.0,
        nodata,
        point: false,
        ij: [0.0, 0.0],
        keys: &[],
    };
    let refused = |name: &str, k: Keys| {
        geotiff(name, k)
            .ground(Some(&d))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    // a NaN, no nodata tag
    let mut data = vec![2.0f32; (w * h) as usize];
    data[(3 * w + 2) as usize] = f32::NAN;
    write_f32(&d.join("nan.tif"), w, h, &data, &plain(None));
    let e = refused("nan.tif", Keys::default());
    assert!(e.contains("1 of the window's 48 samples are nodata"), "{e}");
    // ... filled like any nodata
    let t = geotiff(
        "nan.tif",
        Keys {
            nodata: Nodata::Fill,
            start: Some([0.5, 5.5]),
            ..Default::default()
        },
    );
    assert!(
        grid(&t.ground(Some(&d)).unwrap())
            .h
            .iter()
            .all(|v| *v == 0.0)
    );
    // every sample nodata (by the tag; and all NaN)
    write_f32(
        &d.join("none.tif"),
        w,
        h,
        &vec![-9999.0f32; (w * h) as usize],
        &plain(Some("-9999")),
    );
    write_f32(
        &d.join("allnan.tif"),
        w,
        h,
        &vec![f32::NAN; (w * h) as usize],
        &plain(None),
    );
    for name in ["none.tif", "allnan.tif"] {
        let e = refused(
            name,
            Keys {
                nodata: Nodata::Fill,
                ..Default::default()
            },
        );
        assert!(
            e.contains("every sample in the window is nodata"),
            "{name}: {e}"
        );
    }
    // a nodata tag that is not a number
    write_f32(&d.join("bad.tif"), w, h, &data, &plain(Some("none")));
    let e = refused("bad.tif", Keys::default());
    assert!(e.contains("GDAL_NODATA `none` is not a number"), "{e}");
    // no pixel scale: refused, then read at the size given
    let value = |c: u32, r: u32| (c + 10 * r) as f32 * 0.01;
    let data: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| value(c, r)))
        .collect();
    write_f32_without_scale(&d.join("noscale.tif"), w, h, &data);
    let e = refused("noscale.tif", Keys::default());
    assert!(
        e.contains("no ModelPixelScale tag: give terrain.pixel_size"),
        "{e}"
    );
    let t = geotiff(
        "noscale.tif",
        Keys {
            pixel_size: Some([0.5, 0.5]),
            // pixel (2, 3)'s centre: the tiepoint's corner at map (0, 6), 0.5 m pixels
            start: Some([1.25, 4.25]),
            ..Default::default()
        },
    );
    let ground = t.ground(Some(&d)).unwrap();
    assert_eq!(grid(&ground).dx, 0.5);
    let h0 = f64::from(value(2, 3));
    for (c, r) in [(2u32, 3u32), (0, 0), (7, 5), (5, 1)] {
        let (x, y) = (0.5 * (f64::from(c) - 2.0), 0.5 * (3.0 - f64::from(r)));
        let want = f64::from(value(c, r)) - h0;
        let got = ground.height(x, y);
        assert!(
            (got - want).abs() < 1e-6,
            "pixel ({c}, {r}): {got} vs {want}"
        );
    }
}

/// A plane `h = 100 + 3 c + 7 r` (file units) of 40 x 30 pixels with these tags.
fn plane_file(name: &str, g: &Geo) -> PathBuf {
    let d = dir(name);
    let data: Vec<u16> = (0..30u32)
        .flat_map(|r| (0..40u32).map(move |c| (100 + 3 * c + 7 * r) as u16))
        .collect();
    write_u16(&d.join("dem.tif"), 40, 30, &data, g);
    d
}

/// A geographic file (EPSG:4326, degrees) is converted to metres at its latitude: one degree
/// east and north as the standard series for WGS 84 give them (east: 111412.84 cos phi - 93.5
/// cos 3phi + 0.118 cos 5phi m; north: 111132.92 - 559.82 cos 2phi + 1.175 cos 4phi - 0.0023
/// cos 6phi m; within 1e-5), the CRS named; before, the degrees ran as metres (1e-5 m cells).
#[test]
fn geographic_degrees_are_converted_at_the_rasters_latitude() {
    let g = Geo {
        x0: 8.5,
        y0: 47.4,
        sx: 1e-5,
        sy: 1e-5,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[(1024, 2), (2048, 4326), (2054, 9102)],
    };
    let d = plane_file("wgs84", &g);
    let t = terrain("dem.tif");
    let ground = t.ground(Some(&d)).unwrap();
    let gr = grid(&ground);
    // the centre row's latitude: rows' centres from 47.4 - 0.5e-5 down 29 rows
    let phi = (47.4 - 0.5e-5 - 14.5e-5_f64).to_radians();
    let east = 111_412.84 * phi.cos() - 93.5 * (3.0 * phi).cos() + 0.118 * (5.0 * phi).cos();
    let north = 111_132.92 - 559.82 * (2.0 * phi).cos() + 1.175 * (4.0 * phi).cos()
        - 0.0023 * (6.0 * phi).cos();
    assert!(
        (gr.dx / (1e-5 * east) - 1.0).abs() < 1e-5,
        "dx {} vs {}",
        gr.dx,
        1e-5 * east
    );
    assert!(
        (gr.dy / (1e-5 * north) - 1.0).abs() < 1e-5,
        "dy {} vs {}",
        gr.dy,
        1e-5 * north
    );
    // the heights are metres already: 3 per column over dx
    let slope = (ground.height(gr.dx, 0.0) - ground.height(0.0, 0.0)) / gr.dx;
    assert!((slope - 3.0 / gr.dx).abs() < 1e-6, "{slope}");
    let crs = plant_ode::geotiff::read(&d.join("dem.tif"), 1 << 20, None, None)
        .unwrap()
        .crs;
    assert!(
        crs.name
            .starts_with("EPSG:4326, geographic (degree), converted at latitude 47.3999 deg"),
        "{}",
        crs.name
    );
}

/// A projected CRS in US survey feet, heights in feet: both scaled to metres.
#[test]
fn projected_feet_are_scaled_to_metres() {
    let g = Geo {
        x0: 980_000.0,
        y0: 200_000.0,
        sx: 3.0,
        sy: 3.0,
        nodata: None,
        point: false,
        ij: [0.0, 0.0],
        keys: &[(1024, 1), (3072, 2263), (3076, 9003), (4099, 9003)],
    };
    let d = plane_file("feet", &g);
    let ground = terrain("dem.tif").ground(Some(&d)).unwrap();
    let gr = grid(&ground);
    let ft = 1200.0 / 3937.0;
    assert!((gr.dx - 3.0 * ft).abs() < 1e-12 && (gr.dy - 3.0 * ft).abs() < 1e-12);
    // 3 ft of height per column
    let rise = ground.height(gr.dx, 0.0) - ground.height(0.0, 0.0);
    assert!((rise - 3.0 * ft).abs() < 1e-9, "{rise}");
    let crs = plant_ode::geotiff::read(&d.join("dem.tif"), 1 << 20, None, None)
        .unwrap()
        .crs;
    assert_eq!(
        crs.name,
        "EPSG:2263, projected (US survey foot), heights in US survey foot"
    );
}

/// What cannot be laid out in metres is refused, naming the key and the fix: a geocentric
/// model, angles in radians, latitudes beyond 85 deg, an unknown linear unit, and pixels that
/// are too small or too large once in metres.
#[test]
fn crs_that_cannot_become_metres_are_refused_by_name() {
    type Case = (&'static str, f64, f64, &'static [(u16, u16)], &'static str);
    let cases: [Case; 6] = [
        ("geocentric", 0.0, 0.0, &[(1024, 3)], "GTModelTypeGeoKey 3"),
        (
            "radians",
            0.1,
            0.8,
            &[(1024, 2), (2054, 9101)],
            "angular unit 9101",
        ),
        (
            "pole",
            8.0,
            88.0,
            &[(1024, 2)],
            "no latitudes within 85 deg",
        ),
        ("utm", 500_000.0, 4e6, &[(1024, 2)], "no latitudes"),
        (
            "chains",
            0.0,
            0.0,
            &[(1024, 1), (3076, 9033)],
            "linear unit 9033",
        ),
        (
            "tiny",
            0.0,
            0.0,
            &[(1024, 1), (3076, 9001)],
            "must be in [0.001, 10000] m",
        ),
    ];
    for (name, x0, y0, keys, want) in cases {
        let sx = if name == "tiny" { 1e-6 } else { 1e-4 };
        let g = Geo {
            x0,
            y0,
            sx,
            sy: sx,
            nodata: None,
            point: false,
            ij: [0.0, 0.0],
            keys,
        };
        let d = plane_file(name, &g);
        let e = terrain("dem.tif").ground(Some(&d)).unwrap_err().to_string();
        assert!(e.contains(want), "{name}: {e}");
    }
}

/// The nodata fill as it was (a scan of the whole grid per ring: quadratic in a hole's width),
/// the reference the linear fill must equal sample for sample.
fn fill_by_scans(samples: &mut [f64], w: usize, h: usize) {
    loop {
        let mut next = samples.to_vec();
        let mut missing = 0;
        for r in 0..h {
            for c in 0..w {
                if !samples[r * w + c].is_nan() {
                    continue;
                }
                let mut got = Vec::new();
                for (rr, cc) in [
                    (r.wrapping_sub(1), c),
                    (r + 1, c),
                    (r, c.wrapping_sub(1)),
                    (r, c + 1),
                ] {
                    if rr < h && cc < w && !samples[rr * w + cc].is_nan() {
                        got.push(samples[rr * w + cc]);
                    }
                }
                if got.is_empty() {
                    missing += 1;
                } else {
                    next[r * w + c] = got.iter().sum::<f64>() / got.len() as f64;
                }
            }
        }
        samples.copy_from_slice(&next);
        if missing == 0 {
            return;
        }
    }
}

/// The linear fill (a breadth-first search from the valid samples) gives the same bits as the
/// ring-by-ring scans it replaced, on a grid with a large hole, scattered holes and a hole at
/// the edge; an all-nodata grid is refused. (The scans took more than 60 s on a hole of a
/// million samples: issue 41's row.)
#[test]
fn the_nodata_fill_is_the_ring_by_ring_fill() {
    let (w, h) = (120, 90);
    let mut v: Vec<f64> = (0..w * h)
        .map(|k| ((k % w) as f64 * 0.37).sin() + ((k / w) as f64 * 0.21).cos())
        .collect();
    for r in 20..70 {
        for c in 30..100 {
            v[r * w + c] = f64::NAN;
        }
    }
    for k in (0..w * h).step_by(97) {
        v[k] = f64::NAN;
    }
    for x in &mut v[..w] {
        *x = f64::NAN;
    }
    let mut want = v.clone();
    fill_by_scans(&mut want, w, h);
    assert!(plant_ode::geotiff::fill_nodata(&mut v, w, h));
    assert_eq!(
        v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        want.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    let mut none = vec![f64::NAN; 12];
    assert!(!plant_ode::geotiff::fill_nodata(&mut none, 4, 3));
}

/// A tie point that is NaN or absurdly far (the file's, or `origin`) is refused naming it
/// (before: a NaN world grid reached ODE's heightfield and aborted in `dCollideHeightfield`).
#[test]
fn a_tie_point_that_is_not_a_place_is_refused() {
    for (name, x0) in [("nan", f64::NAN), ("far", 1e300)] {
        let g = Geo {
            x0,
            y0: 100.0,
            sx: 0.5,
            sy: 0.5,
            nodata: None,
            point: false,
            ij: [0.0, 0.0],
            keys: &[],
        };
        let d = plane_file(&format!("tie-{name}"), &g);
        let e = terrain("dem.tif").ground(Some(&d)).unwrap_err().to_string();
        assert!(e.contains("must be finite and within +-1e8"), "{name}: {e}");
    }
}

/// A minimal float32 TIFF with `bands` samples per pixel stored `planar` (one strip per band)
/// or interleaved, north-up, 1 m pixels: what the tiff encoder does not write.
fn write_bands(path: &Path, w: u32, h: u32, bands: u16, planar: bool) {
    let n = (w * h) as usize;
    let data: Vec<u8> = (0..n * bands as usize)
        .flat_map(|k| (k as f32 * 0.01).to_le_bytes())
        .collect();
    let plane = (n * 4) as u32;
    // (tag, type, values): 3 SHORT, 4 LONG, 12 DOUBLE
    let strips: Vec<u32> = if planar {
        (0..u32::from(bands)).map(|b| 8 + b * plane).collect()
    } else {
        vec![8]
    };
    let counts: Vec<u32> = if planar {
        vec![plane; bands as usize]
    } else {
        vec![plane * u32::from(bands)]
    };
    enum V {
        S(Vec<u16>),
        L(Vec<u32>),
        D(Vec<f64>),
    }
    let tags: Vec<(u16, V)> = vec![
        (256, V::L(vec![w])),
        (257, V::L(vec![h])),
        (258, V::S(vec![32; bands as usize])),
        (259, V::S(vec![1])),
        (262, V::S(vec![1])),
        (273, V::L(strips)),
        (277, V::S(vec![bands])),
        (278, V::L(vec![h])),
        (279, V::L(counts)),
        (284, V::S(vec![if planar { 2 } else { 1 }])),
        (339, V::S(vec![3; bands as usize])),
        (33550, V::D(vec![1.0, 1.0, 0.0])),
        (33922, V::D(vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0])),
    ];
    let mut out = b"II*\0".to_vec();
    let ifd = 8 + data.len() as u32;
    out.extend(ifd.to_le_bytes());
    out.extend(&data);
    let mut extra = Vec::new();
    let extra_at = ifd + 2 + 12 * tags.len() as u32 + 4;
    let mut entries = Vec::new();
    for (tag, v) in &tags {
        let (typ, count, bytes): (u16, u32, Vec<u8>) = match v {
            V::S(x) => (
                3,
                x.len() as u32,
                x.iter().flat_map(|y| y.to_le_bytes()).collect(),
            ),
            V::L(x) => (
                4,
                x.len() as u32,
                x.iter().flat_map(|y| y.to_le_bytes()).collect(),
            ),
            V::D(x) => (
                12,
                x.len() as u32,
                x.iter().flat_map(|y| y.to_le_bytes()).collect(),
            ),
        };
        entries.extend(tag.to_le_bytes());
        entries.extend(typ.to_le_bytes());
        entries.extend(count.to_le_bytes());
        if bytes.len() <= 4 {
            let mut b = bytes.clone();
            b.resize(4, 0);
            entries.extend(b);
        } else {
            entries.extend((extra_at + extra.len() as u32).to_le_bytes());
            extra.extend(bytes);
        }
    }
    out.extend((tags.len() as u16).to_le_bytes());
    out.extend(entries);
    out.extend(0u32.to_le_bytes());
    out.extend(extra);
    std::fs::write(path, out).unwrap();
}

/// Two bands are refused whether interleaved or in planes of their own (before: the planar
/// file ran on its first band, the second ignored without a word); the one-band file of the
/// same writer reads.
#[test]
fn a_second_band_is_refused_however_it_is_stored() {
    let d = dir("bands");
    for (name, bands, planar, want) in [
        (
            "planar",
            2,
            true,
            Some("2 bands (stored in planes of their own)"),
        ),
        ("interleaved", 2, false, Some("2 bands (interleaved)")),
        ("one", 1, false, None),
    ] {
        let f = d.join(format!("{name}.tif"));
        write_bands(&f, 6, 4, bands, planar);
        let r = terrain(f.to_str().unwrap()).ground(None);
        match want {
            Some(w) => {
                let e = r.unwrap_err().to_string();
                assert!(e.contains(w), "{name}: {e}");
            }
            None => {
                let g = r.unwrap_or_else(|e| panic!("{name}: {e}"));
                assert_eq!((grid(&g).nx, grid(&g).ny), (6, 4));
            }
        }
    }
}
