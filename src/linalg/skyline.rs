//! Symmetric skyline (variable band, or profile) storage and an LDLᵀ
//! factorisation without pivoting, over any [`Scalar`]: f64, Complex64, and
//! lanes of f64 factorised side by side. The conductor model is a 1-D chain
//! with small damper blocks hung on single nodes, so storing each column only
//! from its first non-zero row keeps the factorisation cost near that of a
//! narrow band matrix, where dense storage would cost O(n³).

use super::{Lanes, Scalar};

/// Failures of the skyline routines and of the eigensolver built on them.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum LinalgError {
    /// A pivot of the LDLᵀ factorisation is exactly zero.
    #[error("zero pivot at index {index} of the LDLᵀ factorisation")]
    ZeroPivot { index: usize },
    /// A pivot of the LDLᵀ factorisation is infinite or NaN.
    #[error("non-finite pivot at index {index} of the LDLᵀ factorisation")]
    NonFinite { index: usize },
    /// Two operands have different orders.
    #[error("dimension mismatch: expected {expected}, found {found}")]
    DimensionMismatch { expected: usize, found: usize },
    /// Two matrices of the same order have different profiles.
    #[error("skyline profiles differ")]
    ProfileMismatch,
    /// A column's first stored row lies below its diagonal.
    #[error("invalid skyline profile: first_row[{column}] = {first_row} is after the diagonal")]
    InvalidProfile { column: usize, first_row: usize },
    /// `combine` was given no terms.
    #[error("a linear combination of no matrices")]
    EmptyCombination,
    /// An eigenvalue interval with non-finite or reversed bounds.
    #[error("invalid eigenvalue interval [{lo}, {hi})")]
    InvalidInterval { lo: f64, hi: f64 },
    /// A non-finite shift.
    #[error("invalid shift {sigma}")]
    InvalidShift { sigma: f64 },
    /// An eigenpair did not converge within the iteration budget.
    #[error("eigenpair near {lambda} did not converge (relative residual {residual:e})")]
    NotConverged { lambda: f64, residual: f64 },
    /// Fewer finite eigenvalues than requested could be found.
    #[error("{requested} eigenvalues requested, only {found} finite ones found")]
    TooFewEigenvalues { requested: usize, found: usize },
    /// The caller's cancel token was set (see [`super::cancel`]).
    #[error("cancelled")]
    Cancelled,
}

/// A matrix with profile `found` may meet one with profile `expected`: same
/// order, then same profile.
pub(crate) fn check_same_profile(expected: &[usize], found: &[usize]) -> Result<(), LinalgError> {
    if found.len() != expected.len() {
        return Err(LinalgError::DimensionMismatch {
            expected: expected.len(),
            found: found.len(),
        });
    }
    if found != expected {
        return Err(LinalgError::ProfileMismatch);
    }
    Ok(())
}

/// Symmetric matrix stored by columns of the upper triangle, column `j` from
/// row `first_row[j]` down to the diagonal `j`, contiguously.
#[derive(Debug, Clone, PartialEq)]
pub struct SkylineMatrix<T: Scalar> {
    first_row: Vec<usize>,
    /// Column `j` occupies `vals[col_start[j]..col_start[j + 1]]`; length n + 1.
    col_start: Vec<usize>,
    vals: Vec<T>,
}

fn column_starts(first_row: &[usize]) -> Result<Vec<usize>, LinalgError> {
    let mut col_start = Vec::with_capacity(first_row.len() + 1);
    let mut total = 0usize;
    col_start.push(0);
    for (j, &f) in first_row.iter().enumerate() {
        if f > j {
            return Err(LinalgError::InvalidProfile {
                column: j,
                first_row: f,
            });
        }
        total += j - f + 1;
        col_start.push(total);
    }
    Ok(col_start)
}

impl<T: Scalar> SkylineMatrix<T> {
    /// Zero matrix with the given profile; `first_row[j] <= j` is required.
    pub fn from_profile(first_row: Vec<usize>) -> Result<Self, LinalgError> {
        let col_start = column_starts(&first_row)?;
        let nnz = *col_start.last().unwrap_or(&0);
        Ok(Self {
            first_row,
            col_start,
            vals: vec![T::zero(); nnz],
        })
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.first_row.len()
    }

    /// First stored row of column `j`.
    #[cfg(test)]
    pub(crate) fn first_row(&self, j: usize) -> usize {
        self.first_row[j]
    }

    /// Stored part of column `j` of the upper triangle, rows `first_row(j)..=j`.
    pub(crate) fn column(&self, j: usize) -> &[T] {
        &self.vals[self.col_start[j]..self.col_start[j + 1]]
    }

    /// Diagonal entry `j`.
    pub(crate) fn diag(&self, j: usize) -> T {
        self.vals[self.col_start[j + 1] - 1]
    }

    /// Where entry (i, j), in either triangle, is stored; None outside the profile.
    ///
    /// # Panics
    /// If `i` or `j` is not below `n()`.
    fn position(&self, i: usize, j: usize) -> Option<usize> {
        let (r, c) = (i.min(j), i.max(j));
        assert!(
            c < self.n(),
            "index ({i}, {j}) out of range for order {}",
            self.n()
        );
        let f = self.first_row[c];
        (r >= f).then(|| self.col_start[c] + (r - f))
    }

    /// Entry (i, j) in either triangle; zero outside the profile.
    ///
    /// # Panics
    /// If `i` or `j` is not below `n()`.
    #[cfg(test)]
    pub(crate) fn get(&self, i: usize, j: usize) -> T {
        self.position(i, j).map_or(T::zero(), |p| self.vals[p])
    }

    /// Adds `v` to entry (i, j) (and so to (j, i)); indices in either order.
    ///
    /// # Panics
    /// If the entry lies outside the profile or the matrix: the assembler sizes
    /// the profile, so this is a programming error.
    pub fn add(&mut self, i: usize, j: usize, v: T) {
        let Some(p) = self.position(i, j) else {
            let c = i.max(j);
            let f = self.first_row[c];
            panic!(
                "entry ({i}, {j}) is outside the skyline profile (column {c} starts at row {f})"
            );
        };
        self.vals[p] += v;
    }

    /// Sets every stored entry to zero, keeping the profile (for reassembly).
    #[cfg(test)]
    pub(crate) fn fill_zero(&mut self) {
        self.vals.fill(T::zero());
    }

    /// y = A x.
    ///
    /// # Panics
    /// If `x.len() != n()`.
    pub fn mul_vec(&self, x: &[T]) -> Vec<T> {
        let mut y = vec![T::zero(); self.n()];
        self.mul_vec_into(x, &mut y);
        y
    }

    /// y = A x into an existing vector.
    ///
    /// # Panics
    /// If `x` or `y` does not have length `n()`.
    pub(crate) fn mul_vec_into(&self, x: &[T], y: &mut [T]) {
        self.product_into(x, y, |a| a, |xi| xi);
    }

    /// The one skyline mat-vec: y = A' x' where each stored entry a of A
    /// enters as `entry(a)` and each x_i as `arg(x_i)`, column by column (the
    /// column's dot product with x, and x_j times the column, in one pass).
    ///
    /// # Panics
    /// If `x` or `y` does not have length `n()`.
    #[inline]
    fn product_into<X: Scalar>(
        &self,
        x: &[X],
        y: &mut [X],
        entry: impl Fn(T) -> X,
        arg: impl Fn(X) -> X,
    ) {
        let n = self.n();
        assert_eq!(x.len(), n, "mul_vec: x has the wrong length");
        assert_eq!(y.len(), n, "mul_vec: y has the wrong length");
        y.fill(X::zero());
        for j in 0..n {
            let f = self.first_row[j];
            let (off, diag) = self.column(j).split_at(j - f);
            let xj = arg(x[j]);
            let mut s = entry(diag[0]) * xj;
            for ((yi, &a), &xi) in y[f..j].iter_mut().zip(off).zip(&x[f..j]) {
                s += entry(a) * arg(xi);
                *yi += entry(a) * xj;
            }
            y[j] += s;
        }
    }

    /// Whether `other` has the same order and profile.
    #[cfg(test)]
    pub(crate) fn same_profile<U: Scalar>(&self, other: &SkylineMatrix<U>) -> bool {
        self.first_row == other.first_row
    }

    /// The profile, `first_row[j]` for every column.
    pub(crate) fn first_rows(&self) -> &[usize] {
        &self.first_row
    }

    /// Number of stored entries (upper triangle including the diagonal).
    pub(crate) fn nnz(&self) -> usize {
        self.vals.len()
    }
}

impl SkylineMatrix<f64> {
    /// y = |A| |x| (entrywise moduli), the scale of rounding errors in A x.
    pub(crate) fn abs_mul_vec_into(&self, x: &[f64], y: &mut [f64]) {
        self.product_into(x, y, f64::abs, f64::abs);
    }

    /// Lane l of y = A times lane l of x.
    pub(crate) fn mul_lanes_into<const L: usize>(&self, x: &[Lanes<L>], y: &mut [Lanes<L>]) {
        self.product_into(x, y, Lanes::splat, |xi| xi);
    }
}

/// Profile of an assembly: `first_row[j]` is the smallest DOF sharing an
/// element with DOF `j` (or `j` itself).
///
/// # Panics
/// If an element lists a DOF not below `n` (a defect of the caller's DOF map).
pub(crate) fn profile_from_elements<'a, I>(n: usize, elements: I) -> Vec<usize>
where
    I: IntoIterator<Item = &'a [usize]>,
{
    let mut first_row: Vec<usize> = (0..n).collect();
    for dofs in elements {
        let Some(&lowest) = dofs.iter().min() else {
            continue;
        };
        for &d in dofs {
            assert!(d < n, "element DOF {d} out of range for order {n}");
            first_row[d] = first_row[d].min(lowest);
        }
    }
    first_row
}

/// The terms of a combination are non-empty and share one profile.
fn check_terms<T: Scalar>(terms: &[(T, &SkylineMatrix<f64>)]) -> Result<(), LinalgError> {
    let (_, first) = terms.first().ok_or(LinalgError::EmptyCombination)?;
    for (_, b) in &terms[1..] {
        check_same_profile(&first.first_row, &b.first_row)?;
    }
    Ok(())
}

/// Stored entry `p` of Σ c_t B_t (non-empty terms sharing one profile), as
/// the factorisation sweep reads it; `combine` forms every entry the same way.
#[inline(always)]
fn combined_entry<T: Scalar>(terms: &[(T, &SkylineMatrix<f64>)], p: usize) -> T {
    let (c0, b0) = terms[0];
    let mut v = c0 * T::from_f64(b0.vals[p]);
    for &(c, b) in &terms[1..] {
        v += c * T::from_f64(b.vals[p]);
    }
    v
}

/// Σ c_t B_t over T for real matrices with one profile (K − σM, K(1 + iη) − ω²M).
pub fn combine<T: Scalar>(
    terms: &[(T, &SkylineMatrix<f64>)],
) -> Result<SkylineMatrix<T>, LinalgError> {
    check_terms(terms)?;
    let b0 = terms[0].1;
    // Term by term over whole columns (faster than entry by entry), each
    // entry summed in the order of `combined_entry`.
    let (c0, _) = terms[0];
    let mut vals: Vec<T> = b0.vals.iter().map(|&v| c0 * T::from_f64(v)).collect();
    for &(c, b) in &terms[1..] {
        for (o, &v) in vals.iter_mut().zip(&b.vals) {
            *o += c * T::from_f64(v);
        }
    }
    Ok(SkylineMatrix {
        first_row: b0.first_row.clone(),
        col_start: b0.col_start.clone(),
        vals,
    })
}

#[inline]
fn dot<T: Scalar>(a: &[T], b: &[T]) -> T {
    let mut s = T::zero();
    for (&x, &y) in a.iter().zip(b) {
        s += x * y;
    }
    s
}

/// Whether a pivot can be divided by: finite and not exactly zero.
#[inline]
fn usable<S: Scalar>(d: S) -> bool {
    d.is_finite() & (d != S::zero())
}

/// The first pivot that is not usable, as an error.
fn pivot_failure<S: Scalar>(pivots: impl IntoIterator<Item = S>) -> Option<LinalgError> {
    let (index, d) = pivots.into_iter().enumerate().find(|&(_, d)| !usable(d))?;
    Some(if d.is_finite() {
        LinalgError::ZeroPivot { index }
    } else {
        LinalgError::NonFinite { index }
    })
}

/// A = L D Lᵀ with L unit lower triangular (stored as Lᵀ in A's profile) and
/// D diagonal. Complex matrices are treated as symmetric, not Hermitian. Over
/// `Lanes` each lane is a factorisation of its own.
#[derive(Debug, Clone)]
pub struct LdlFactor<T: Scalar> {
    first_row: Vec<usize>,
    col_start: Vec<usize>,
    /// Column j: U = Lᵀ in rows first_row[j]..j (the diagonal slot unused).
    u: Vec<T>,
    d: Vec<T>,
    dinv: Vec<T>,
    /// False until a factorisation into this storage has succeeded (over
    /// lanes: has run, a failed lane holding garbage).
    valid: bool,
}

impl<T: Scalar> LdlFactor<T> {
    /// Storage for factorising matrices with `a`'s profile, not yet a factor:
    /// fill it with `refactor`, `refactor_combination_unchecked` or, over
    /// lanes, `factor_shifts`.
    pub(crate) fn workspace<U: Scalar>(a: &SkylineMatrix<U>) -> Self {
        let n = a.n();
        Self {
            first_row: a.first_row.clone(),
            col_start: a.col_start.clone(),
            u: vec![T::zero(); a.nnz()],
            d: vec![T::zero(); n],
            dinv: vec![T::zero(); n],
            valid: false,
        }
    }

    /// Factorises the matrix `entry` gives (see `factor_columns`) and returns
    /// the first failing pivot of each of its `L` lanes (`L` = `T::LANES`).
    fn factor_checked<const L: usize>(
        &mut self,
        entry: impl Fn(usize) -> T,
    ) -> [Option<LinalgError>; L] {
        debug_assert_eq!(L, T::LANES);
        // Off the latency chain of the sweep: only whether each lane failed.
        let mut fine = [true; L];
        self.factor_columns(entry, |dj| {
            for (l, fine) in fine.iter_mut().enumerate() {
                *fine &= usable(dj.lane(l));
            }
        });
        std::array::from_fn(|l| {
            if fine[l] {
                None
            } else {
                self.failure_in_lane(l)
            }
        })
    }

    /// `factor_checked` of Σ c_t B_t, each entry combined as the sweep reaches it.
    fn factor_combination<const L: usize>(
        &mut self,
        terms: &[(T, &SkylineMatrix<f64>)],
    ) -> [Option<LinalgError>; L] {
        debug_assert!(terms.iter().all(|(_, b)| b.first_row == self.first_row));
        self.factor_checked(|p| combined_entry(terms, p))
    }

    /// The first pivot of lane `l` that is exactly zero or not finite.
    fn failure_in_lane(&self, l: usize) -> Option<LinalgError> {
        pivot_failure(self.d.iter().map(|d| d.lane(l)))
    }

    /// The one LDLᵀ kernel: Crout (active column) factorisation, column by
    /// column, of the matrix whose stored entry p (in the order of `vals`) is
    /// `entry(p)`; cost Σ (column height)². Columns of height ≤ 4 (the bare
    /// conductor) take an unrolled path, taller ones (dampers) the general one.
    /// Each pivot is shown to `pivot` and stored: a failing one makes the
    /// later columns garbage.
    #[inline]
    fn factor_columns(&mut self, entry: impl Fn(usize) -> T, mut pivot: impl FnMut(T)) {
        let Self {
            first_row,
            col_start,
            u,
            d,
            dinv,
            ..
        } = self;
        let mut window = Window::new();
        for j in 0..d.len() {
            let fj = first_row[j];
            let h = j - fj;
            let base = col_start[j];
            let (prev, rest) = u.split_at_mut(base);
            let g = &mut rest[..h];
            let a = |t: usize| entry(base + t);
            let dj = if j >= 3 && h <= 3 {
                window.short_column(g, a)
            } else {
                for (t, gt) in g.iter_mut().enumerate() {
                    *gt = a(t);
                }
                eliminate_shared_rows(prev, g, first_row, col_start, fj);
                let dj = scale_rows_and_pivot(g, a(h), &dinv[fj..j]);
                window.after_tall_column(g, fj, j);
                dj
            };
            pivot(dj);
            d[j] = dj;
            let inv = T::one() / dj;
            dinv[j] = inv;
            window.push_reciprocal(inv);
        }
    }

    /// Order of the factorised matrix.
    pub(crate) fn n(&self) -> usize {
        self.d.len()
    }

    /// Overwrites `b` with A⁻¹ b.
    ///
    /// # Panics
    /// If `b.len() != n()`, or if the last factorisation into this storage failed.
    pub fn solve_in_place(&self, b: &mut [T]) {
        assert!(
            self.valid,
            "solve with an LdlFactor whose factorisation failed"
        );
        assert_eq!(
            b.len(),
            self.n(),
            "solve: right-hand side has the wrong length"
        );
        self.forward_substitute(b);
        for (bj, &di) in b.iter_mut().zip(&self.dinv) {
            *bj = *bj * di;
        }
        self.back_substitute(b);
    }

    /// L z = b in place: z_j = b_j − Σ U_ij z_i.
    fn forward_substitute(&self, b: &mut [T]) {
        let (fr, cs) = (&self.first_row, &self.col_start);
        for j in 1..self.n() {
            let fj = fr[j];
            if fj < j {
                // The z_{j−1} term last: it is the one just computed.
                let (head, tail) = b.split_at_mut(j);
                let col = &self.u[cs[j]..cs[j] + (j - fj)];
                let s = dot(&col[..j - 1 - fj], &head[fj..j - 1]);
                tail[0] = (tail[0] - s) - col[j - 1 - fj] * head[j - 1];
            }
        }
    }

    /// Lᵀ x = y in place, column-wise from the last.
    fn back_substitute(&self, b: &mut [T]) {
        let (fr, cs) = (&self.first_row, &self.col_start);
        for j in (0..self.n()).rev() {
            let fj = fr[j];
            let xj = b[j];
            let col = &self.u[cs[j]..cs[j] + (j - fj)];
            for (bi, &uij) in b[fj..j].iter_mut().zip(col) {
                *bi -= uij * xj;
            }
        }
    }

    /// A⁻¹ b.
    pub fn solve(&self, b: &[T]) -> Vec<T> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x);
        x
    }

    /// The pivots D.
    #[cfg(test)]
    pub(crate) fn diagonal(&self) -> &[T] {
        &self.d
    }
}

/// The factorisation of one matrix at a time (f64, Complex64).
impl<T: Scalar<Lane = T>> LdlFactor<T> {
    /// A = L D Lᵀ without pivoting. A pivot that is exactly zero or not finite
    /// is an error carrying its index (a caller with a shift can nudge it).
    pub fn factor(a: &SkylineMatrix<T>) -> Result<Self, LinalgError> {
        let mut f = Self::workspace(a);
        f.refactor(a)?;
        Ok(f)
    }

    /// Factorises `a` into this storage; `a` must have the same profile.
    /// After an error the factor is unusable until a later success.
    pub(crate) fn refactor(&mut self, a: &SkylineMatrix<T>) -> Result<(), LinalgError> {
        check_same_profile(&self.first_row, &a.first_row)?;
        let [failure] = self.factor_checked(|p| a.vals[p]);
        self.outcome(failure)
    }

    /// Factorises Σ c_t B_t into this storage without forming it separately.
    #[cfg(test)]
    pub(crate) fn refactor_combination(
        &mut self,
        terms: &[(T, &SkylineMatrix<f64>)],
    ) -> Result<(), LinalgError> {
        check_terms(terms)?;
        check_same_profile(&self.first_row, &terms[0].1.first_row)?;
        self.refactor_combination_unchecked(terms)
    }

    /// As `refactor_combination`, the profiles already known to agree.
    pub(crate) fn refactor_combination_unchecked(
        &mut self,
        terms: &[(T, &SkylineMatrix<f64>)],
    ) -> Result<(), LinalgError> {
        let [failure] = self.factor_combination(terms);
        self.outcome(failure)
    }

    /// The factor is usable only after a factorisation without failure.
    fn outcome(&mut self, failure: Option<LinalgError>) -> Result<(), LinalgError> {
        self.valid = failure.is_none();
        failure.map_or(Ok(()), Err)
    }
}

impl<T: Scalar<Lane = f64>> LdlFactor<T> {
    /// Negative pivots of each of the first `L` lanes, in one pass: by
    /// Sylvester's law of inertia, the number of negative eigenvalues of the
    /// lane's matrix.
    fn negative_pivots_per_lane<const L: usize>(&self) -> [usize; L] {
        let mut negative = [0; L];
        for d in &self.d {
            for (l, count) in negative.iter_mut().enumerate() {
                *count += usize::from(d.lane(l) < 0.0);
            }
        }
        negative
    }
}

impl LdlFactor<f64> {
    /// Number of negative pivots: by Sylvester's law of inertia, the number of
    /// negative eigenvalues of the factorised matrix.
    pub(crate) fn negative_pivots(&self) -> usize {
        let [negative] = self.negative_pivots_per_lane();
        negative
    }
}

impl<const L: usize> LdlFactor<Lanes<L>> {
    /// Factorises K − shifts[l] M in lane l (K and M with this profile), and
    /// returns the first failing pivot of each lane. A failed lane's values
    /// are garbage, the other lanes are unaffected and can be solved with.
    pub(crate) fn factor_shifts(
        &mut self,
        k: &SkylineMatrix<f64>,
        m: &SkylineMatrix<f64>,
        shifts: &[f64; L],
    ) -> [Option<LinalgError>; L] {
        let minus = Lanes(shifts.map(|s| -s));
        let failures = self.factor_combination(&[(Lanes::splat(1.0), k), (minus, m)]);
        self.valid = true;
        failures
    }

    /// Negative pivots of each lane's last factorisation.
    pub(crate) fn negative_pivots(&self) -> [usize; L] {
        self.negative_pivots_per_lane()
    }
}

/// What a short column needs from the two columns before it, kept in
/// registers across the sweep: p1 = U(c−1, c) and p2 = U(c−2, c) of the
/// previous columns c, and the last three reciprocal pivots.
struct Window<T> {
    p1_jm2: T,
    p1_jm1: T,
    p2_jm1: T,
    r3: T,
    r2: T,
    r1: T,
}

impl<T: Scalar> Window<T> {
    fn new() -> Self {
        let zero = T::zero();
        Self {
            p1_jm2: zero,
            p1_jm1: zero,
            p2_jm1: zero,
            r3: zero,
            r2: zero,
            r1: zero,
        }
    }

    /// Column j ≥ 3 of height h = `g.len()` ≤ 3, entry t of its stored part
    /// `a(t)`, over the window of the three rows above the diagonal (rows
    /// above the column's first are zero): writes U_ij into `g` and returns
    /// the pivot D_j.
    #[inline(always)]
    fn short_column(&mut self, g: &mut [T], a: impl Fn(usize) -> T) -> T {
        let zero = T::zero();
        let h = g.len();
        let (g0, a1, a2) = match h {
            3 => (a(0), a(1), a(2)),
            2 => (zero, a(0), a(1)),
            1 => (zero, zero, a(0)),
            _ => (zero, zero, zero),
        };
        let a_jj = a(h);
        let g1 = a1 - self.p1_jm2 * g0;
        let g2 = (a2 - self.p2_jm1 * g0) - self.p1_jm1 * g1;
        let (u0, u1, u2) = (g0 * self.r3, g1 * self.r2, g2 * self.r1);
        let dj = ((a_jj - u0 * g0) - u1 * g1) - (g2 * g2) * self.r1;
        match g {
            [x, y, z] => (*x, *y, *z) = (u0, u1, u2),
            [y, z] => (*y, *z) = (u1, u2),
            [z] => *z = u2,
            _ => {}
        }
        (self.p1_jm2, self.p1_jm1, self.p2_jm1) = (self.p1_jm1, u2, u1);
        dj
    }

    /// Takes p1 and p2 from column j (its U values `g` from row `fj` on),
    /// factorised by the general path.
    #[inline(always)]
    fn after_tall_column(&mut self, g: &[T], fj: usize, j: usize) {
        let zero = T::zero();
        let entry = |r: usize| if r >= fj { g[r - fj] } else { zero };
        let p1 = if j >= 1 { entry(j - 1) } else { zero };
        let p2 = if j >= 2 { entry(j - 2) } else { zero };
        (self.p1_jm2, self.p1_jm1, self.p2_jm1) = (self.p1_jm1, p1, p2);
    }

    #[inline(always)]
    fn push_reciprocal(&mut self, inv: T) {
        (self.r3, self.r2, self.r1) = (self.r2, self.r1, inv);
    }
}

/// General path, first half: g_i = a_ij − Σ_k U_ki g_k over the rows k from
/// max(f_i, f_j) to i − 1 that column i shares with column j (so g_i = D_i U_ij),
/// for the rows i of `g` below its first; `prev` holds the finished columns.
#[inline(always)]
fn eliminate_shared_rows<T: Scalar>(
    prev: &[T],
    g: &mut [T],
    first_row: &[usize],
    col_start: &[usize],
    fj: usize,
) {
    for i in (fj + 1)..(fj + g.len()) {
        let fi = first_row[i];
        let lo = fi.max(fj);
        if lo < i {
            let ci = &prev[col_start[i] + (lo - fi)..col_start[i] + (i - fi)];
            let (gk, gi) = g.split_at_mut(i - fj);
            gi[0] -= dot(ci, &gk[lo - fj..]);
        }
    }
}

/// General path, second half: U_ij = g_i / D_i (`dinv` the reciprocal pivots
/// of the rows of `g`) and the pivot D_j = a_jj − Σ U_ij g_i, returned. The
/// term of row j − 1, which waits for the previous pivot, comes last (a
/// shorter latency chain).
#[inline(always)]
fn scale_rows_and_pivot<T: Scalar>(g: &mut [T], a_jj: T, dinv: &[T]) -> T {
    let mut d = a_jj;
    if let Some((last, rest)) = g.split_last_mut() {
        let mut s = T::zero();
        for (gv, &di) in rest.iter_mut().zip(dinv) {
            let uij = *gv * di;
            s += uij * *gv;
            *gv = uij;
        }
        let gl = *last;
        let di = dinv[dinv.len() - 1];
        d = (d - s) - (gl * gl) * di;
        *last = gl * di;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use num_complex::Complex64;

    // Small deterministic generator for test matrices.
    use crate::linalg::splitmix::SplitMix64 as Rng;

    /// A profile with mostly height 1..=4 and a few tall columns.
    fn random_profile(rng: &mut Rng, n: usize) -> Vec<usize> {
        (0..n)
            .map(|j| {
                let h = if rng.below(10) == 0 {
                    rng.below(20)
                } else {
                    rng.below(4)
                };
                j.saturating_sub(h)
            })
            .collect()
    }

    /// Random symmetric real matrix on `profile`, diagonal shifted by `diag`.
    fn random_real(rng: &mut Rng, profile: Vec<usize>, diag: f64) -> SkylineMatrix<f64> {
        let mut a = SkylineMatrix::from_profile(profile).unwrap();
        for j in 0..a.n() {
            for i in a.first_row(j)..=j {
                let v = rng.uniform();
                a.add(i, j, if i == j { v + diag } else { v });
            }
        }
        a
    }

    fn dense<T: Scalar + nalgebra::Scalar>(a: &SkylineMatrix<T>) -> DMatrix<T> {
        DMatrix::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
    }

    fn rel_residual<T: Scalar>(a: &SkylineMatrix<T>, x: &[T], b: &[T]) -> f64 {
        let ax = a.mul_vec(x);
        let num: f64 = ax
            .iter()
            .zip(b)
            .map(|(&p, &q)| (p - q).modulus().powi(2))
            .sum();
        let den: f64 = b.iter().map(|v| v.modulus().powi(2)).sum();
        (num / den).sqrt()
    }

    #[test]
    fn ldl_solve_matches_dense_lu_real_nonuniform_profile() {
        let mut rng = Rng(1);
        for &n in &[1usize, 2, 7, 60, 250] {
            let profile = random_profile(&mut rng, n);
            // Indefinite (diagonal shift within the spectrum) but generically non-singular.
            let a = random_real(&mut rng, profile, 0.3);
            let b: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
            let f = LdlFactor::factor(&a).unwrap();
            let x = f.solve(&b);
            let xd = dense(&a).lu().solve(&DVector::from_vec(b.clone())).unwrap();
            let err = x
                .iter()
                .zip(xd.iter())
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            let scale = xd.amax();
            assert!(
                err <= 1e-8 * scale,
                "n={n}: |x - x_lu| = {err}, |x| = {scale}"
            );
            assert!(rel_residual(&a, &x, &b) < 1e-10, "n={n}");
        }
    }

    #[test]
    fn ldl_solve_matches_dense_lu_complex_symmetric() {
        let mut rng = Rng(2);
        for &n in &[3usize, 40, 200] {
            let profile = random_profile(&mut rng, n);
            let re = random_real(&mut rng, profile.clone(), 2.0);
            let im = random_real(&mut rng, profile, 0.5);
            // A = Re + i Im: complex symmetric, not Hermitian.
            let a = combine(&[
                (Complex64::new(1.0, 0.0), &re),
                (Complex64::new(0.0, 1.0), &im),
            ])
            .unwrap();
            assert_eq!(a.get(0, 1), a.get(1, 0));
            let b: Vec<Complex64> = (0..n)
                .map(|_| Complex64::new(rng.uniform(), rng.uniform()))
                .collect();
            let f = LdlFactor::factor(&a).unwrap();
            let x = f.solve(&b);
            let xd = dense(&a).lu().solve(&DVector::from_vec(b.clone())).unwrap();
            let scale = xd.iter().map(|v| v.norm()).fold(0.0, f64::max);
            let err = x
                .iter()
                .zip(xd.iter())
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max);
            assert!(err <= 1e-9 * scale, "n={n}: err {err}");
            assert!(rel_residual(&a, &x, &b) < 1e-10, "n={n}");
        }
    }

    #[test]
    fn negative_pivots_match_dense_negative_eigenvalue_count() {
        let mut rng = Rng(3);
        for trial in 0..20 {
            let n = 5 + rng.below(120);
            let profile = random_profile(&mut rng, n);
            let shift = 2.0 * rng.uniform();
            let a = random_real(&mut rng, profile, shift);
            let f = LdlFactor::factor(&a).unwrap();
            let eig = nalgebra::SymmetricEigen::new(dense(&a));
            let negative = eig.eigenvalues.iter().filter(|&&l| l < 0.0).count();
            assert_eq!(f.negative_pivots(), negative, "trial {trial}, n={n}");
        }
    }

    #[test]
    fn factor_of_exact_zero_pivot_is_an_error() {
        // [[0, 1], [1, 0]]: the first pivot is exactly zero.
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0, 0]).unwrap();
        a.add(0, 1, 1.0);
        assert_eq!(
            LdlFactor::factor(&a).unwrap_err(),
            LinalgError::ZeroPivot { index: 0 }
        );
        // [[1, 1], [1, 1]]: the second pivot is 1 − 1 = 0.
        let mut b = SkylineMatrix::<f64>::from_profile(vec![0, 0]).unwrap();
        b.add(0, 0, 1.0);
        b.add(0, 1, 1.0);
        b.add(1, 1, 1.0);
        assert_eq!(
            LdlFactor::factor(&b).unwrap_err(),
            LinalgError::ZeroPivot { index: 1 }
        );
        let c = combine(&[(Complex64::new(0.0, 2.0), &b)]).unwrap();
        assert_eq!(
            LdlFactor::factor(&c).unwrap_err(),
            LinalgError::ZeroPivot { index: 1 }
        );
    }

    #[test]
    fn factor_of_nan_entry_reports_non_finite_pivot() {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0, 0, 1]).unwrap();
        for j in 0..3 {
            a.add(j, j, 4.0);
        }
        a.add(1, 2, f64::NAN);
        assert_eq!(
            LdlFactor::factor(&a).unwrap_err(),
            LinalgError::NonFinite { index: 2 }
        );
    }

    #[test]
    #[should_panic(expected = "factorisation failed")]
    fn solve_after_failed_refactor_panics() {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0, 0]).unwrap();
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        let mut f = LdlFactor::factor(&a).unwrap();
        a.add(0, 0, -1.0);
        assert!(f.refactor(&a).is_err());
        f.solve(&[1.0, 1.0]);
    }

    #[test]
    fn from_profile_rejects_first_row_after_diagonal() {
        assert_eq!(
            SkylineMatrix::<f64>::from_profile(vec![0, 0, 3]).unwrap_err(),
            LinalgError::InvalidProfile {
                column: 2,
                first_row: 3
            }
        );
        let empty = SkylineMatrix::<f64>::from_profile(vec![]).unwrap();
        assert_eq!((empty.n(), empty.nnz()), (0, 0));
    }

    #[test]
    fn get_and_add_are_symmetric_and_zero_outside_profile() {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0, 0, 2, 1]).unwrap();
        assert_eq!(a.nnz(), 1 + 2 + 1 + 3);
        a.add(3, 1, 2.5);
        a.add(1, 3, 0.5);
        a.add(2, 2, -1.0);
        assert_eq!(a.get(1, 3), 3.0);
        assert_eq!(a.get(3, 1), 3.0);
        assert_eq!(a.diag(2), -1.0);
        assert_eq!(a.get(0, 3), 0.0);
        assert_eq!(a.get(2, 0), 0.0);
        assert_eq!(a.column(3), &[3.0, 0.0, 0.0]);
        a.fill_zero();
        assert_eq!(a.get(1, 3), 0.0);
    }

    #[test]
    #[should_panic(expected = "outside the skyline profile")]
    fn add_outside_profile_panics() {
        let mut a = SkylineMatrix::<f64>::from_profile(vec![0, 1, 1]).unwrap();
        a.add(2, 0, 1.0);
    }

    #[test]
    fn mul_vec_matches_dense_product() {
        let mut rng = Rng(4);
        let n = 90;
        let profile = random_profile(&mut rng, n);
        let a = random_real(&mut rng, profile, 0.0);
        let x: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
        let y = a.mul_vec(&x);
        let yd = dense(&a) * DVector::from_vec(x.clone());
        for (p, q) in y.iter().zip(yd.iter()) {
            assert!((p - q).abs() < 1e-13);
        }
        let mut ya = vec![0.0; n];
        a.abs_mul_vec_into(&x, &mut ya);
        let yad = dense(&a).abs() * DVector::from_iterator(n, x.iter().map(|v| v.abs()));
        for (p, q) in ya.iter().zip(yad.iter()) {
            assert!((p - q).abs() < 1e-13);
        }
    }

    #[test]
    fn combine_is_entrywise_and_checks_profiles() {
        let mut rng = Rng(5);
        let profile = random_profile(&mut rng, 30);
        let k = random_real(&mut rng, profile.clone(), 1.0);
        let m = random_real(&mut rng, profile, 1.0);
        let eta = 0.02;
        let w2 = 3.0;
        let c = combine(&[
            (Complex64::new(1.0, eta), &k),
            (Complex64::new(-w2, 0.0), &m),
        ])
        .unwrap();
        assert!(c.same_profile(&k));
        for j in 0..30 {
            for i in 0..30 {
                let want = Complex64::new(1.0, eta) * k.get(i, j) - w2 * m.get(i, j);
                assert!((c.get(i, j) - want).norm() < 1e-15);
            }
        }
        let other = SkylineMatrix::<f64>::from_profile((0..30).collect()).unwrap();
        assert_eq!(
            combine(&[(1.0, &k), (1.0, &other)]).unwrap_err(),
            LinalgError::ProfileMismatch
        );
        let short = SkylineMatrix::<f64>::from_profile(vec![0]).unwrap();
        assert_eq!(
            combine(&[(1.0, &k), (1.0, &short)]).unwrap_err(),
            LinalgError::DimensionMismatch {
                expected: 30,
                found: 1
            }
        );
        assert_eq!(
            combine::<f64>(&[]).unwrap_err(),
            LinalgError::EmptyCombination
        );
    }

    #[test]
    fn refactor_into_workspace_equals_fresh_factor() {
        let mut rng = Rng(6);
        let profile = random_profile(&mut rng, 80);
        let k = random_real(&mut rng, profile.clone(), 4.0);
        let m = random_real(&mut rng, profile, 4.0);
        let mut ws = LdlFactor::<f64>::workspace(&k);
        for sigma in [0.0, 0.7, -1.3] {
            ws.refactor_combination(&[(1.0, &k), (-sigma, &m)]).unwrap();
            let fresh = LdlFactor::factor(&combine(&[(1.0, &k), (-sigma, &m)]).unwrap()).unwrap();
            assert_eq!(ws.diagonal(), fresh.diagonal());
            let b: Vec<f64> = (0..80).map(|_| rng.uniform()).collect();
            assert_eq!(ws.solve(&b), fresh.solve(&b));
        }
        let other = SkylineMatrix::<f64>::from_profile((0..80).collect()).unwrap();
        assert_eq!(
            ws.refactor(&other).unwrap_err(),
            LinalgError::ProfileMismatch
        );
    }

    #[test]
    fn shift_lanes_agree_with_scalar_factor_and_solve() {
        let mut rng = Rng(8);
        for n in [1usize, 2, 3, 4, 5, 9, 40, 150] {
            // Mixed heights: the unrolled short-column paths and the general one.
            let profile = random_profile(&mut rng, n);
            let k = random_real(&mut rng, profile.clone(), 3.0);
            let m = random_real(&mut rng, profile, 3.0);
            let shifts = [0.0, 0.4, -0.9, 1.7];
            let mut lanes = LdlFactor::<Lanes<4>>::workspace(&k);
            let errors = lanes.factor_shifts(&k, &m, &shifts);
            let mut rhs = vec![Lanes([0.0; 4]); n];
            for row in rhs.iter_mut() {
                for v in row.0.iter_mut() {
                    *v = rng.uniform();
                }
            }
            let mut x = rhs.clone();
            lanes.solve_in_place(&mut x);
            for (l, &sigma) in shifts.iter().enumerate() {
                assert!(errors[l].is_none(), "n={n} lane {l}");
                let f = LdlFactor::factor(&combine(&[(1.0, &k), (-sigma, &m)]).unwrap()).unwrap();
                assert_eq!(
                    lanes.negative_pivots()[l],
                    f.negative_pivots(),
                    "n={n} lane {l}"
                );
                let b: Vec<f64> = rhs.iter().map(|r| r[l]).collect();
                let want = f.solve(&b);
                let scale = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                for (row, w) in x.iter().zip(&want) {
                    assert!((row[l] - w).abs() <= 1e-9 * scale, "n={n} lane {l}");
                }
            }
            let mut y = vec![Lanes([0.0; 4]); n];
            k.mul_lanes_into(&rhs, &mut y);
            for l in 0..4 {
                let b: Vec<f64> = rhs.iter().map(|r| r[l]).collect();
                for (row, w) in y.iter().zip(k.mul_vec(&b)) {
                    assert!((row[l] - w).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn shift_lanes_report_failed_lanes_only() {
        // K − σM = diag(1 − σ, 2 − σ, 3 − σ, 4 − σ) with a tridiagonal profile.
        let mut k = SkylineMatrix::<f64>::from_profile(vec![0, 0, 1, 2]).unwrap();
        let mut m = SkylineMatrix::<f64>::from_profile(vec![0, 0, 1, 2]).unwrap();
        for j in 0..4 {
            k.add(j, j, (j + 1) as f64);
            m.add(j, j, 1.0);
        }
        let mut lanes = LdlFactor::<Lanes<4>>::workspace(&k);
        let errors = lanes.factor_shifts(&k, &m, &[2.0, 2.5, f64::NAN, 0.0]);
        assert_eq!(errors[0], Some(LinalgError::ZeroPivot { index: 1 }));
        assert_eq!(errors[1], None);
        assert_eq!(errors[2], Some(LinalgError::NonFinite { index: 0 }));
        assert_eq!(errors[3], None);
        assert_eq!(lanes.negative_pivots()[1], 2);
        assert_eq!(lanes.negative_pivots()[3], 0);
    }

    #[test]
    fn profile_from_elements_takes_lowest_coupled_dof() {
        let elements: [&[usize]; 3] = [&[0, 1, 2, 3], &[2, 3, 4, 5], &[3, 6, 7]];
        let p = profile_from_elements(8, elements);
        assert_eq!(p, vec![0, 0, 0, 0, 2, 2, 3, 3]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(32))]
        #[test]
        fn diagonally_dominant_solve_has_small_residual(seed in 0u64..u64::MAX, n in 1usize..120) {
            let mut rng = Rng(seed);
            let profile = random_profile(&mut rng, n);
            let a = random_real(&mut rng, profile, 45.0);
            let b: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
            let x = LdlFactor::factor(&a).unwrap().solve(&b);
            proptest::prop_assert!(rel_residual(&a, &x, &b) < 1e-12);
        }
    }
}
