//! Every PNG a few shipped scenarios write (three-axis time series with a log axis, a keep-out
//! sky map, a route's ground-track map, the desaturation plots), decoded and checked as far as
//! a picture can be checked without eyes: something is drawn in colour (not a blank or a
//! one-colour canvas), and nothing touches the image's edge (a label or tick cut off there
//! would leave dark pixels in the outermost columns or rows).

use crate::cli_run::lyra_run_ok;
use std::path::Path;

/// The RGB pixels of a PNG, with its width and height.
fn decode(path: &Path) -> (Vec<u8>, usize, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (buf, info.width as usize, info.height as usize)
}

fn check(path: &Path) {
    let (px, w, h) = decode(path);
    let at = |x: usize, y: usize| {
        let i = 3 * (y * w + x);
        (px[i], px[i + 1], px[i + 2])
    };
    let coloured = (0..w * h)
        .filter(|i| {
            let (r, g, b) = (px[3 * i], px[3 * i + 1], px[3 * i + 2]);
            r.max(g).max(b) - r.min(g).min(b) > 60
        })
        .count();
    let dark = (0..w * h)
        .filter(|i| px[3 * i] < 100 && px[3 * i + 1] < 100 && px[3 * i + 2] < 100)
        .count();
    let name = path.display();
    assert!(
        coloured > w * h / 1000,
        "{name}: {coloured} coloured pixels: nothing plotted"
    );
    assert!(
        dark > w * h / 1000,
        "{name}: {dark} dark pixels: no axes or labels"
    );
    // The outermost two columns and rows: nothing drawn there but the background.
    let edge = (0..w)
        .flat_map(|x| [(x, 0), (x, 1), (x, h - 2), (x, h - 1)])
        .chain((0..h).flat_map(|y| [(0, y), (1, y), (w - 2, y), (w - 1, y)]));
    let background = at(0, 0);
    for (x, y) in edge {
        assert_eq!(
            at(x, y),
            background,
            "{name}: something is cut off at ({x}, {y})"
        );
    }
}

#[test]
fn shipped_plots_are_drawn_and_nothing_is_cut_off_at_the_edges() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut checked = 0;
    for name in [
        "peer_basilisk",
        "keepout_fig2_4",
        "route_l1000",
        "desat_heo",
        "peer_estimated",
    ] {
        let out = dir.path().join(name);
        lyra_run_ok(&scenarios.join(format!("{name}.toml")), &out);
        for entry in std::fs::read_dir(&out).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "png") {
                check(&path);
                checked += 1;
            }
        }
    }
    println!("{checked} plots checked");
    assert!(checked >= 23, "{checked}");
    // An estimated run adds each axis's estimation error with its ±3σ, and the tracker's flag.
    for file in [
        "estimation_error_x.png",
        "estimation_error_y.png",
        "estimation_error_z.png",
        "tracker_valid.png",
    ] {
        assert!(
            dir.path().join("peer_estimated").join(file).exists(),
            "{file}"
        );
    }
}
