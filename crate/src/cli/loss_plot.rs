//! The loss curves of a training run as a picture: every numeric loss column of `loss.csv`
//! (the total first, in black, then the parts in a fixed palette) against the step, on a log
//! scale with a grey line at each power of ten. Written with the PNG encoder of
//! [`squadgen::cdf::render`].

use squadgen::cdf::render::Image;

const WIDTH: usize = 900;
const HEIGHT: usize = 420;
const MARGIN: usize = 20;

/// Total loss black, then the parts in this order (the CSV's column order).
const PALETTE: [[u8; 3]; 8] = [
    [0, 0, 0],
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
];

/// The plot of a `loss.csv` text (columns `step`, `loss`, parts…, then `grad_norm`, `lr`,
/// `seconds`, which are not drawn). An empty or one-row file gives an empty frame.
pub fn loss_plot(csv: &str) -> Image {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let drawn: Vec<usize> = (1..header.len())
        .filter(|&i| !matches!(header[i], "grad_norm" | "lr" | "seconds"))
        .collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or(f64::NAN)).collect())
        .filter(|r: &Vec<f64>| r.len() == header.len())
        .collect();
    let mut img = Image { width: WIDTH, height: HEIGHT, rgb: vec![255; 3 * WIDTH * HEIGHT] };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let values =
        rows.iter().flat_map(|r| drawn.iter().map(move |&i| r[i])).filter(|v| positive(*v));
    let (lo, hi) =
        values.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v.log10()), b.max(v.log10())));
    if rows.len() < 2 || lo > hi {
        return img;
    }
    let (lo, hi) = (lo.floor(), hi.ceil().max(lo.floor() + 1.0));
    let (s0, s1) = (rows[0][0], rows[rows.len() - 1][0].max(rows[0][0] + 1.0));
    let x_of = |s: f64| MARGIN as f64 + (s - s0) / (s1 - s0) * (WIDTH - 2 * MARGIN) as f64;
    let y_of = |v: f64| MARGIN as f64 + (hi - v.log10()) / (hi - lo) * (HEIGHT - 2 * MARGIN) as f64;
    for decade in lo as i32..=hi as i32 {
        let y = y_of(10f64.powi(decade));
        line(&mut img, (x_of(s0), y), (x_of(s1), y), [210, 210, 210]);
    }
    for (c, &col) in drawn.iter().enumerate().rev() {
        let colour = PALETTE[c % PALETTE.len()];
        let mut prev: Option<(f64, f64)> = None;
        for r in &rows {
            if !positive(r[col]) {
                prev = None;
                continue;
            }
            let p = (x_of(r[0]), y_of(r[col]));
            if let Some(q) = prev {
                line(&mut img, q, p, colour);
            }
            prev = Some(p);
        }
    }
    img
}

/// A one-pixel line by uniform steps along its longer axis.
fn line(img: &mut Image, a: (f64, f64), b: (f64, f64), rgb: [u8; 3]) {
    let n = (b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil().max(1.0) as usize;
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        if x >= 0.0 && y >= 0.0 && (x as usize) < img.width && (y as usize) < img.height {
            let i = 3 * (y as usize * img.width + x as usize);
            img.rgb[i..i + 3].copy_from_slice(&rgb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(img: &Image, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * img.width + x);
        [img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]]
    }

    #[test]
    fn a_falling_loss_runs_from_top_left_to_bottom_right() {
        let csv =
            "step,loss,grad_norm,lr,seconds\n0,1.0,1,1e-4,1\n1,0.1,1,1e-4,1\n2,0.01,1,1e-4,1\n";
        let img = loss_plot(csv);
        assert_eq!((img.width, img.height), (WIDTH, HEIGHT));
        assert_eq!(pixel(&img, MARGIN, MARGIN), [0, 0, 0], "1.0 at the top decade line");
        assert_eq!(pixel(&img, WIDTH - MARGIN, HEIGHT - MARGIN), [0, 0, 0], "0.01 at the bottom");
        assert_eq!(pixel(&img, WIDTH - MARGIN, MARGIN), [210, 210, 210], "the 1.0 grid line");
        assert_eq!(pixel(&img, WIDTH / 2, MARGIN + 5), [255, 255, 255]);
        assert!(img.to_png().starts_with(b"\x89PNG"));
    }

    #[test]
    fn an_empty_file_gives_an_empty_frame() {
        let img = loss_plot("step,loss\n");
        assert!(img.rgb.iter().all(|&v| v == 255));
    }
}
