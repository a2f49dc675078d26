//! Time domain (Newmark, average acceleration) against the frequency domain
//! (docs/physics.md §9 item 8), and a rerun of the thesis's chapter 4.2 forced
//! vibration of the undamped 372 m ACSR 240/40 span (report only).

use crate::common::*;
use num_complex::Complex64;
use std::f64::consts::PI;
use stockbridge::fem::assembly::{assemble, System};
use stockbridge::fem::mesh::{build_mesh, MeshSpec};
use stockbridge::fem::modes::{natural_modes, span_modes, ModeRange};
use stockbridge::fem::newmark::{discrete_frequency, sine_load, Newmark, State};
use stockbridge::linalg::skyline::{combine, LdlFactor, SkylineMatrix};
use stockbridge::model::Support;

/// ACSR 240/40 at 20 % RTS (thesis §4.2.1).
const MASS: f64 = 0.987;
const EI: f64 = 16.0;
const TENSION: f64 = 17280.0;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// §9.8: a clamped 40 m span with one damper at 1.1 m (messenger loss factor
/// 0.1), driven by the wind-like load M_c φ_n sin(ω_n t) at a mode near 25 Hz,
/// with the viscous damping C = K_loss/ω_n + (η_c/ω_n) K_c (the hysteretic
/// model at ω_n). The frequency domain solves (K + iω_nC − ω_n²M) q = M_c φ_n;
/// Newmark from rest must settle to |q| within 1 % at the antinode and at the
/// damper clamp.
#[test]
fn newmark_settles_to_frequency_domain_amplitude_within_1_percent() {
    let mut s = span(40.0, TENSION, MASS, EI, Support::Clamped);
    let mut damper = thesis_validation_damper();
    for arm in &mut damper.arms {
        arm.loss_factor = 0.1;
    }
    s.dampers.push(place(damper, 1.1, [-1.0, 1.0]));
    let sol = span_modes(
        &s,
        ModeRange::Interval {
            from_hz: 20.0,
            to_hz: 30.0,
        },
        &MeshSpec::for_frequency(30.0),
    )
    .unwrap();
    let sys = &sol.system;
    let mode = sol
        .modes
        .iter()
        .min_by(|a, b| {
            (a.frequency_hz - 25.0)
                .abs()
                .total_cmp(&(b.frequency_hz - 25.0).abs())
        })
        .unwrap();
    let omega = 2.0 * PI * mode.frequency_hz;
    let eta_c = 0.02;
    let c = combine(&[
        (1.0 / omega, &sys.loss_stiffness),
        (eta_c / omega, &sys.conductor_stiffness),
    ])
    .unwrap();
    let f0 = sys.conductor_mass.mul_vec(&mode.vector);

    // Frequency domain.
    let dynamic = combine(&[
        (Complex64::new(1.0, 0.0), &sys.stiffness),
        (Complex64::new(0.0, omega), &c),
        (Complex64::new(-omega * omega, 0.0), &sys.mass),
    ])
    .unwrap();
    let rhs: Vec<Complex64> = f0.iter().map(|&f| Complex64::new(f, 0.0)).collect();
    let q = LdlFactor::factor(&dynamic).unwrap().solve(&rhs);
    let antinode = sys
        .dofs
        .node
        .iter()
        .filter_map(|d| d[0])
        .max_by(|&i, &j| q[i].norm().total_cmp(&q[j].norm()))
        .unwrap();
    let clamp = sys.dofs.node[sys.mesh.damper_nodes[0]][0].unwrap();

    // Modal damping ratio of the driven mode, for the settling time.
    let zeta = dot(&mode.vector, &c.mul_vec(&mode.vector)) / (2.0 * omega);
    let period = 1.0 / mode.frequency_hz;
    let per_period = 200usize;
    let dt = period / per_period as f64;
    let periods = ((12.0 / (zeta * omega)) / period).ceil() as usize + 10;
    let mut nm = Newmark::new(&sys.stiffness, &c, &sys.mass, dt).unwrap();
    let mut state = State::at_rest(sys.dofs.count);
    let h = nm.record(
        &mut state,
        periods * per_period,
        sine_load(&f0, omega),
        &[antinode, clamp],
    );
    println!(
        "mode {} at {:.4} Hz, {} DOFs, modal ζ = {zeta:.4}, {periods} periods of {per_period} steps ({:.2} s)",
        mode.index,
        mode.frequency_hz,
        sys.dofs.count,
        periods as f64 * period
    );
    let last = 5 * per_period;
    for (k, (name, dof)) in [("antinode", antinode), ("damper clamp", clamp)]
        .into_iter()
        .enumerate()
    {
        let series = &h.values[k];
        let tail = &series[series.len() - last..];
        let peak = tail.iter().fold(0.0f64, |p, u| p.max(u.abs()));
        // Amplitude of the ω_n component over the same whole periods, for comparison.
        let (mut sc, mut cc) = (0.0, 0.0);
        let t_tail = &h.time_s[h.time_s.len() - last..];
        for (&u, &t) in tail.iter().zip(t_tail) {
            sc += u * (omega * t).sin();
            cc += u * (omega * t).cos();
        }
        let fourier = 2.0 * (sc * sc + cc * cc).sqrt() / last as f64;
        let fd = q[dof].norm();
        let err = rel_err(peak, fd);
        println!(
            "{name} (x = {:.3} m): Newmark max|w| {:.6e} m, ω_n component {:.6e} m, frequency domain |q| {:.6e} m, difference {:.4} %",
            sys.mesh.nodes_x_m[sys.dofs.node.iter().position(|d| d[0] == Some(dof)).unwrap()],
            peak,
            fourier,
            fd,
            100.0 * err
        );
        assert!(peak.is_finite() && err < 0.01, "{name}: {peak} vs {fd}");
    }
}

/// Thesis §4.2.2, 240/40 at 20 % RTS: peak-to-peak amplitudes after 10 s of ode45.
const THESIS_F_HZ: [f64; 3] = [9.46, 21.979, 66.66];
const THESIS_PP_MM: [f64; 3] = [8.498, 3.626, 1.175];
/// The thesis's load for every frequency: 0.00378 v² N/m at v = 7 m/s.
const LIFT_N_M: f64 = 0.18522;
const SPAN_M: f64 = 372.0;

/// Consistent nodal load of a uniform line load q: ∫ Nᵀ q dx element by element.
fn uniform_load(sys: &System, q: f64) -> Vec<f64> {
    let mut f = vec![0.0; sys.dofs.count];
    let x = &sys.mesh.nodes_x_m;
    for e in 0..sys.mesh.elements() {
        let l = x[e + 1] - x[e];
        let local = [
            0.5 * q * l,
            q * l * l / 12.0,
            0.5 * q * l,
            -q * l * l / 12.0,
        ];
        let map = [
            sys.dofs.node[e][0],
            sys.dofs.node[e][1],
            sys.dofs.node[e + 1][0],
            sys.dofs.node[e + 1][1],
        ];
        for (dof, v) in map.iter().zip(local) {
            if let Some(i) = dof {
                f[*i] += v;
            }
        }
    }
    f
}

/// Report-only resolution of the thesis rerun.
const STEPS_PER_PERIOD: f64 = 40.0;
const SIMULATED_S: f64 = 10.0;

/// Largest |modal coordinate| of m η̈ + k η = p sin(Ωt) from rest by the same
/// scheme on one DOF (the Newmark recursion decouples exactly into modes).
fn single_mode_envelope(omega_n: f64, p: f64, drive: f64, dt: f64, steps: usize) -> f64 {
    let one = |v: f64| {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0]).unwrap();
        a.add(0, 0, v);
        a
    };
    let (k, m, c) = (one(omega_n * omega_n), one(1.0), one(0.0));
    let mut nm = Newmark::new(&k, &c, &m, dt).unwrap();
    let mut state = State::at_rest(1);
    let mut peak = 0.0f64;
    nm.run(&mut state, steps, sine_load(&[p], drive), |s| {
        peak = peak.max(s.displacement[0].abs())
    });
    peak
}

/// Thesis §4.2.2 rerun (report, not tuned): the undamped clamped 372 m span of
/// ACSR 240/40 at 20 % RTS under the thesis's uniform lift 0.18522 N/m (its
/// v = 7 m/s for every frequency) as a consistent load, driven from rest for
/// 10 s at the FE natural frequency nearest each thesis frequency (the nearest
/// one a uniform load can excite: antisymmetric modes have φᵀF = 0). Newmark
/// with 40 steps per period lengthens periods by ≈ (ωΔt)²/12 = 0.2 %, which
/// over 10 s detunes a 66 Hz resonance by more than its growth allows, so the
/// drive is prewarped to the scheme's own frequency of that mode (0.2 % below
/// f_n). Asserted: finite results, the driven modal coordinate grows (last
/// second well above the first) and follows the closed form p t/(2ω).
#[test]
fn thesis_chapter_4_2_forced_vibration_rerun() {
    let s = span(SPAN_M, TENSION, MASS, EI, Support::Clamped);
    let mesh = build_mesh(&s, &MeshSpec::for_frequency(THESIS_F_HZ[2])).unwrap();
    let sys = assemble(&s, &mesh).unwrap();
    let f0 = uniform_load(&sys, LIFT_N_M);
    let zero = combine(&[(0.0, &sys.mass)]).unwrap();
    let w_dofs: Vec<usize> = sys.dofs.node.iter().filter_map(|d| d[0]).collect();
    let wave_speed = (TENSION / MASS).sqrt();
    println!(
        "372 m span, {} elements, {} DOFs, q = {LIFT_N_M} N/m, {STEPS_PER_PERIOD} steps per period, {SIMULATED_S} s from rest",
        mesh.elements(),
        sys.dofs.count
    );
    let mut rows = Vec::new();
    for (k, &f_thesis) in THESIS_F_HZ.iter().enumerate() {
        let window = natural_modes(
            &sys,
            ModeRange::Interval {
                from_hz: f_thesis - 0.4,
                to_hz: f_thesis + 0.4,
            },
        )
        .unwrap();
        let load_on = |m: &stockbridge::fem::modes::Mode| dot(&m.vector, &f0);
        let p_max = window.iter().map(|m| load_on(m).abs()).fold(0.0, f64::max);
        let distance = |m: &&stockbridge::fem::modes::Mode| (m.frequency_hz - f_thesis).abs();
        let nearest = window
            .iter()
            .min_by(|a, b| distance(a).total_cmp(&distance(b)));
        let mode = window
            .iter()
            .filter(|m| load_on(m).abs() >= 1e-3 * p_max)
            .min_by(|a, b| distance(a).total_cmp(&distance(b)))
            .unwrap();
        let nearest = nearest.unwrap();
        if nearest.index != mode.index {
            println!(
                "{f_thesis} Hz: the nearest FE mode, {} at {:.4} Hz, is antisymmetric (φᵀF = {:.1e}, against {:.1e} for mode {}): driving mode {} at {:.4} Hz",
                nearest.index,
                nearest.frequency_hz,
                load_on(nearest),
                load_on(mode),
                mode.index,
                mode.index,
                mode.frequency_hz
            );
        }
        let omega = 2.0 * PI * mode.frequency_hz;
        let dt = 2.0 * PI / (STEPS_PER_PERIOD * omega);
        let steps = (SIMULATED_S / dt).round() as usize;
        let drive = discrete_frequency(omega, dt);
        let p = load_on(mode);
        let m_phi = sys.mass.mul_vec(&mode.vector);

        let mut nm = Newmark::new(&sys.stiffness, &zero, &sys.mass, dt).unwrap();
        let mut state = State::at_rest(sys.dofs.count);
        let (mut lo, mut hi) = (vec![0.0f64; w_dofs.len()], vec![0.0f64; w_dofs.len()]);
        let mut mid = 0.0f64;
        let (mut any_first, mut any_last) = (0.0f64, 0.0f64);
        let (mut eta_first, mut eta_last, mut eta_max) = (0.0f64, 0.0f64, 0.0f64);
        let t_end = steps as f64 * dt;
        nm.run(&mut state, steps, sine_load(&f0, drive), |st| {
            let mut any = 0.0f64;
            for ((l, h), &d) in lo.iter_mut().zip(hi.iter_mut()).zip(&w_dofs) {
                let w = st.displacement[d];
                *l = l.min(w);
                *h = h.max(w);
                any = any.max(w.abs());
            }
            mid = mid.max(sys.deflection(&st.displacement, 0.5 * SPAN_M).0.abs());
            let eta = dot(&m_phi, &st.displacement).abs();
            eta_max = eta_max.max(eta);
            if st.time_s <= 1.0 + 0.5 * dt {
                any_first = any_first.max(any);
                eta_first = eta_first.max(eta);
            }
            if st.time_s >= t_end - 1.0 - 0.5 * dt {
                any_last = any_last.max(any);
                eta_last = eta_last.max(eta);
            }
        });
        let pp_any = lo.iter().zip(&hi).map(|(l, h)| h - l).fold(0.0, f64::max);
        let phi_max = w_dofs
            .iter()
            .map(|&d| mode.vector[d].abs())
            .fold(0.0, f64::max);
        let closed = p.abs() * t_end / (2.0 * omega);
        let one_dof = single_mode_envelope(omega, p, drive, dt, steps);
        let unwarped = single_mode_envelope(omega, p, omega, dt, steps);
        // The suddenly applied load sets every mode well below ω moving as if
        // the span had been given the uniform velocity q/(mω): on a string that
        // swings mid-span by ±(q/(mω))·L/(2c), i.e. q L/(m ω c) peak to peak.
        let kick_pp = LIFT_N_M * SPAN_M / (MASS * omega * wave_speed);
        let strouhal_v = mode.frequency_hz * 0.0219 / 0.2;
        println!(
            "mode {} at {:.4} Hz (drive {:.4} Hz, {steps} steps): max peak-to-peak {:.3} mm anywhere, {:.3} mm at mid-span (thesis {} mm at {f_thesis} Hz); max |w| first second {:.3} mm, last second {:.3} mm",
            mode.index,
            mode.frequency_hz,
            drive / (2.0 * PI),
            1e3 * pp_any,
            2e3 * mid,
            THESIS_PP_MM[k],
            1e3 * any_first,
            1e3 * any_last
        );
        println!(
            "    driven mode: Newmark envelope {:.5e} (one-DOF Newmark {:.5e}, driven unwarped at f_n {:.5e}), closed form p t/(2ω) at {t_end:.3} s {:.5e}; first second {:.3e}, last second {:.3e}; its peak-to-peak at the antinode {:.4} mm (closed form {:.4} mm)",
            eta_max,
            one_dof,
            unwarped,
            closed,
            eta_first,
            eta_last,
            2e3 * eta_max * phi_max,
            2e3 * closed * phi_max
        );
        println!(
            "    start-up transient estimate q L/(m ω c) = {:.3} mm; with the load at v = f D/St = {strouhal_v:.3} m/s instead of 7 m/s every amplitude scales by {:.4}",
            1e3 * kick_pp,
            (strouhal_v / 7.0).powi(2)
        );
        assert!(pp_any.is_finite() && mid.is_finite() && eta_max.is_finite());
        assert!(pp_any > 0.0 && pp_any < 1.0, "{pp_any} m");
        assert!(eta_last > 5.0 * eta_first, "{eta_first} → {eta_last}");
        assert!(rel_err(eta_max, one_dof) < 1e-6, "{eta_max} vs {one_dof}");
        assert!(rel_err(eta_max, closed) < 0.02, "{eta_max} vs {closed}");
        rows.push((
            f_thesis,
            THESIS_PP_MM[k],
            1e3 * pp_any,
            2e3 * closed * phi_max,
        ));
    }
    println!("thesis f (Hz) | thesis pp (mm) | Newmark pp anywhere (mm) | resonant mode alone, closed form (mm)");
    for (f, thesis, ours, closed) in rows {
        println!("{f:>13} | {thesis:>14} | {ours:>24.3} | {closed:>10.4}");
    }
}
