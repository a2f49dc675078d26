//! Newmark average-acceleration time integration (β = 1/4, γ = 1/2) of
//! M ü + C u̇ + K u = F(t) on the skyline matrices: unconditionally stable and
//! free of numerical damping, it checks the frequency-domain response in the
//! time domain (docs/physics.md §9.8) and reruns the thesis's forced runs (its §4.2).
//! A damping matrix and a load that follow the motion
//! ([`Newmark::run_with_damping`]) carry local amplitude-dependent forces,
//! such as the self-damping and the locked wind of the harmonic balance (§7c)
//! evaluated on the current state.

use std::borrow::Cow;

use super::FemError;
use crate::linalg::skyline::{combine, LdlFactor, SkylineMatrix};

/// Newmark's β (average acceleration).
pub(crate) const BETA: f64 = 0.25;
/// Newmark's γ (no numerical damping).
pub(crate) const GAMMA: f64 = 0.5;

/// Displacement, velocity and acceleration over the global DOFs at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub time_s: f64,
    pub displacement: Vec<f64>,
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
}

impl State {
    /// At rest at t = 0: u = v = a = 0 (consistent when F(0) = 0, also with massless DOFs).
    pub fn at_rest(n: usize) -> Self {
        State {
            time_s: 0.0,
            displacement: vec![0.0; n],
            velocity: vec![0.0; n],
            acceleration: vec![0.0; n],
        }
    }

    /// Number of DOFs.
    pub(crate) fn n(&self) -> usize {
        self.displacement.len()
    }
}

/// Time histories of chosen DOFs; `values[i][k]` is DOF `dofs[i]` at `time_s[k]`,
/// the first sample being the starting state.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    pub time_s: Vec<f64>,
    pub dofs: Vec<usize>,
    pub values: Vec<Vec<f64>>,
}

/// The integrator: the effective matrix K + (γ/(βΔt)) C + (1/(βΔt²)) M is
/// factorised once; each step costs one or two mat-vecs and one solve.
#[derive(Debug, Clone)]
pub struct Newmark<'a> {
    k: &'a SkylineMatrix<f64>,
    /// None when C is identically zero (its mat-vec is then skipped); owned
    /// once [`Newmark::set_damping`] has replaced it.
    c: Option<Cow<'a, SkylineMatrix<f64>>>,
    m: &'a SkylineMatrix<f64>,
    dt: f64,
    effective: LdlFactor<f64>,
    /// Scratch: the predictor combination and the right-hand side.
    work: Vec<f64>,
    cv: Vec<f64>,
    rhs: Vec<f64>,
}

impl<'a> Newmark<'a> {
    /// Sets up the integrator for step `dt_s` (> 0, finite). K, C and M are
    /// symmetric with one profile; the effective matrix must factorise (it is
    /// positive definite whenever K is semi-definite and M, C are, with M + C
    /// definite enough on K's null space).
    pub fn new(
        k: &'a SkylineMatrix<f64>,
        c: &'a SkylineMatrix<f64>,
        m: &'a SkylineMatrix<f64>,
        dt_s: f64,
    ) -> Result<Self, FemError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(FemError::Invalid(format!(
                "the Newmark time step must be positive and finite, not {dt_s}"
            )));
        }
        let effective_matrix = combine(&[
            (1.0, k),
            (GAMMA / (BETA * dt_s), c),
            (1.0 / (BETA * dt_s * dt_s), m),
        ])?;
        let effective = LdlFactor::factor(&effective_matrix)?;
        let n = k.n();
        let c_nonzero = (0..n).any(|j| c.column(j).iter().any(|&v| v != 0.0));
        Ok(Newmark {
            k,
            c: c_nonzero.then_some(Cow::Borrowed(c)),
            m,
            dt: dt_s,
            effective,
            work: vec![0.0; n],
            cv: vec![0.0; n],
            rhs: vec![0.0; n],
        })
    }

    /// Number of DOFs.
    pub(crate) fn n(&self) -> usize {
        self.k.n()
    }

    /// Sets the state's acceleration from M a₀ = F₀ − C v₀ − K u₀. Fails if M is
    /// singular (massless DOFs): start such a system from rest with zero load
    /// ([`State::at_rest`]) instead.
    ///
    /// # Panics
    /// If the state or `f0` does not have `n()` entries.
    #[cfg(test)]
    pub(crate) fn initial_acceleration(
        &self,
        state: &mut State,
        f0: &[f64],
    ) -> Result<(), FemError> {
        let n = self.n();
        assert_eq!(state.n(), n, "state has the wrong length");
        assert_eq!(f0.len(), n, "load has the wrong length");
        let mut rhs = f0.to_vec();
        let ku = self.k.mul_vec(&state.displacement);
        let cv = match &self.c {
            Some(c) => c.mul_vec(&state.velocity),
            None => vec![0.0; n],
        };
        for ((r, a), b) in rhs.iter_mut().zip(&ku).zip(&cv) {
            *r -= a + b;
        }
        let factor = LdlFactor::factor(self.m)?;
        factor.solve_in_place(&mut rhs);
        state.acceleration = rhs;
        Ok(())
    }

    /// Advances `state` by Δt, `f_next` being the load at the new time.
    ///
    /// # Panics
    /// If the state or `f_next` does not have `n()` entries.
    pub(crate) fn step(&mut self, state: &mut State, f_next: &[f64]) {
        let n = self.n();
        assert_eq!(state.n(), n, "state has the wrong length");
        assert_eq!(f_next.len(), n, "load has the wrong length");
        let coefficients = Coefficients::new(self.dt);
        self.effective_load(&coefficients, state, f_next);
        self.effective.solve_in_place(&mut self.rhs);
        coefficients.correct(state, &self.rhs);
        state.time_s += self.dt;
    }

    /// rhs = F + M(a0 u + a2 v + a3 a) + C(a1 u + a4 v + a5 a), the load of
    /// the effective matrix.
    fn effective_load(&mut self, co: &Coefficients, state: &State, f_next: &[f64]) {
        weighted_state(&mut self.work, state, [co.a0, co.a2, co.a3]);
        self.m.mul_vec_into(&self.work, &mut self.rhs);
        if let Some(c) = &self.c {
            weighted_state(&mut self.work, state, [co.a1, co.a4, co.a5]);
            c.mul_vec_into(&self.work, &mut self.cv);
            for (r, &x) in self.rhs.iter_mut().zip(&self.cv) {
                *r += x;
            }
        }
        for (r, &f) in self.rhs.iter_mut().zip(f_next) {
            *r += f;
        }
    }

    /// Replaces the damping matrix by `c` (symmetric, K's profile) and
    /// refactorises the effective matrix; the state is left as it is.
    pub fn set_damping(&mut self, c: SkylineMatrix<f64>) -> Result<(), FemError> {
        let dt = self.dt;
        let effective_matrix = combine(&[
            (1.0, self.k),
            (GAMMA / (BETA * dt), &c),
            (1.0 / (BETA * dt * dt), self.m),
        ])?;
        self.effective.refactor(&effective_matrix)?;
        let nonzero = (0..c.n()).any(|j| c.column(j).iter().any(|&v| v != 0.0));
        self.c = nonzero.then_some(Cow::Owned(c));
        Ok(())
    }

    /// Replaces the damping matrix mid-run and corrects the state's
    /// acceleration by −M⁻¹(C_new − C_old)v, so the equation of motion still
    /// holds at this instant (the step's predictor reads it). `mass` is the
    /// factorised M.
    pub fn replace_damping(
        &mut self,
        state: &mut State,
        c: SkylineMatrix<f64>,
        mass: &LdlFactor<f64>,
    ) -> Result<(), FemError> {
        let mut delta = c.mul_vec(&state.velocity);
        if let Some(old) = &self.c {
            for (d, o) in delta.iter_mut().zip(old.mul_vec(&state.velocity)) {
                *d -= o;
            }
        }
        mass.solve_in_place(&mut delta);
        for (a, d) in state.acceleration.iter_mut().zip(&delta) {
            *a -= d;
        }
        self.set_damping(c)
    }

    /// As [`Newmark::run`], with forces that follow the motion: at the first
    /// step and then every `refresh_steps` steps (at least 1),
    /// `damping(state)` gives the C used until the next refresh (the
    /// acceleration is re-equilibrated to it, see [`Newmark::replace_damping`]), so a local
    /// amplitude-dependent damping force C(state)·u̇ is implicit within each
    /// step and frozen over a refresh interval (the amplitude it depends on
    /// changes over many periods, not within one); and `load(t, state, f)`
    /// writes the load at the new time t from the state at the step's start
    /// (explicit: for a force that follows the motion but is not a damping
    /// of every mode, such as a wind locked to one frequency).
    pub fn run_with_damping<L, D, O>(
        &mut self,
        state: &mut State,
        steps: usize,
        refresh_steps: usize,
        mut load: L,
        mut damping: D,
        mut observe: O,
    ) -> Result<(), FemError>
    where
        L: FnMut(f64, &State, &mut [f64]),
        D: FnMut(&State) -> Result<SkylineMatrix<f64>, FemError>,
        O: FnMut(&State),
    {
        let refresh = refresh_steps.max(1);
        let mass = LdlFactor::factor(self.m)?;
        let mut f = vec![0.0; self.n()];
        let t0 = state.time_s;
        for s in 1..=steps {
            if (s - 1) % refresh == 0 {
                self.replace_damping(state, damping(state)?, &mass)?;
            }
            f.fill(0.0);
            load(t0 + s as f64 * self.dt, state, &mut f);
            self.step(state, &f);
            observe(state);
        }
        Ok(())
    }

    /// Runs `steps` steps. `load(t, f)` writes the load at time t into f (zeroed
    /// before each call); `observe` sees the state after every step.
    pub fn run<L, O>(&mut self, state: &mut State, steps: usize, mut load: L, mut observe: O)
    where
        L: FnMut(f64, &mut [f64]),
        O: FnMut(&State),
    {
        let mut f = vec![0.0; self.n()];
        let t0 = state.time_s;
        for s in 1..=steps {
            f.fill(0.0);
            load(t0 + s as f64 * self.dt, &mut f);
            self.step(state, &f);
            observe(state);
        }
    }

    /// Runs `steps` steps and records the displacement of `dofs` at every
    /// step, starting with the initial state.
    ///
    /// # Panics
    /// If a DOF is not below `n()`.
    pub fn record<L>(&mut self, state: &mut State, steps: usize, load: L, dofs: &[usize]) -> History
    where
        L: FnMut(f64, &mut [f64]),
    {
        let mut history = History {
            time_s: Vec::with_capacity(steps + 1),
            dofs: dofs.to_vec(),
            values: vec![Vec::with_capacity(steps + 1); dofs.len()],
        };
        let mut sample = |s: &State| {
            history.time_s.push(s.time_s);
            for (series, &d) in history.values.iter_mut().zip(dofs) {
                series.push(s.displacement[d]);
            }
        };
        sample(state);
        self.run(state, steps, load, &mut sample);
        history
    }
}

/// The coefficients of one Newmark step of length Δt.
struct Coefficients {
    dt: f64,
    a0: f64,
    a1: f64,
    a2: f64,
    a3: f64,
    a4: f64,
    a5: f64,
}

impl Coefficients {
    fn new(dt: f64) -> Self {
        Self {
            dt,
            a0: 1.0 / (BETA * dt * dt),
            a1: GAMMA / (BETA * dt),
            a2: 1.0 / (BETA * dt),
            a3: 0.5 / BETA - 1.0,
            a4: GAMMA / BETA - 1.0,
            a5: 0.5 * dt * (GAMMA / BETA - 2.0),
        }
    }

    /// The state at the new time from its displacement `u_next`:
    /// a' = a0 (u' − u) − a2 v − a3 a;  v' = v + Δt((1 − γ) a + γ a').
    fn correct(&self, state: &mut State, u_next: &[f64]) {
        let (a0, a2, a3, dt) = (self.a0, self.a2, self.a3, self.dt);
        for (((ui, vi), ai), &un) in state
            .displacement
            .iter_mut()
            .zip(state.velocity.iter_mut())
            .zip(state.acceleration.iter_mut())
            .zip(u_next)
        {
            let an = a0 * (un - *ui) - a2 * *vi - a3 * *ai;
            *vi += dt * ((1.0 - GAMMA) * *ai + GAMMA * an);
            *ai = an;
            *ui = un;
        }
    }
}

/// out = p u + q v + r a over the DOFs, for [p, q, r].
fn weighted_state(out: &mut [f64], state: &State, [p, q, r]: [f64; 3]) {
    for (((w, &ui), &vi), &ai) in out
        .iter_mut()
        .zip(&state.displacement)
        .zip(&state.velocity)
        .zip(&state.acceleration)
    {
        *w = p * ui + q * vi + r * ai;
    }
}

/// The load F(t) = F₀ sin(ωt) for [`Newmark::run`].
pub fn sine_load(amplitude: &[f64], omega_rad_s: f64) -> impl FnMut(f64, &mut [f64]) + '_ {
    move |t, f| {
        let s = (omega_rad_s * t).sin();
        for (fi, &a) in f.iter_mut().zip(amplitude) {
            *fi = s * a;
        }
    }
}

/// The angular frequency at which the average-acceleration scheme makes an
/// undamped mode of natural frequency ω oscillate: tan(ΩΔt/2) = ωΔt/2, so the
/// period lengthens by about (ωΔt)²/12.
pub fn discrete_frequency(omega_rad_s: f64, dt_s: f64) -> f64 {
    2.0 / dt_s * (0.5 * omega_rad_s * dt_s).atan()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1 × 1 matrix [v].
    fn one(v: f64) -> SkylineMatrix<f64> {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0]).unwrap();
        a.add(0, 0, v);
        a
    }

    /// One DOF, m ü + k u = 0 from u₀ = 1: the amplitude is kept (no numerical
    /// damping) and the phase follows the discrete frequency exactly.
    #[test]
    fn single_dof_free_vibration_keeps_amplitude_and_discrete_period() {
        let (k, m, c) = (one(400.0), one(1.0), one(0.0));
        let dt = 0.01;
        let mut nm = Newmark::new(&k, &c, &m, dt).unwrap();
        let mut s = State::at_rest(1);
        s.displacement[0] = 1.0;
        nm.initial_acceleration(&mut s, &[0.0]).unwrap();
        let omega = discrete_frequency(20.0, dt);
        let h = nm.record(&mut s, 1000, |_, _| {}, &[0]);
        for (t, u) in h.time_s.iter().zip(&h.values[0]) {
            assert!((u - (omega * t).cos()).abs() < 1e-9, "{t}: {u}");
        }
    }

    /// Damped single DOF under F₀ sin ωt: settles to |F₀ / (k − ω̃²m + iω̃c)|
    /// with ω̃ = (2/Δt) tan(ωΔt/2), the trapezoidal rule's frequency warp.
    #[test]
    fn single_dof_forced_steady_state_matches_warped_transfer_function() {
        let (k, m, c) = (one(400.0), one(1.0), one(2.0));
        let (omega, dt) = (19.0, 0.02);
        let mut nm = Newmark::new(&k, &c, &m, dt).unwrap();
        let mut s = State::at_rest(1);
        let h = nm.record(&mut s, 4000, sine_load(&[1.0], omega), &[0]);
        let tail = &h.values[0][3000..];
        let peak = tail.iter().fold(0.0f64, |p, u| p.max(u.abs()));
        let w = 2.0 / dt * (0.5 * omega * dt).tan();
        let exact = 1.0 / ((400.0 - w * w).powi(2) + (2.0 * w).powi(2)).sqrt();
        // Sampling a sinusoid 16.5 times a period misses its peak by < 2 %.
        assert!((peak - exact).abs() < 0.02 * exact, "{peak} vs {exact}");
        assert!(peak <= exact * (1.0 + 1e-9));
    }

    /// A damping refreshed from the state every step that always returns the
    /// same c reproduces the run with that c fixed, to rounding.
    #[test]
    fn state_dependent_damping_equal_to_a_constant_reproduces_it() {
        let (k, m, c) = (one(400.0), one(1.0), one(2.0));
        let dt = 0.005;
        let start = || {
            let mut s = State::at_rest(1);
            s.displacement[0] = 1.0;
            s.acceleration[0] = -400.0;
            s
        };
        let mut fixed = Newmark::new(&k, &c, &m, dt).unwrap();
        let mut a = start();
        fixed.run(&mut a, 400, |_, _| {}, |_| {});
        let zero = one(0.0);
        let mut varying = Newmark::new(&k, &zero, &m, dt).unwrap();
        let mut b = start();
        varying
            .run_with_damping(&mut b, 400, 1, |_, _, _| {}, |_| Ok(one(2.0)), |_| {})
            .unwrap();
        assert!((a.displacement[0] - b.displacement[0]).abs() < 1e-12);
        assert!((a.velocity[0] - b.velocity[0]).abs() < 1e-12);
    }

    #[test]
    fn rejects_a_bad_time_step() {
        let a = one(1.0);
        assert!(Newmark::new(&a, &a, &a, 0.0).is_err());
        assert!(Newmark::new(&a, &a, &a, f64::NAN).is_err());
    }
}
