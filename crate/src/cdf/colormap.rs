//! The paper's colour map for CDF/DCDF pictures (figure 3: dark blue = 0, dark red = 1): a
//! jet-like ramp dark blue → blue → cyan → yellow → red → dark red.

/// RGB for a field value in [0, 1] (clamped).
pub fn red_blue(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let ch = |c: f64| ((1.5 - (4.0 * t - c).abs()).clamp(0.0, 1.0) * 255.0).round() as u8;
    [ch(3.0), ch(2.0), ch(1.0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_are_dark_blue_and_dark_red() {
        assert_eq!(red_blue(0.0), [0, 0, 128]);
        assert_eq!(red_blue(1.0), [128, 0, 0]);
        assert_eq!(red_blue(0.5), [128, 255, 128]);
        let [r, g, b] = red_blue(0.25);
        assert!(r == 0 && g > 100 && b == 255);
    }
}
