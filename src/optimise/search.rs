//! The two stages of the search on one damper count. Global: argmin's
//! particle swarm over the unit cube of the design space, seeded, evaluating
//! each swarm in parallel (rayon) — the landscape has many local minima
//! because every damper position interacts with every loop length in the
//! band; it runs on the objective's cheap view (`Objective::evaluate`).
//! Local: sequential linear programming on the robust objective's minimax in
//! epigraph form, min t s.t. g_k(x) + ∇g_k·dx ≤ t inside a trust region,
//! solved by clarabel, with forward-difference gradients of every ratio g_k.

use super::objective::{EvalError, Evaluation, Objective};
use super::space::DesignSpace;
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::particleswarm::ParticleSwarm;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use rand_xoshiro::rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

struct SwarmProblem<'a, 'b> {
    objective: &'b Objective<'a>,
    space: &'b DesignSpace,
}

impl CostFunction for SwarmProblem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, ArgminError> {
        match self.objective.evaluate(&self.space.decode(x)) {
            Ok(e) => Ok(e.worst),
            Err(EvalError::Cancelled) => Err(argmin::core::ArgminError::ConditionViolated {
                text: "cancelled".into(),
            }
            .into()),
            // A design the physics cannot evaluate is simply a bad one.
            Err(EvalError::Response(_)) => Ok(f64::MAX),
            Err(EvalError::Search(text)) => {
                Err(argmin::core::ArgminError::ConditionViolated { text }.into())
            }
        }
    }
}

/// Particle swarm over the unit cube: the best point and its worst ratio
/// first, then up to `alternates` other final particles, best first, each
/// at least 0.05 (in the unit cube) from those before it.
pub(crate) fn global_search(
    objective: &Objective,
    space: &DesignSpace,
    seed: u64,
    particles: usize,
    iterations: usize,
    alternates: usize,
) -> Result<Vec<(Vec<f64>, f64)>, EvalError> {
    let d = space.dimension();
    let problem = SwarmProblem { objective, space };
    let solver = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), particles)
        .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(seed));
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(iterations as u64))
        .run();
    if objective.cancel.is_cancelled() {
        return Err(EvalError::Cancelled);
    }
    let result = result.map_err(|e| EvalError::Search(format!("particle swarm: {e}")))?;
    let best = result
        .state()
        .best_individual
        .as_ref()
        .map(|p| (p.position.clone(), p.cost))
        .ok_or_else(|| EvalError::Search("particle swarm returned no particle".into()))?;
    let mut population: Vec<(Vec<f64>, f64)> = result
        .state()
        .population
        .as_ref()
        .map(|pop| pop.iter().map(|p| (p.position.clone(), p.cost)).collect())
        .unwrap_or_default();
    population.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut chosen = vec![best];
    for candidate in population {
        if chosen.len() > alternates {
            break;
        }
        let far = chosen.iter().all(|(x, _)| {
            x.iter()
                .zip(&candidate.0)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                > 0.05
        });
        if far && candidate.1.is_finite() {
            chosen.push(candidate);
        }
    }
    Ok(chosen)
}

/// Trust-region SLP on the robust objective's minimax over the continuous
/// coordinates; discrete
/// coordinates (model, orientation) stay as in `x0`.
pub(crate) fn refine(
    objective: &Objective,
    space: &DesignSpace,
    x0: &[f64],
    max_iterations: usize,
) -> Result<(Vec<f64>, Evaluation), EvalError> {
    let vars = space.continuous();
    let mut x = x0.to_vec();
    let mut current = objective.evaluate_robust(&space.decode(&x))?;
    if vars.is_empty() {
        return Ok((x, current));
    }
    let mut radius = 0.1;
    let h = 1e-4;
    for _ in 0..max_iterations {
        if radius < 1e-4 || current.worst <= 0.0 {
            break;
        }
        // Forward differences of every ratio (one evaluation per coordinate).
        let probes: Result<Vec<(f64, Evaluation)>, EvalError> = vars
            .par_iter()
            .map(|&v| {
                let mut xp = x.clone();
                let step = if x[v] + h <= 1.0 { h } else { -h };
                xp[v] += step;
                Ok((step, objective.evaluate_robust(&space.decode(&xp))?))
            })
            .collect();
        let mut grads: Vec<Vec<f64>> = Vec::with_capacity(vars.len());
        for (step, e) in probes? {
            if e.ratios.len() != current.ratios.len() {
                return Ok((x, current));
            }
            grads.push(
                e.ratios
                    .iter()
                    .zip(&current.ratios)
                    .map(|(a, b)| (a - b) / step)
                    .collect(),
            );
        }
        // Constraints near the worst only: the others cannot become active in one step.
        let active: Vec<usize> = (0..current.ratios.len())
            .filter(|&k| current.ratios[k] >= current.worst - 0.5 * current.worst.max(0.1))
            .collect();
        let Some(dx) = lp_step(&x, &vars, &grads, &current, &active, radius) else {
            radius *= 0.25;
            continue;
        };
        let predicted_worst = active
            .iter()
            .map(|&k| {
                current.ratios[k]
                    + vars
                        .iter()
                        .enumerate()
                        .map(|(i, _)| grads[i][k] * dx[i])
                        .sum::<f64>()
            })
            .fold(f64::MIN, f64::max);
        let mut trial = x.clone();
        for (i, &v) in vars.iter().enumerate() {
            trial[v] = (trial[v] + dx[i]).clamp(0.0, 1.0);
        }
        let eval = objective.evaluate_robust(&space.decode(&trial))?;
        let predicted = current.worst - predicted_worst;
        let actual = current.worst - eval.worst;
        if predicted <= 1e-12 {
            radius *= 0.25;
            continue;
        }
        let rho = actual / predicted;
        if rho > 0.1 && eval.ratios.len() == current.ratios.len() {
            x = trial;
            current = eval;
            if rho > 0.75 {
                radius = (radius * 2.0).min(0.5);
            }
        } else {
            radius *= 0.25;
        }
    }
    Ok((x, current))
}

/// One epigraph LP: variables [dx, t], min t, rows [∇g_k, −1]·z ≤ −g_k,
/// |dx| ≤ radius, 0 ≤ x + dx ≤ 1. None when clarabel does not solve it.
fn lp_step(
    x: &[f64],
    vars: &[usize],
    grads: &[Vec<f64>],
    current: &Evaluation,
    active: &[usize],
    radius: f64,
) -> Option<Vec<f64>> {
    let n = vars.len() + 1;
    let t = vars.len();
    // Scale so the ratios and their gradients are O(1).
    let scale = current.worst.max(1e-6);
    let (mut rows, mut cols, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    for &k in active {
        for (i, g) in grads.iter().enumerate() {
            rows.push(row);
            cols.push(i);
            vals.push(g[k] / scale);
        }
        rows.push(row);
        cols.push(t);
        vals.push(-1.0);
        b.push(-current.ratios[k] / scale);
        row += 1;
    }
    for (i, &v) in vars.iter().enumerate() {
        let upper = radius.min(1.0 - x[v]).max(0.0);
        let lower = radius.min(x[v]).max(0.0);
        rows.push(row);
        cols.push(i);
        vals.push(1.0);
        b.push(upper);
        row += 1;
        rows.push(row);
        cols.push(i);
        vals.push(-1.0);
        b.push(lower);
        row += 1;
    }
    let a = CscMatrix::new_from_triplets(row, n, rows, cols, vals);
    let p = CscMatrix::new(n, n, vec![0; n + 1], vec![], vec![]);
    let mut q = vec![0.0; n];
    q[t] = 1.0;
    let cones = [SupportedConeT::NonnegativeConeT(row)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .ok()?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x[..t].to_vec()),
        _ => None,
    }
}
