//! Two-node Hermite cubic element of the tensioned Euler–Bernoulli beam
//! (thesis eqs. 3.51, 3.60–3.62, with the tension term's decimals made exact
//! and its sign fixed to add stiffness, docs/physics.md §2). DOFs [w₁, θ₁, w₂, θ₂].
//! The same kernels serve the messenger arms (T = 0).

/// A 4×4 element matrix, row-major.
pub(crate) type Mat4 = [[f64; 4]; 4];

/// Consistent mass matrix of an element of length `l_m` and mass per length `mass_kg_m`.
pub(crate) fn consistent_mass(mass_kg_m: f64, l_m: f64) -> Mat4 {
    let c = mass_kg_m * l_m / 420.0;
    let l = l_m;
    scale(
        c,
        [
            [156.0, 22.0 * l, 54.0, -13.0 * l],
            [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
            [54.0, 13.0 * l, 156.0, -22.0 * l],
            [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
        ],
    )
}

/// Bending stiffness matrix EI/l³[…].
pub(crate) fn bending_stiffness(ei_nm2: f64, l_m: f64) -> Mat4 {
    let l = l_m;
    let c = ei_nm2 / (l * l * l);
    scale(
        c,
        [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
        ],
    )
}

/// Geometric (string) stiffness from the tension, T/(30 l)[…] (eq. 3.62 exact).
pub(crate) fn geometric_stiffness(tension_n: f64, l_m: f64) -> Mat4 {
    let l = l_m;
    let c = tension_n / (30.0 * l);
    scale(
        c,
        [
            [36.0, 3.0 * l, -36.0, 3.0 * l],
            [3.0 * l, 4.0 * l * l, -3.0 * l, -l * l],
            [-36.0, -3.0 * l, 36.0, -3.0 * l],
            [3.0 * l, -l * l, -3.0 * l, 4.0 * l * l],
        ],
    )
}

/// Hermite shape functions at local coordinate ξ ∈ [0, l]: w(ξ) = N·q.
pub fn shape(xi_m: f64, l_m: f64) -> [f64; 4] {
    let s = xi_m / l_m;
    let (s2, s3) = (s * s, s * s * s);
    [
        1.0 - 3.0 * s2 + 2.0 * s3,
        l_m * (s - 2.0 * s2 + s3),
        3.0 * s2 - 2.0 * s3,
        l_m * (-s2 + s3),
    ]
}

/// Slopes dN/dξ of the shape functions: θ(ξ) = N'·q.
pub(crate) fn shape_slope(xi_m: f64, l_m: f64) -> [f64; 4] {
    let s = xi_m / l_m;
    let s2 = s * s;
    [
        (-6.0 * s + 6.0 * s2) / l_m,
        1.0 - 4.0 * s + 3.0 * s2,
        (6.0 * s - 6.0 * s2) / l_m,
        -2.0 * s + 3.0 * s2,
    ]
}

/// Four-point Gauss–Legendre rule on [−1, 1] (points, weights): exact for
/// polynomials up to degree 7, so for every product of two cubic shape functions
/// and a linear rigid-body field.
pub(crate) fn gauss4() -> ([f64; 4], [f64; 4]) {
    let a = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let b = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
    let wa = (18.0 + 30f64.sqrt()) / 36.0;
    let wb = (18.0 - 30f64.sqrt()) / 36.0;
    ([-b, -a, a, b], [wb, wa, wa, wb])
}

fn scale(c: f64, mut a: Mat4) -> Mat4 {
    for row in a.iter_mut() {
        for v in row.iter_mut() {
            *v *= c;
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The consistent mass matrix is ∫ m NᵀN dξ: check it by 4-point Gauss quadrature.
    #[test]
    fn consistent_mass_equals_integral_of_shape_functions() {
        let (m, l) = (0.987, 0.37);
        let me = consistent_mass(m, l);
        let (g, w) = gauss4();
        for i in 0..4 {
            for j in 0..4 {
                let mut s = 0.0;
                for (gp, gw) in g.iter().zip(w.iter()) {
                    let xi = 0.5 * l * (1.0 + gp);
                    let n = shape(xi, l);
                    s += 0.5 * l * gw * m * n[i] * n[j];
                }
                assert!((s - me[i][j]).abs() < 1e-12 * m * l, "{i}{j}");
            }
        }
    }

    /// The geometric stiffness is ∫ T N'ᵀN' dξ.
    #[test]
    fn geometric_stiffness_equals_integral_of_slopes() {
        let (t, l) = (17280.0, 0.21);
        let kg = geometric_stiffness(t, l);
        let (g, w) = gauss4();
        for i in 0..4 {
            for j in 0..4 {
                let mut s = 0.0;
                for (gp, gw) in g.iter().zip(w.iter()) {
                    let xi = 0.5 * l * (1.0 + gp);
                    let d = shape_slope(xi, l);
                    s += 0.5 * l * gw * t * d[i] * d[j];
                }
                assert!((s - kg[i][j]).abs() < 1e-9 * t, "{i}{j}");
            }
        }
    }
}
