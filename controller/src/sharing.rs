//! Who carries what: each robot's static share of the payload's weight, from the team's
//! geometry and the payload's weight and centre.
//!
//! `n` supports at `(x_i, y_i)` (payload frame) hold a weight `W` acting at `(x_c, y_c)`. A rigid
//! payload at rest gives three equations for the `n` vertical loads `F_i`:
//!
//! `sum F_i = W`, `sum F_i x_i = W x_c`, `sum F_i y_i = W y_c`, i.e. `A F = b` with
//! `A = [1; x; y]` (3 x n) and `b = W (1, x_c, y_c)`.
//!
//! - `n = 3` (not collinear): `A` is square and invertible, `F = A^-1 b`: the lever rule (the
//!   barycentric coordinates of the centre in the triangle, times `W`). The physics picks this
//!   distribution whatever the piston lengths are.
//! - `n > 3`: infinitely many distributions hold the payload. [`shares`] takes the
//!   minimum-norm one, `F = A^T (A A^T)^-1 b`: the distribution closest to equal shares (`W / n`
//!   each, itself in the row space of `A`) that balances the weight and its moments. It is
//!   affine in the position, `F_i = l_0 + l_1 x_i + l_2 y_i`: a plane over the supports, as the
//!   plane law's corrections are. If a share falls below `floor` (a support near the edge of
//!   the polygon, far from the centre), the distribution is the one nearest to 0 with every
//!   share at least `floor` (Dykstra's alternating projections onto `A F = b` and `F >= floor`,
//!   then exact: the supports at the floor are fixed there and the others get the minimum-norm
//!   distribution of the rest). A floor that cannot be met is refused.
//!
//! [`check_support`] refuses what no distribution can hold: fewer than three supports, all on
//! one line, or a centre outside (or on the boundary of) their convex hull, where some load
//! would have to pull.

use nalgebra::{Matrix3, Vector3};

/// Why a team cannot carry its payload.
#[derive(Debug, Clone, PartialEq)]
pub enum ShareError {
    /// Fewer than three supports.
    TooFew(usize),
    /// The supports lie on one line (no plane through them).
    Collinear,
    /// The payload's centre is not strictly inside the supports' convex hull; `margin` \[m\] is
    /// its signed distance from the hull's nearest edge (negative: outside).
    CentreOutside {
        /// Centre x, y \[m\].
        centre: [f64; 2],
        /// Signed distance from the nearest hull edge \[m\], <= 0.
        margin: f64,
    },
    /// No distribution with every share at least `floor` \[N\] balances the payload.
    FloorInfeasible {
        /// The floor \[N\].
        floor: f64,
    },
}

impl std::fmt::Display for ShareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::TooFew(n) => write!(
                f,
                "{n} robot(s) cannot hold a payload level: at least 3 supports are needed"
            ),
            Self::Collinear => write!(
                f,
                "the robots' supports lie on one line: no plane through them, the payload would tip over it; place at least one robot off the line"
            ),
            Self::CentreOutside { centre, margin } => write!(
                f,
                "the payload's centre ({}, {}) m lies {} the robots' polygon (convex hull; {:.3} m from its nearest edge): some support would have to pull; move the robots so that their polygon contains the centre",
                centre[0],
                centre[1],
                if *margin < 0.0 {
                    "outside"
                } else {
                    "on the edge of"
                },
                margin.abs()
            ),
            Self::FloorInfeasible { floor } => write!(
                f,
                "no load distribution gives every robot at least {floor:.2} N: the payload's centre is too close to the polygon's edge"
            ),
        }
    }
}

impl std::error::Error for ShareError {}

/// Convex hull of `pts`, counter-clockwise, without collinear points (Andrew's monotone chain).
fn hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

/// The centred second moments of `points`: (sxx, syy, sxy).
fn moments(points: &[[f64; 2]]) -> (f64, f64, f64) {
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let my = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mx, p[1] - my);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    (sxx, syy, sxy)
}

/// Sum of squared distances from the mean [m^2] (the size the tolerances scale with).
fn extent2(points: &[[f64; 2]]) -> f64 {
    let (sxx, syy, _) = moments(points);
    sxx + syy
}

/// At least three points, not all on one line: the centred second moments are not singular
/// (relative to their size).
fn off_one_line(points: &[[f64; 2]]) -> bool {
    if points.len() < 3 {
        return false;
    }
    let (sxx, syy, sxy) = moments(points);
    let tr = sxx + syy;
    sxx * syy - sxy * sxy > 1e-9 * tr * tr
}

/// Refuse supports that cannot hold a payload centred at `centre` (see the module docs).
pub fn check_support(points: &[[f64; 2]], centre: [f64; 2]) -> Result<(), ShareError> {
    let n = points.len();
    if n < 3 {
        return Err(ShareError::TooFew(n));
    }
    if !off_one_line(points) {
        return Err(ShareError::Collinear);
    }
    let tr = extent2(points);
    let h = hull(points);
    // signed distance of the centre from each CCW edge (positive inside); keep the least
    let mut margin = f64::INFINITY;
    for k in 0..h.len() {
        let (a, b) = (h[k], h[(k + 1) % h.len()]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let d = (ex * (centre[1] - a[1]) - ey * (centre[0] - a[0])) / ex.hypot(ey);
        margin = margin.min(d);
    }
    // (a NaN centre is refused too)
    if margin.is_nan() || centre.iter().any(|c| c.is_nan()) || margin <= 1e-6 * tr.sqrt() {
        return Err(ShareError::CentreOutside { centre, margin });
    }
    Ok(())
}

/// The minimum-norm distribution of `b` over the supports `idx` of `points` (`A F = b`).
fn min_norm(points: &[[f64; 2]], idx: &[usize], b: Vector3<f64>) -> Option<Vec<f64>> {
    let mut m = Matrix3::zeros();
    for &i in idx {
        let a = Vector3::new(1.0, points[i][0], points[i][1]);
        m += a * a.transpose();
    }
    let l = m.lu().solve(&b)?;
    Some(
        idx.iter()
            .map(|&i| l[0] + l[1] * points[i][0] + l[2] * points[i][1])
            .collect(),
    )
}

/// Each support's static share \[N\] of a weight `weight` \[N\] at `centre` (payload frame, \[m\]):
/// the lever rule for three supports, the minimum-norm distribution with every share at least
/// `floor` \[N\] for more (see the module docs). The shares sum to `weight` and balance its
/// moments about x and y.
pub fn shares(
    points: &[[f64; 2]],
    centre: [f64; 2],
    weight: f64,
    floor: f64,
) -> Result<Vec<f64>, ShareError> {
    check_support(points, centre)?;
    let n = points.len();
    let b = weight * Vector3::new(1.0, centre[0], centre[1]);
    let all: Vec<usize> = (0..n).collect();
    let free = min_norm(points, &all, b).ok_or(ShareError::Collinear)?;
    if n == 3 || free.iter().all(|f| *f >= floor) {
        return Ok(free);
    }
    // The nearest point to 0 of {A F = b} and {F >= floor}: Dykstra's alternating projections
    // converge to it; then the supports it holds at the floor are fixed there and the others
    // get the exact minimum-norm distribution of the rest.
    let ata = {
        let mut m = Matrix3::zeros();
        for p in points {
            let a = Vector3::new(1.0, p[0], p[1]);
            m += a * a.transpose();
        }
        m.try_inverse().ok_or(ShareError::Collinear)?
    };
    let project = |x: &[f64]| -> Vec<f64> {
        let mut r = -b;
        for (p, xi) in points.iter().zip(x) {
            r += *xi * Vector3::new(1.0, p[0], p[1]);
        }
        let l = ata * r;
        points
            .iter()
            .zip(x)
            .map(|(p, xi)| xi - (l[0] + l[1] * p[0] + l[2] * p[1]))
            .collect()
    };
    let (mut x, mut p, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for _ in 0..20_000 {
        let xp: Vec<f64> = x.iter().zip(&p).map(|(a, b)| a + b).collect();
        let y = project(&xp);
        for i in 0..n {
            p[i] = xp[i] - y[i];
            let yq = y[i] + q[i];
            x[i] = yq.max(floor);
            q[i] = yq - x[i];
        }
    }
    let tol = 1e-6 * weight.abs().max(1.0);
    let fixed: Vec<bool> = x.iter().map(|xi| *xi <= floor + tol).collect();
    let idx: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
    let idx_pts: Vec<[f64; 2]> = idx.iter().map(|&i| points[i]).collect();
    if !off_one_line(&idx_pts) {
        return Err(ShareError::FloorInfeasible { floor });
    }
    let mut rest = b;
    for i in (0..n).filter(|&i| fixed[i]) {
        rest -= floor * Vector3::new(1.0, points[i][0], points[i][1]);
    }
    let f = min_norm(points, &idx, rest).ok_or(ShareError::FloorInfeasible { floor })?;
    let mut out = vec![floor; n];
    for (i, fi) in idx.iter().zip(f) {
        out[*i] = fi;
    }
    if out.iter().any(|f| *f < floor - tol) {
        return Err(ShareError::FloorInfeasible { floor });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn balance(points: &[[f64; 2]], f: &[f64]) -> [f64; 3] {
        let mut s = [0.0; 3];
        for (p, fi) in points.iter().zip(f) {
            s[0] += fi;
            s[1] += fi * p[0];
            s[2] += fi * p[1];
        }
        s
    }

    #[test]
    fn three_supports_follow_the_lever_rule_exactly() {
        // the heightmap triangle under a centre at the payload origin
        let p = [[-0.5, 1.0], [-0.5, -1.0], [0.5, 0.5]];
        let w = 49.05;
        let f = shares(&p, [0.0, 0.0], w, 0.0).unwrap();
        // barycentric coordinates of (0, 0): solve by Cramer's rule
        let det =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
        let l1 =
            ((0.0 - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (0.0 - p[0][1])) / det;
        let l2 =
            ((p[1][0] - p[0][0]) * (0.0 - p[0][1]) - (0.0 - p[0][0]) * (p[1][1] - p[0][1])) / det;
        let expect = [w * (1.0 - l1 - l2), w * l1, w * l2];
        for (a, b) in f.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "{f:?} vs {expect:?}");
        }
        // here: 1/8, 3/8 and 1/2 of the weight
        assert!((f[0] - w / 8.0).abs() < 1e-12 && (f[2] - 0.5 * w).abs() < 1e-12);
        // a floor does not change a determinate triangle
        assert_eq!(shares(&p, [0.0, 0.0], w, 20.0).unwrap(), f);
    }

    #[test]
    fn a_symmetric_square_shares_equally() {
        let p = [[0.5, 0.5], [0.5, -0.5], [-0.5, 0.5], [-0.5, -0.5]];
        let f = shares(&p, [0.0, 0.0], 40.0, 2.0).unwrap();
        for fi in f {
            assert!((fi - 10.0).abs() < 1e-12);
        }
    }

    #[test]
    fn five_and_eight_sum_to_the_weight_and_balance_the_moments() {
        let pent: Vec<[f64; 2]> = (0..5)
            .map(|k| {
                let a = 0.3 + k as f64 * std::f64::consts::TAU / 5.0;
                [0.9 * a.cos() + 0.1, 0.7 * a.sin()]
            })
            .collect();
        let oct: Vec<[f64; 2]> = (0..8)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 8.0;
                [1.2 * a.cos(), (0.8 + 0.1 * k as f64) * a.sin()]
            })
            .collect();
        for (p, c) in [(&pent, [0.05, -0.1]), (&oct, [0.1, 0.15])] {
            let w = 100.0;
            let f = shares(p, c, w, 0.0).unwrap();
            let s = balance(p, &f);
            assert!((s[0] - w).abs() < 1e-9, "{s:?}");
            assert!((s[1] - w * c[0]).abs() < 1e-9, "{s:?}");
            assert!((s[2] - w * c[1]).abs() < 1e-9, "{s:?}");
            assert!(f.iter().all(|fi| *fi > 0.0), "{f:?}");
            // the minimum norm: no other balanced distribution is shorter (perturb along the
            // null space of A: any change that keeps the three sums)
            let norm = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>();
            let n = p.len();
            for k in 0..n - 3 {
                // a null-space direction: solve for the last three given a unit change at k
                let mut d = vec![0.0; n];
                d[k] = 1.0;
                let last: Vec<usize> = (n - 3..n).collect();
                let b = -Vector3::new(1.0, p[k][0], p[k][1]);
                let mut m = Matrix3::zeros();
                for (j, &i) in last.iter().enumerate() {
                    m.set_column(j, &Vector3::new(1.0, p[i][0], p[i][1]));
                }
                let x = m.lu().solve(&b).unwrap();
                for (j, &i) in last.iter().enumerate() {
                    d[i] = x[j];
                }
                for eps in [-0.1, 0.1] {
                    let g: Vec<f64> = f.iter().zip(&d).map(|(a, b)| a + eps * b).collect();
                    let s = balance(p, &g);
                    assert!((s[0] - w).abs() < 1e-9);
                    assert!(norm(&g) > norm(&f));
                }
            }
        }
    }

    #[test]
    fn a_floor_lifts_the_lightest_share_and_keeps_the_balance() {
        // a long rectangle with one extra robot far out on the right: its minimum-norm share
        // is small
        let p = [
            [0.5, 0.5],
            [0.5, -0.5],
            [-0.5, 0.5],
            [-0.5, -0.5],
            [0.0, -1.6],
        ];
        let c = [0.0, 0.05];
        let w = 60.0;
        let free = shares(&p, c, w, 0.0).unwrap();
        let floor = 4.0;
        assert!(free[4] < floor, "{free:?}");
        let f = shares(&p, c, w, floor).unwrap();
        assert!((f[4] - floor).abs() < 1e-12, "{f:?}");
        assert!(f.iter().all(|fi| *fi >= floor - 1e-12), "{f:?}");
        let s = balance(&p, &f);
        assert!((s[0] - w).abs() < 1e-9 && (s[1] - w * c[0]).abs() < 1e-9);
        assert!((s[2] - w * c[1]).abs() < 1e-9);
        // a floor above the mean share cannot be met
        assert!(matches!(
            shares(&p, c, w, 13.0),
            Err(ShareError::FloorInfeasible { .. })
        ));
    }

    #[test]
    fn collinear_supports_and_a_centre_outside_are_refused() {
        let line = [[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        assert_eq!(check_support(&line, [0.0, 0.0]), Err(ShareError::Collinear));
        assert_eq!(
            check_support(&[[0.0, 0.0], [1.0, 0.0]], [0.5, 0.0]),
            Err(ShareError::TooFew(2))
        );
        let square = [[0.5, 0.5], [0.5, -0.5], [-0.5, 0.5], [-0.5, -0.5]];
        assert!(check_support(&square, [0.0, 0.0]).is_ok());
        let e = check_support(&square, [0.7, 0.0]).unwrap_err();
        match e {
            ShareError::CentreOutside { margin, .. } => assert!((margin + 0.2).abs() < 1e-12),
            e => panic!("{e:?}"),
        }
        assert!(e.to_string().contains("outside the robots' polygon"), "{e}");
        // on an edge: refused too
        assert!(matches!(
            check_support(&square, [0.5, 0.0]),
            Err(ShareError::CentreOutside { .. })
        ));
        // an interior robot does not change the hull
        let mut five = square.to_vec();
        five.push([0.1, 0.0]);
        assert!(check_support(&five, [0.0, 0.0]).is_ok());
        assert!(check_support(&five, [0.0, 0.6]).is_err());
    }
}
