//! Thesis Table 4.1: pinned–pinned tensioned beam (Barbieri et al. 2004 test
//! cable, m 0.8127 kg/m, EI 11.07 N·m²): the FE frequencies equal the exact
//! eq. 3.14 to 1e-4 relative, on the thesis's three spans.

use crate::common::*;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::modes::{span_modes, ModeRange};
use stockbridge::fem::waves::pinned_frequency_hz;
use stockbridge::model::Support;

const CASES: [(f64, f64); 3] = [(13.385, 15860.0), (32.3, 10700.0), (65.355, 15860.0)];
/// Exact values printed in Table 4.1 (mode 4 of the first span as corrected in data/thesis_validation.json).
const PRINTED_EXACT: [[f64; 5]; 3] = [
    [5.2185, 10.4376, 15.6579, 20.8801, 26.1046],
    [1.7762, 3.5525, 5.3289, 7.1054, 8.8821],
    [1.0688, 2.1375, 3.2063, 4.2751, 5.3439],
];

#[test]
fn fe_matches_eq_3_14_to_1e_4() {
    for (c, &(l, t)) in CASES.iter().enumerate() {
        let s = span(l, t, 0.8127, 11.07, Support::Pinned);
        let sol = span_modes(&s, ModeRange::Count(5), &MeshSpec::for_frequency(0.0)).unwrap();
        assert_eq!(sol.modes.len(), 5);
        for (i, mode) in sol.modes.iter().enumerate() {
            let exact = pinned_frequency_hz(i + 1, l, t, 11.07, 0.8127);
            let e = rel_err(mode.frequency_hz, exact);
            assert!(
                e < 1e-4,
                "span {l} mode {}: FE {} exact {exact} err {e}",
                i + 1,
                mode.frequency_hz
            );
            // The printed table agrees with eq. 3.14 to its 5 significant digits.
            assert!(
                rel_err(exact, PRINTED_EXACT[c][i]) < 1e-4,
                "eq 3.14 vs table: {exact} {}",
                PRINTED_EXACT[c][i]
            );
        }
    }
}
