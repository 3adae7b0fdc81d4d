//! Small dense linear algebra on row-major `n x n` slices, without allocation.

/// `a . b` over the shorter length, with four partial sums so the additions do not wait on each
/// other (and vectorise).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    for (a4, b4) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for j in 0..4 {
            acc[j] += a4[j] * b4[j];
        }
    }
    let tail = n - n % 4;
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in a[tail..].iter().zip(&b[tail..]) {
        s += x * y;
    }
    s
}

/// In-place Cholesky factorisation `A = L L^T` of the symmetric positive definite matrix in
/// `a` (only the lower triangle is read; `L` overwrites it). Returns the index of the first
/// non-positive pivot on failure.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> Result<(), usize> {
    debug_assert!(a.len() >= n * n);
    // column by column: the pivot, then the column below it, scaled by the pivot's inverse (one
    // division a column; a division per entry was a fifth of the SQP's Schur complement)
    for k in 0..n {
        let (head, tail) = a.split_at_mut((k + 1) * n);
        let row_k = &mut head[k * n..k * n + n];
        let d = row_k[k] - dot(&row_k[..k], &row_k[..k]);
        if !(d > 0.0) || !d.is_finite() {
            return Err(k);
        }
        row_k[k] = d.sqrt();
        let inv = 1.0 / row_k[k];
        let row_k = &*row_k;
        for row_j in tail.chunks_exact_mut(n).take(n - k - 1) {
            row_j[k] = (row_j[k] - dot(&row_j[..k], &row_k[..k])) * inv;
        }
    }
    Ok(())
}

/// Solves `L L^T x = b` in place (`b` becomes `x`), with `L` from [`cholesky_in_place`].
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + n];
        let mut s = b[i];
        for k in 0..i {
            s -= row[k] * b[k];
        }
        b[i] = s / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_system_and_reports_indefinite() {
        let n = 4;
        // A = M^T M + I
        let m = [1.0, 2.0, 0.5, -1.0, 0.3, -0.7, 2.0, 1.0, 0.0, 1.0, 1.0, 0.2, -0.4, 0.8, 0.1, 1.5];
        let mut a = vec![0.0; 16];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] =
                    (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
            }
        }
        let x = [0.5, -1.0, 2.0, 0.25];
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum()).collect();
        let mut l = a.clone();
        cholesky_in_place(&mut l, n).unwrap();
        cholesky_solve(&l, n, &mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut bad, 2), Err(1));
    }
}
