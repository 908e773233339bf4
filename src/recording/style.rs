//! Colours and widths of the recording, kept apart from the logging so that the classes of
//! the paper's figures can be tested without a recording stream. Colours are RGBA (unmultiplied).

/// Fig. 4 classes of the azimuthal displacement rate: blue (slow, the inner part at rest),
/// green, yellow, orange (fast, turning with the outer wall).
pub const RATE_COLORS: [[u8; 4]; 4] = [
    [40, 90, 220, 255],
    [40, 170, 70, 255],
    [235, 205, 35, 255],
    [245, 125, 25, 255],
];

/// Names of the Fig. 4 colours, in class order (for legends).
pub const RATE_COLOR_NAMES: [&str; 4] = ["blue", "green", "yellow", "orange"];

/// The viewer's legend of the Fig. 4 classes (class id = class), slowest first.
pub const RATE_CLASS_LABELS: [&str; 4] = [
    "Fig. 4 class 0 (blue): at rest with the inner part",
    "Fig. 4 class 1 (green): slow",
    "Fig. 4 class 2 (yellow): fast",
    "Fig. 4 class 3 (orange): turning with the outer part",
];

/// Fig. 4 class of an azimuthal displacement rate `rate` [m/s] against the three increasing
/// limits `thresholds` [m/s]: 0 for |rate| <= t0, 1 for <= t1, 2 for <= t2, 3 above. The sign
/// is dropped (the classes measure how fast, not which way); NaN counts as class 0.
pub fn rate_class(rate: f32, thresholds: [f64; 3]) -> usize {
    let a = f64::from(rate.abs());
    if a.is_nan() {
        return 0;
    }
    thresholds.iter().filter(|&&t| a > t).count()
}

/// Colour of a particle moving at `rate` [m/s] (see [`rate_class`]).
pub fn rate_color(rate: f32, thresholds: [f64; 3]) -> [u8; 4] {
    RATE_COLORS[rate_class(rate, thresholds)]
}

/// Strong repulsive contacts (|f| above the mean of the repulsive ones): red, as in Fig. 8.
pub const FORCE_STRONG_POSITIVE: [u8; 4] = [220, 35, 35, 255];
/// Strong attractive contacts (|f| above the mean of the attractive ones): blue, as in Fig. 8.
pub const FORCE_STRONG_NEGATIVE: [u8; 4] = [35, 75, 230, 255];
/// Weak contacts of either sign: grey, slightly transparent so that strong chains stand out.
pub const FORCE_WEAK: [u8; 4] = [150, 150, 150, 150];

/// Radius of a force segment carrying the mean force of its sign \[m\].
pub const FORCE_RADIUS_MEAN: f32 = 0.12e-3;
/// Thinnest force segment \[m\]: still visible next to ~1 mm particles.
pub const FORCE_RADIUS_MIN: f32 = 0.05e-3;
/// Thickest force segment \[m\]: a fraction of a particle radius, so the network stays readable.
pub const FORCE_RADIUS_MAX: f32 = 0.5e-3;

/// Radius \[m\] of a force segment carrying `ratio` = |f| / mean |f| of its sign: linear in the
/// ratio, clamped to [`FORCE_RADIUS_MIN`, `FORCE_RADIUS_MAX`].
pub fn force_radius(ratio: f32) -> f32 {
    if ratio.is_nan() {
        return FORCE_RADIUS_MIN;
    }
    (FORCE_RADIUS_MEAN * ratio).clamp(FORCE_RADIUS_MIN, FORCE_RADIUS_MAX)
}

/// Fig. 8 classes of a contact, by class id: weak, strong repulsive, strong attractive.
pub const FORCE_COLORS: [[u8; 4]; 3] = [FORCE_WEAK, FORCE_STRONG_POSITIVE, FORCE_STRONG_NEGATIVE];

/// The viewer's legend of the Fig. 8 classes (class id = index).
pub const FORCE_CLASS_LABELS: [&str; 3] = [
    "Fig. 8 weak contact (|f| at most the mean of its sign, grey)",
    "Fig. 8 strong repulsive contact (f > mean of the repulsive ones, red)",
    "Fig. 8 strong attractive contact (|f| > mean of the attractive ones, blue)",
];

/// Fig. 8 class of a contact: strong ones (`ratio` = |f| / mean |f| of its sign above 1)
/// are 1 if repulsive and 2 if attractive; weak ones 0.
pub fn force_class(positive: bool, ratio: f32) -> usize {
    match (ratio > 1.0, positive) {
        (true, true) => 1,
        (true, false) => 2,
        (false, _) => 0,
    }
}

/// Colour of a contact (see [`force_class`]): strong red if repulsive, blue if attractive;
/// weak grey.
pub fn force_color(positive: bool, ratio: f32) -> [u8; 4] {
    FORCE_COLORS[force_class(positive, ratio)]
}

/// Stops of the colour map of the (r, z) field images (viridis, sampled at 0, 1/8, ..., 1):
/// perceptually uniform and readable in grey on a projector.
const COLORMAP: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Colour of the field value `t` scaled to [0, 1] (clamped; NaN as 0), interpolated
/// linearly between the stops of the map.
pub fn colormap(t: f32) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (COLORMAP.len() - 1) as f32;
    let k = (x.floor() as usize).min(COLORMAP.len() - 2);
    let f = x - k as f32;
    let (a, b) = (COLORMAP[k], COLORMAP[k + 1]);
    [0, 1, 2].map(|c| (f32::from(a[c]) + f * (f32::from(b[c]) - f32::from(a[c]))).round() as u8)
}

/// The band centre Rc(z) drawn over the field images.
pub const BAND_CENTRE: [u8; 4] = [255, 255, 255, 255];
/// The band's edges Rc ± W(z).
pub const BAND_EDGE: [u8; 4] = [255, 255, 255, 150];

/// Glued particles of the walls at rest (inner cylinder, inner bottom): dim grey.
pub const GLUED_FIXED: [u8; 4] = [80, 80, 80, 255];
/// Glued particles turning with the outer wall and outer bottom: dim warm grey.
pub const GLUED_TURNING: [u8; 4] = [115, 100, 80, 255];

/// Cylinder outlines.
pub const CELL_LINE: [u8; 4] = [190, 190, 190, 255];
/// The split of the bottom at Rs.
pub const SPLIT_LINE: [u8; 4] = [230, 140, 50, 255];
/// Outlines of the periodic planes of the wedge.
pub const PERIODIC_LINE: [u8; 4] = [140, 140, 200, 160];
/// Width of the cell outlines, in UI points (independent of zoom).
pub const CELL_LINE_UI_RADIUS: f32 = 1.0;
/// Width of the periodic plane outlines, in UI points.
pub const PERIODIC_LINE_UI_RADIUS: f32 = 0.5;

/// Measured surface profile ω/Ω(r).
pub const PROFILE_DATA: [u8; 4] = [40, 90, 220, 255];
/// Its eq. (5) fit.
pub const PROFILE_FIT: [u8; 4] = [220, 35, 35, 255];

#[cfg(test)]
mod tests {
    use super::*;

    const T: [f64; 3] = [0.5e-3, 2e-3, 4e-3];

    #[test]
    fn rate_classes_follow_the_thresholds() {
        let eps = 1e-6_f32;
        assert_eq!(rate_class(0.0, T), 0);
        assert_eq!(rate_class(0.5e-3 - eps, T), 0);
        assert_eq!(rate_class(0.5e-3 + eps, T), 1);
        assert_eq!(rate_class(2e-3 - eps, T), 1);
        assert_eq!(rate_class(2e-3 + eps, T), 2);
        assert_eq!(rate_class(4e-3 - eps, T), 2);
        assert_eq!(rate_class(4e-3 + eps, T), 3);
        assert_eq!(rate_class(1.0, T), 3);
        assert_eq!(rate_class(f32::INFINITY, T), 3);
    }

    #[test]
    fn rate_classes_ignore_the_sign() {
        for r in [0.1e-3_f32, 1e-3, 3e-3, 10e-3] {
            assert_eq!(rate_class(-r, T), rate_class(r, T), "rate {r}");
        }
        assert_eq!(rate_class(f32::NAN, T), 0);
    }

    #[test]
    fn thresholds_are_inclusive_upper_limits() {
        // A rate exactly at a limit belongs to the class below it (<= t).
        let t = [1.0, 2.0, 3.0];
        assert_eq!(rate_class(1.0, t), 0);
        assert_eq!(rate_class(2.0, t), 1);
        assert_eq!(rate_class(3.0, t), 2);
        assert_eq!(rate_color(3.5, t), RATE_COLORS[3]);
    }

    #[test]
    fn force_radius_is_monotonic_and_bounded() {
        let mut last = 0.0;
        for k in 0..100 {
            let r = force_radius(k as f32 * 0.1);
            assert!(r >= last);
            assert!((FORCE_RADIUS_MIN..=FORCE_RADIUS_MAX).contains(&r));
            last = r;
        }
        assert_eq!(force_radius(1.0), FORCE_RADIUS_MEAN);
        assert_eq!(force_radius(f32::NAN), FORCE_RADIUS_MIN);
    }

    #[test]
    fn the_colour_map_runs_from_its_first_to_its_last_stop() {
        assert_eq!(colormap(0.0), COLORMAP[0]);
        assert_eq!(colormap(1.0), COLORMAP[8]);
        assert_eq!(colormap(0.5), COLORMAP[4]);
        assert_eq!(colormap(-1.0), COLORMAP[0]);
        assert_eq!(colormap(2.0), COLORMAP[8]);
        assert_eq!(colormap(f32::NAN), COLORMAP[0]);
        // Brightness grows along the map (viridis is monotonic in lightness).
        let lum =
            |c: [u8; 3]| 0.3 * f32::from(c[0]) + 0.59 * f32::from(c[1]) + 0.11 * f32::from(c[2]);
        for k in 0..100 {
            let (a, b) = (k as f32 / 100.0, (k + 1) as f32 / 100.0);
            assert!(lum(colormap(b)) >= lum(colormap(a)) - 0.5, "at {a}");
        }
    }

    #[test]
    fn force_colours_split_strong_and_weak() {
        assert_eq!(force_color(true, 1.5), FORCE_STRONG_POSITIVE);
        assert_eq!(force_color(false, 1.5), FORCE_STRONG_NEGATIVE);
        assert_eq!(force_color(true, 0.5), FORCE_WEAK);
        assert_eq!(force_color(false, 1.0), FORCE_WEAK);
    }
}
