//! The figures: every type is rendered into a temporary directory, both files are checked
//! (PNG signature and pixel size from IHDR, SVG well-formed with its title), and bad input is
//! an error, not a panic.

use flapwing::analysis::summary::{self, SeriesRow};
use flapwing::analysis::{Pattern, RunOptions, simulate};
use flapwing::model::{WingModel, WingParameters};
use flapwing::plot::{
    self, ContourGrid, ContourStyle, KinematicsStyle, PlotError, RegionCell, TrajectoryCase,
    TrajectoryStyle,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A fresh directory under the system temp dir, unique to this process and test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flapwing-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Removes a test's output, unless FLAPWING_PLOT_KEEP is set (to look at the figures).
fn clean(dir: PathBuf) {
    if std::env::var_os("FLAPWING_PLOT_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// (width, height) from the IHDR chunk, after checking the signature.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).expect("png written");
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

/// Checks that the SVG is one well-formed element tree rooted at <svg> and returns its text.
fn svg_text(path: &Path) -> String {
    let s = std::fs::read_to_string(path).expect("svg written");
    assert!(s.trim_start().starts_with("<svg"), "{}", path.display());
    let mut stack: Vec<String> = Vec::new();
    let mut rest = s.as_str();
    while let Some(open) = rest.find('<') {
        let close = rest[open..].find('>').expect("tag closed") + open;
        let tag = &rest[open + 1..close];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "mismatched </{name}>"
            );
        } else if !tag.ends_with('/') && !tag.starts_with('?') && !tag.starts_with('!') {
            let name = tag.split_whitespace().next().unwrap_or_default();
            stack.push(name.to_string());
        }
        assert!(!rest[close + 1..].starts_with('>'));
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    s
}

fn check_pair(files: &[PathBuf], stem: &Path, size: (u32, u32), title: &str) {
    let png = PathBuf::from(format!("{}.png", stem.display()));
    let svg = PathBuf::from(format!("{}.svg", stem.display()));
    assert_eq!(files, [png.clone(), svg.clone()]);
    assert_eq!(png_size(&png), size);
    let text = svg_text(&svg);
    assert!(
        text.contains(&format!("width=\"{}\" height=\"{}\"", size.0, size.1)),
        "svg size"
    );
    assert!(
        text.contains(title),
        "title {title:?} not in {}",
        svg.display()
    );
}

fn grid(nx: usize, ny: usize, f: impl Fn(f64, f64) -> Option<f64>) -> ContourGrid {
    let x: Vec<f64> = (0..nx).map(|i| 30.0 + 20.0 * i as f64).collect();
    let y: Vec<f64> = (0..ny).map(|j| 2.0 + 2.0 * j as f64).collect();
    let z = y
        .iter()
        .flat_map(|&b| x.iter().map(move |&a| (a, b)))
        .map(|(a, b)| f(a, b))
        .collect();
    ContourGrid { x, y, z }
}

fn lift(kt: f64, kp: f64) -> Option<f64> {
    (kt > 200.0 || kp < 14.0).then(|| (kt / 700.0).sin() + 0.1 * kp)
}

fn style(title: &str) -> ContourStyle {
    ContourStyle {
        title: title.into(),
        ..Default::default()
    }
}

/// Rows of the last complete stroke cycle of case R3 (a short run: the plots only need a
/// plausible cycle).
fn cycle() -> &'static [SeriesRow] {
    static ROWS: OnceLock<Vec<SeriesRow>> = OnceLock::new();
    ROWS.get_or_init(|| {
        let model = WingModel::new(WingParameters::default()).expect("default model");
        let opts = RunOptions {
            beats: 12,
            eval_beats: 3,
            samples_per_beat: 128,
            keep_transient: false,
            ..Default::default()
        };
        let (_, traj) = simulate(&model, &opts);
        let rows = summary::series(&model, &traj);
        let last = rows.iter().map(|r| r.wingbeat).max().expect("rows");
        rows.into_iter()
            .filter(|r| r.wingbeat + 1 == last)
            .collect()
    })
}

#[test]
fn contour_map_writes_png_and_svg() {
    let dir = tmp("contour");
    let stem = dir.join("sub/fig3_2_lift");
    let g = grid(100, 10, lift);
    let files = plot::contour_map(&g, &style("Lift map"), &stem).expect("rendered");
    check_pair(&files, &stem, plot::contour::SIZE, "Lift map");
    clean(dir);
}

#[test]
fn contour_map_degrades_for_small_and_flat_grids() {
    let dir = tmp("contour-small");
    // A single row is drawn as cells; 2 × 2 is interpolated; a constant field has one band;
    // NaN counts as no value.
    let cases = [
        ("row", grid(7, 1, |a, _| Some(a))),
        ("two", grid(2, 2, |a, b| Some(a * b))),
        ("flat", grid(4, 3, |_, _| Some(1.0))),
        (
            "nan",
            grid(5, 4, |a, _| Some(if a > 60.0 { a } else { f64::NAN })),
        ),
        ("one", grid(1, 1, |_, _| Some(3.0))),
        (
            "huge",
            grid(3, 3, |a, _| Some(if a > 40.0 { 1e308 } else { -1e308 })),
        ),
    ];
    for (name, g) in cases {
        let stem = dir.join(name);
        let s = ContourStyle {
            levels: if name == "two" { 0 } else { 5 },
            ..style(name)
        };
        let files = plot::contour_map(&g, &s, &stem).expect(name);
        check_pair(&files, &stem, plot::contour::SIZE, name);
    }
    clean(dir);
}

#[test]
fn region_map_writes_png_and_svg() {
    let dir = tmp("regions");
    let g = grid(30, 10, lift);
    let cells: Vec<RegionCell> =
        g.y.iter()
            .flat_map(|&kp| g.x.iter().map(move |&kt| (kt, kp)))
            .map(|(kt, kp)| RegionCell {
                region: Some(1 + u8::from(kt > 300.0) + 2 * u8::from(kp > 10.0)),
                pattern: match (kt as u32 / 100) % 3 {
                    0 => Pattern::Oval,
                    1 => Pattern::FigureOfEight,
                    _ => Pattern::Erratic,
                },
                lift_to_weight: lift(kt, kp),
            })
            .collect();
    let stem = dir.join("fig3_3_regions");
    let files = plot::region_map(&g.x, &g.y, &cells, &style("Regions"), &stem).expect("map");
    check_pair(&files, &stem, plot::regions::SIZE, "Regions");
    let err = plot::region_map(&g.x, &g.y, &cells[1..], &style("x"), dir.join("bad"));
    assert!(
        matches!(err, Err(PlotError::LengthMismatch { .. })),
        "{err:?}"
    );
    clean(dir);
}

#[test]
fn trajectory_and_kinematics_write_png_and_svg() {
    let dir = tmp("trajectory");
    let rows = cycle();
    assert!(rows.len() > 100);
    let (lo, hi) = rows.iter().fold((1.0f64, 0.0f64), |(a, b), r| {
        (a.min(r.stroke_cycle), b.max(r.stroke_cycle))
    });
    assert!(lo < 0.02 && hi > 0.98, "{lo} {hi}");
    let cases = [
        TrajectoryCase { label: "R3", rows },
        TrajectoryCase {
            label: "R3 again",
            rows,
        },
    ];
    let stem = dir.join("fig3_4");
    let st = TrajectoryStyle {
        title: "Snapshots".into(),
        ..Default::default()
    };
    let files = plot::wing_trajectory(&cases, &st, &stem).expect("trajectory");
    check_pair(&files, &stem, plot::trajectory::size(2), "Snapshots");

    let stem = dir.join("fig3_5");
    let st = KinematicsStyle {
        title: "Angles".into(),
    };
    let files = plot::kinematics(&cases, &st, &stem).expect("kinematics");
    check_pair(&files, &stem, plot::kinematics::SIZE, "Angles");
    clean(dir);
}

#[test]
fn bad_input_is_an_error() {
    let dir = tmp("errors");
    let stem = dir.join("never");
    let empty = ContourGrid::default();
    let e = plot::contour_map(&empty, &style("e"), &stem);
    assert!(matches!(e, Err(PlotError::Empty(_))), "{e:?}");
    let mut g = grid(4, 3, lift);
    g.z.pop();
    let e = plot::contour_map(&g, &style("e"), &stem);
    assert!(
        matches!(
            e,
            Err(PlotError::LengthMismatch {
                expected: 12,
                actual: 11,
                ..
            })
        ),
        "{e:?}"
    );
    let mut g = grid(4, 3, lift);
    g.x.swap(0, 1);
    assert!(matches!(
        plot::contour_map(&g, &style("e"), &stem),
        Err(PlotError::Invalid(_))
    ));
    let g = grid(4, 3, |_, _| None);
    assert!(matches!(
        plot::contour_map(&g, &style("e"), &stem),
        Err(PlotError::Invalid(_))
    ));
    let s = ContourStyle {
        levels: 1_000_000,
        ..style("e")
    };
    assert!(plot::contour_map(&grid(4, 3, lift), &s, &stem).is_err());
    assert!(matches!(
        plot::contour_map(&grid(4, 3, lift), &style("e"), ""),
        Err(PlotError::BadStem(_))
    ));

    let none: [TrajectoryCase; 0] = [];
    let e = plot::wing_trajectory(&none, &TrajectoryStyle::default(), &stem);
    assert!(matches!(e, Err(PlotError::Empty(_))), "{e:?}");
    let hollow = [TrajectoryCase {
        label: "x",
        rows: &[],
    }];
    assert!(plot::kinematics(&hollow, &KinematicsStyle::default(), &stem).is_err());
    let rows = cycle();
    let one = [TrajectoryCase { label: "x", rows }];
    let st = TrajectoryStyle {
        span_fraction: 1.5,
        ..Default::default()
    };
    assert!(matches!(
        plot::wing_trajectory(&one, &st, &stem),
        Err(PlotError::Invalid(_))
    ));
    assert!(!dir.exists(), "nothing is written for bad input");
}

#[test]
fn unwritable_output_is_an_error() {
    let g = grid(3, 3, lift);
    // A directory that cannot be created, and a directory that cannot be written to.
    let e = plot::contour_map(&g, &style("e"), "/proc/flapwing-plot-test/fig");
    assert!(matches!(e, Err(PlotError::CreateDir { .. })), "{e:?}");
    let e = plot::contour_map(&g, &style("e"), "/proc/flapwing-plot-test-fig");
    assert!(matches!(e, Err(PlotError::Render { .. })), "{e:?}");
}
