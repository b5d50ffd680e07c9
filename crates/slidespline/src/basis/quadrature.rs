//! Numerical kernels of the bases: Gauss–Legendre quadrature and the B-spline derivative
//! recursion (The NURBS Book, A2.3).

/// Gauss–Legendre nodes and weights on `[−1, 1]` (Newton on the Legendre polynomial).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // Legendre recurrence for P_n(x) and its derivative.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 {
                1.0
            } else if n == 1 {
                x
            } else {
                p1
            };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (x * pn - pm) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    (nodes, weights)
}

/// [`gauss_legendre`] for `n ≤ 10`, computed once (issue 15: a moving kink integrates a few
/// spans every step).
pub(crate) fn gauss_legendre_cached(n: usize) -> &'static (Vec<f64>, Vec<f64>) {
    static TABLE: [std::sync::OnceLock<(Vec<f64>, Vec<f64>)>; 11] = [const { std::sync::OnceLock::new() }; 11];
    TABLE[n].get_or_init(|| gauss_legendre(n))
}

/// [`ders_basis_funs`] for all derivatives (`nd = p`), on the stack: `ders[k][j]` for
/// `k, j ≤ p ≤ 9` (issue 15: the spans a moving kink changes are recomputed every step).
pub(crate) fn ders_basis_funs_fixed(i: usize, u: f64, p: usize, knots: &[f64]) -> [[f64; 10]; 10] {
    let mut ndu = [[0.0; 10]; 10];
    let mut left = [0.0; 10];
    let mut right = [0.0; 10];
    ndu[0][0] = 1.0;
    for j in 1..=p {
        left[j] = u - knots[i + 1 - j];
        right[j] = knots[i + j] - u;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[j][r] = right[r + 1] + left[j - r];
            let temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    let mut ders = [[0.0; 10]; 10];
    for j in 0..=p {
        ders[0][j] = ndu[j][p];
    }
    let mut a = [[0.0; 10]; 2];
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, 1usize);
        a[0][0] = 1.0;
        for k in 1..=p {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if rk >= 0 {
                a[s2][0] = a[s1][0] / ndu[pk + 1][rk as usize];
                d = a[s2][0] * ndu[rk as usize][pk];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if r as isize - 1 <= pk as isize { k - 1 } else { p - r };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                d += a[s2][j] * ndu[idx][pk];
            }
            if r <= pk {
                a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                d += a[s2][k] * ndu[r][pk];
            }
            ders[k][r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut f = p as f64;
    for (k, row) in ders.iter_mut().enumerate().take(p + 1).skip(1) {
        for v in row.iter_mut() {
            *v *= f;
        }
        f *= (p - k) as f64;
    }
    ders
}

/// Non-zero basis functions and derivatives at `u` in knot span `i` (The NURBS Book, A2.3).
/// Returns `ders[k][j]` = k-th derivative of `N_{i−p+j}`, for `k ≤ nd`.
pub(crate) fn ders_basis_funs(i: usize, u: f64, p: usize, nd: usize, knots: &[f64]) -> Vec<Vec<f64>> {
    // One implementation of A2.3 (on the stack, all derivatives); derivatives above the
    // degree are zero.
    let all = ders_basis_funs_fixed(i, u, p, knots);
    (0..=nd).map(|k| if k <= p { all[k][..=p].to_vec() } else { vec![0.0; p + 1] }).collect()
}
