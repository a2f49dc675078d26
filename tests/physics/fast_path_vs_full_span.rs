//! The fast path (two semi-infinite end models, uniform loops) against the
//! full-span resonance model on the 372 m ACSR 240/40 span at 20 % RTS with a
//! thesis damper 1.1 m from each clamp: the worst strain ratio over the band
//! agrees within 5 %, and so does the worst ratio at each clamp location.
//! The full model answers only at resonances; the fast path is continuous in
//! f, so it is compared on a fine grid and the envelope is what must agree.

use crate::common::*;
use stockbridge::aeolian::resonance::full_response;
use stockbridge::aeolian::response::SpanResponse;
use stockbridge::aeolian::travelling::{band_grid, TravellingWaveModel as FastModel};
use stockbridge::fem::mesh::MeshSpec;

fn worst_at(r: &SpanResponse, location: &str) -> f64 {
    r.resonances
        .iter()
        .flat_map(|res| res.clamps.iter())
        .filter(|c| c.location.to_string() == location)
        .map(|c| c.ratio)
        .fold(0.0, f64::max)
}

#[test]
fn fast_path_matches_full_span_worst_ratio_on_372m() {
    let mut span = acsr_240_40_span(372.0, 0.2);
    span.dampers
        .push(place(thesis_4r_damper(0.1), 1.1, [1.0, -1.0]));
    span.dampers
        .push(place(thesis_4r_damper(0.1), 370.9, [-1.0, 1.0]));
    let settings = acsr_240_40_settings();
    let spec = MeshSpec::for_frequency(settings.band_hz()[1]);
    let full = full_response(&span, &settings, &spec, &[1, 2]).unwrap();
    let fast = FastModel::new(&span, &spec)
        .unwrap()
        .response(&settings, &band_grid(&settings, 400), &[1, 2])
        .unwrap();
    let (wf, wq) = (full.worst.clone().unwrap(), fast.worst.clone().unwrap());
    println!(
        "full: worst {:.4} at {} {:.2} Hz; fast: worst {:.4} at {} {:.2} Hz",
        wf.ratio, wf.location, wf.frequency_hz, wq.ratio, wq.location, wq.frequency_hz
    );
    for loc in [
        "suspension A",
        "damper 1 outer",
        "damper 1 inner",
        "damper 2 inner",
        "suspension B",
    ] {
        let (a, b) = (worst_at(&full, loc), worst_at(&fast, loc));
        println!(
            "  {loc}: full {a:.4} fast {b:.4} ({:+.2} %)",
            100.0 * (b - a) / a
        );
        assert!(rel_err(b, a) < 0.05, "{loc}: fast {b} full {a}");
    }
    assert!(rel_err(wq.ratio, wf.ratio) < 0.05);
}
