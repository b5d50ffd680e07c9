//! The implicit step's matrix of a surface against finite differences of its forces.
use super::*;

/// The elastic force is linear in `q`: central differences are exact up to round-off
/// (`u |f|/δ` ≈ 1e-16 · 10/1e-4 ≈ 1e-11), relative to the largest entry.
const FD_REL: f64 = 1e-8;

/// `H = (1 + hγ) M + h² K`: `K` from central differences of the forces (membrane and thin
/// plate, no cloth), `M` from the mass matrix's entries; both directions of different degree.
#[test]
fn implicit_band_is_mass_plus_h2_times_the_jacobian_of_the_forces() {
    let (nu, nv) = (5, 4);
    let q: Vec<[f64; 3]> = (0..nu * nv)
        .map(|k| {
            let (i, j) = ((k / nv) as f64, (k % nv) as f64);
            [i / 4.0, j / 3.0, 0.1 * (i * 0.7 + j).sin()]
        })
        .collect();
    let params = SurfaceParams { mass: 0.3, stretch: 2.0, bend: 0.5, damping: 1.5 };
    let mut sf =
        Surface::new(Basis::bspline(nu, 3).unwrap(), Basis::bspline(nv, 2).unwrap(), q.clone(), params, None).unwrap();
    let h = 0.01;
    let band = sf.implicit_band(h);
    let mass: Vec<(usize, usize, f64)> = sf.mass_upper_triplets();
    let m_at = |i: usize, j: usize| {
        let (a, b) = (i.min(j), i.max(j));
        mass.iter().find(|t| t.0 == a && t.1 == b).map_or(0.0, |t| t.2)
    };
    let n = nu * nv;
    let step = 1e-4;
    let mut tmp = Vec::new();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for j in 0..n {
        let mut fd = [vec![[0.0; 3]; n], vec![[0.0; 3]; n]];
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            let mut qq = q.clone();
            qq[j][0] += sign * step;
            sf.set_state("control_points", &qq).unwrap();
            sf.forces([0.0; 3], &mut fd[side], &mut tmp);
        }
        for i in 0..n {
            let k = -(fd[0][i][0] - fd[1][i][0]) / (2.0 * step);
            // The same on y and z: the force is K ⊗ I₃.
            assert_eq!(fd[0][i][1], fd[1][i][1]);
            let want = (1.0 + h * params.damping) * m_at(i, j) + h * h * k;
            worst = worst.max((band.get(i, j) - want).abs());
            scale = scale.max(want.abs());
        }
    }
    assert!(scale > 0.0);
    assert!(worst < FD_REL * scale, "max |H − (cM + h² K_fd)| = {worst}, scale {scale}");
}
