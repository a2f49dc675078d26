//! Thesis Table 4.2: the same three pinned spans against the frequencies
//! Barbieri et al. (2004) measured on their test line. The FE model must be
//! within 1.5 % on average per span and 5 % on every mode (mode 1 of the
//! 65 m span is 4.2 % off even for the exact formula: the measurement's).

use crate::common::*;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::model::Support;

const CASES: [(f64, f64); 3] = [(13.385, 15860.0), (32.3, 10700.0), (65.355, 15860.0)];
const MEASURED: [[f64; 5]; 3] = [
    [5.2200, 10.4603, 15.6638, 20.9681, 26.1545],
    [1.7760, 3.5179, 5.2539, 7.0183, 8.7359],
    [1.1159, 2.1234, 3.1829, 4.2509, 5.3081],
];

#[test]
fn fe_matches_barbieri_measurements() {
    for (c, &(l, t)) in CASES.iter().enumerate() {
        let s = span(l, t, 0.8127, 11.07, Support::Pinned);
        let sol = span_modes(&s, ModeRange::Count(5), &MeshSpec::for_frequency(0.0)).unwrap();
        let errors: Vec<f64> = sol
            .modes
            .iter()
            .zip(MEASURED[c])
            .map(|(m, meas)| rel_err(m.frequency_hz, meas))
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        println!("span {l}: errors {errors:?}, mean {mean}");
        assert!(mean <= 0.015, "span {l}: mean error {mean}");
        for (i, e) in errors.iter().enumerate() {
            assert!(*e <= 0.05, "span {l} mode {}: error {e}", i + 1);
        }
    }
}
