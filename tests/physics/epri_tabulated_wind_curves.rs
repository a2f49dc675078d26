//! EPRI (2009, Orange Book tables A2.1-1/2) tabulated wind power curves from
//! `data/wind_power_curves.json`: log–log interpolation that hits every table
//! point, log–log midpoints, the first segment extended below the data, and
//! no extrapolation past the last point.

use stockbridge::aeolian::wind::PowerCurve;
use stockbridge::catalogue::Catalogue;

fn curve(id: &str) -> PowerCurve {
    Catalogue::get().power_curve(id).unwrap()
}

const IDS: [&str; 8] = [
    "farquharson-mchugh-1956",
    "carroll-1936",
    "rawlins-1958",
    "bate-1930",
    "diana-falco-1971",
    "brika-laneville-1995",
    "rawlins-1983",
    "pon-1989",
];

#[test]
fn interpolation_hits_every_table_point() {
    for id in IDS {
        let PowerCurve::Tabulated { y_over_d, fnc, .. } = curve(id) else {
            panic!("{id} is not tabulated");
        };
        let c = curve(id);
        for (x, f) in y_over_d.iter().zip(&fnc) {
            let got = c.fnc(*x);
            assert_eq!(got.fnc_w_s3_m5, *f, "{id} at {x}");
            assert!(!got.wind_limited, "{id} at {x}");
        }
    }
}

#[test]
fn geometric_midpoint_gives_geometric_mean() {
    // Farquharson & McHugh 1956 between (0.03, 0.11) and (0.06, 0.40).
    let x = (0.03_f64 * 0.06).sqrt(); // 0.0424264
    let got = curve("farquharson-mchugh-1956").fnc(x).fnc_w_s3_m5;
    let hand = (0.11_f64 * 0.40).sqrt(); // 0.2097618
    assert!((got - hand).abs() < 1e-12, "{got} vs {hand}");
}

#[test]
fn no_extrapolation_past_the_last_point() {
    let rawlins = curve("rawlins-1983"); // last point (0.70, 10.80)
    for x in [0.700_001, 0.9, 2.0] {
        let got = rawlins.fnc(x);
        assert!(got.wind_limited);
        assert_eq!(got.fnc_w_s3_m5, 10.80);
    }
    let (d, f) = (0.03, 10.0);
    let p = rawlins.power_w_m(0.9 * d, f, d);
    assert!(p.wind_limited);
    assert!((p.power_w_m - 1000.0 * 0.03_f64.powi(4) * 10.80).abs() < 1e-15);
}

#[test]
fn first_segment_extended_below_the_data() {
    // Bate 1930: (0.06, 0.65) → (0.10, 1.60), slope ln(1.6/0.65)/ln(0.1/0.06)
    // = 1.76339; at 0.03: 0.65·0.5^1.76339 = 0.191460.
    let got = curve("bate-1930").fnc(0.03);
    assert!(!got.wind_limited);
    assert!((got.fnc_w_s3_m5 - 0.191_460_435).abs() < 1e-8);
    assert_eq!(curve("bate-1930").fnc(0.0).fnc_w_s3_m5, 0.0);
}

#[test]
fn user_tables_are_validated() {
    assert!(PowerCurve::tabulated("bad", vec![0.1, 0.05], vec![1.0, 2.0], 0.0).is_err());
    assert!(PowerCurve::tabulated("bad", vec![0.1], vec![1.0], 0.0).is_err());
    assert!(PowerCurve::tabulated("bad", vec![0.1, 0.2], vec![0.0, 2.0], 0.0).is_err());
    assert!(PowerCurve::tabulated("ok", vec![0.1, 0.2], vec![1.0, 2.0], 0.0).is_ok());
}
