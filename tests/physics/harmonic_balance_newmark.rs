//! docs/physics.md §7c in the time domain. Newmark (average acceleration)
//! carries the harmonic balance's distributed forces as local
//! amplitude-dependent forces, with E read from the time-domain state
//! (`energy`: E² = w² + (ẇ/ω)² + (w′/k₁)² + (ẇ′/(ωk₁))², which is
//! |w|² + |w′|²/k₁² on a harmonic motion) and refreshed every step:
//! - self-damping: the damping matrix C_self(E), on all motion;
//! - wind: the force C_wind(E)·v_ω, locked to the vibration as §5 has it, so
//!   it feeds only the motion at the shedding frequency. v_ω is the velocity
//!   of the demodulated envelope Q (Q follows (u − i v/ω)e^{−iωt} through a
//!   first-order low-pass of 1 s). A wind taken instead as a negative viscous
//!   damping on every mode lets a mode the dampers barely touch take over
//!   (tried: on this span the envelope left the 7c state after ~4 s and
//!   settled near the bare-span amplitude, 1.0 mm against 0.43 mm);
//! - messengers: the hysteretic loss as its equivalent viscous damping K_η/ω
//!   at the balance's ω (exact at that frequency).
//!
//! 100 m of ACSR 240/40 at 20 % RTS with a thesis damper (`thesis-4r`,
//! η = 0.1) 1 m from each clamp, start 30 Hz: from the 7c solution scaled by
//! 0.7 and by 1.4, the free vibration settles to the 7c amplitude within 5 %.

use super::harmonic_balance_support::*;
use crate::common::*;
use num_complex::Complex64;
use std::cell::RefCell;
use std::f64::consts::PI;
use stockbridge::aeolian::harmonic::{harmonic_balance, DistributedDamping, HarmonicStart};
use stockbridge::aeolian::settings::WaveConvention;
use stockbridge::fem::mesh::MeshSpec;
use stockbridge::fem::newmark::{Newmark, State};
use stockbridge::linalg::skyline::combine;
use stockbridge::model::{End, PlacedDamper};

const LENGTH_M: f64 = 100.0;
const START_HZ: f64 = 30.0;
const STEPS_PER_PERIOD: usize = 64;
/// Every step: refreshed every 8 or 32 steps instead, the run grows a
/// non-oscillating deflection of ~0.7 mm within 4 s (not understood; the
/// acceleration is re-equilibrated at every refresh either way).
const REFRESH_STEPS: usize = 1;
const LOCK_TIME_S: f64 = 1.0;
const SIMULATED_S: f64 = 12.0;

#[test]
fn newmark_with_local_damping_settles_to_the_harmonic_balance() {
    let mut span = acsr_240_40_span(LENGTH_M, 0.2);
    let damper = thesis_4r_damper(0.1);
    let outer = heavier_arm(&damper);
    for end in [End::A, End::B] {
        span.dampers
            .push(PlacedDamper::at(damper.clone(), end, 1.0, LENGTH_M, outer));
    }
    let mut settings = acsr_240_40_settings();
    settings.convention = WaveConvention::Energy;
    let start = HarmonicStart {
        frequency_hz: START_HZ,
        y_max_zp_m: classical_y(&settings, START_HZ, span.tension_n),
    };
    let spec = MeshSpec::for_frequency(START_HZ);
    let hb = harmonic_balance(&span, &settings, &spec, start, &[1, 2]).unwrap();
    assert!(hb.converged);
    let sys = &hb.system;
    let omega = 2.0 * PI * hb.frequency_hz;
    let w_dofs: Vec<usize> = sys.dofs.node.iter().filter_map(|d| d[0]).collect();
    let nodal_max = |q: &dyn Fn(usize) -> f64| w_dofs.iter().map(|&i| q(i)).fold(0.0, f64::max);
    let target = nodal_max(&|i| hb.response[i].norm());
    let p = &hb.result.power_w;
    println!(
        "7c: {:.4} Hz, y_max {:.4} mm (largest nodal |w| {:.4} mm), bare classical {:.4} mm; wind {:.4e} W, self-damping {:.4e} W, dampers {:.4e} W; {} DOFs, {} iterations",
        hb.frequency_hz,
        1e3 * hb.y_max_zp_m,
        1e3 * target,
        1e3 * start.y_max_zp_m,
        p.wind,
        p.self_damping,
        p.dampers,
        sys.dofs.count,
        hb.iterations
    );
    let damping = DistributedDamping::new(&span, sys, &settings, omega);
    let viscous_loss = combine(&[(1.0 / omega, &sys.loss_stiffness)]).unwrap();
    let dt = 2.0 * PI / (omega * STEPS_PER_PERIOD as f64);
    let steps = (SIMULATED_S / dt).round() as usize;
    for fraction in [0.7, 1.4] {
        // The harmonic state at t = 0 of fraction·Re(q e^{iωt}) (consistent,
        // M a = −K u − C v, at the 7c amplitude, since q solves the balance).
        let mut state = State::at_rest(sys.dofs.count);
        for (k, q) in hb.response.iter().enumerate() {
            let q = fraction * q;
            state.displacement[k] = q.re;
            state.velocity[k] = -omega * q.im;
            state.acceleration[k] = -omega * omega * q.re;
        }
        let envelope: RefCell<Vec<Complex64>> =
            RefCell::new(hb.response.iter().map(|q| fraction * q).collect());
        let wind_matrix = RefCell::new(combine(&[(0.0, &sys.mass)]).unwrap());
        let mut nm = Newmark::new(&sys.stiffness, &viscous_loss, &sys.mass, dt).unwrap();
        let analytic =
            |s: &State, i: usize| Complex64::new(s.displacement[i], -s.velocity[i] / omega);
        let mut trace = Vec::with_capacity(steps);
        let t0 = std::time::Instant::now();
        nm.run_with_damping(
            &mut state,
            steps,
            REFRESH_STEPS,
            |t, s, f| {
                let mut q = envelope.borrow_mut();
                let rotate = Complex64::from_polar(1.0, -omega * s.time_s);
                let gain = dt / LOCK_TIME_S;
                for (i, qi) in q.iter_mut().enumerate() {
                    *qi += gain * (analytic(s, i) * rotate - *qi);
                }
                let at = Complex64::from_polar(1.0, omega * t) * Complex64::new(0.0, omega);
                let v: Vec<f64> = q.iter().map(|qi| (qi * at).re).collect();
                f.copy_from_slice(&wind_matrix.borrow().mul_vec(&v));
            },
            |s| {
                let c = damping.coefficients_from_state(&s.displacement, &s.velocity);
                *wind_matrix.borrow_mut() = damping.matrix(&c.wind)?;
                let own = damping.matrix(&c.self_damping)?;
                Ok(combine(&[(1.0, &viscous_loss), (1.0, &own)])?)
            },
            |s| trace.push(nodal_max(&|i| analytic(s, i).norm())),
        )
        .unwrap();
        let per_second = (1.0 / dt).round() as usize;
        let mean = |w: &[f64]| w.iter().sum::<f64>() / w.len() as f64;
        let seconds: Vec<f64> = trace.chunks(per_second).map(mean).collect();
        let last = mean(&trace[trace.len() - STEPS_PER_PERIOD * 30..]);
        println!(
            "start {fraction} × 7c: largest nodal envelope by second (mm) {:?}; last 30 periods {:.4} mm against 7c {:.4} mm ({:+.2} %); {steps} steps in {:.1} s",
            seconds.iter().map(|v| (1e4 * v).round() / 1e4 * 1e3).collect::<Vec<_>>(),
            1e3 * last,
            1e3 * target,
            100.0 * (last / target - 1.0),
            t0.elapsed().as_secs_f64()
        );
        assert!(rel_err(last, target) < 0.05, "{last} vs {target}");
        // Settled: the last two whole seconds agree to 1 %.
        let n = seconds.len();
        assert!(rel_err(seconds[n - 2], seconds[n - 3]) < 0.01);
    }
}
