//! Small fixed-size linear algebra written for any [`Scalar`]: products written out, and the 4×4
//! determinant, adjugate and solve by Laplace expansion in 2×2 minors.
//!
//! Nothing here pivots: pivoting compares numbers, which an enclosure cannot always answer, and
//! for the 4×4 Jacobians of this robot the adjugate is exact enough (the tests compare it with
//! LU). The adjugate also stays defined at a singular matrix, where the OTS index needs it.

use crate::scalar::Scalar;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// `m·v`, written out: nalgebra's generic product runs through its gemv kernel, which for dual
/// numbers spends whole dual operations on the α = 1, β = 0 scalings.
#[inline]
pub(crate) fn mat3_vec<T: Scalar>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        m[(0, 0)] * v.x + m[(0, 1)] * v.y + m[(0, 2)] * v.z,
        m[(1, 0)] * v.x + m[(1, 1)] * v.y + m[(1, 2)] * v.z,
        m[(2, 0)] * v.x + m[(2, 1)] * v.y + m[(2, 2)] * v.z,
    )
}

/// `m·v` for 4×4, written out (see [`mat3_vec`]).
#[inline]
pub(crate) fn mat4_vec<T: Scalar>(m: &Matrix4<T>, v: &Vector4<T>) -> Vector4<T> {
    Vector4::from_fn(|r, _| {
        m[(r, 0)] * v[0] + m[(r, 1)] * v[1] + m[(r, 2)] * v[2] + m[(r, 3)] * v[3]
    })
}

/// `mᵀ·v` for 4×4, written out.
#[inline]
pub(crate) fn mat4_tr_vec<T: Scalar>(m: &Matrix4<T>, v: &Vector4<T>) -> Vector4<T> {
    Vector4::from_fn(|c, _| {
        m[(0, c)] * v[0] + m[(1, c)] * v[1] + m[(2, c)] * v[2] + m[(3, c)] * v[3]
    })
}

/// Euclidean norm of a 3-vector.
#[inline]
pub(crate) fn norm3<T: Scalar>(v: &Vector3<T>) -> T {
    v.dot(v).sqrt()
}

/// The six 2×2 minors of two rows `x` (upper) and `y` (lower), columns in the order (0,1),
/// (0,2), (0,3), (1,2), (1,3), (2,3).
#[inline]
pub(crate) fn row_minors<T: Scalar>(x: &[T; 4], y: &[T; 4]) -> [T; 6] {
    const COLS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    COLS.map(|(a, b)| x[a] * y[b] - y[a] * x[b])
}

/// The 2×2 minors of rows (0, 1) and of rows (2, 3) (see [`row_minors`]).
#[inline]
fn minors<T: Scalar>(m: &Matrix4<T>) -> ([T; 6], [T; 6]) {
    let row = |r: usize| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]];
    (row_minors(&row(0), &row(1)), row_minors(&row(2), &row(3)))
}

/// The determinant from the minors of rows (0, 1) and of rows (2, 3) (Laplace expansion): a
/// search that pairs many upper with many lower row pairs computes each side's minors once.
#[inline]
pub(crate) fn det_from_minors<T: Scalar>(s: &[T; 6], c: &[T; 6]) -> T {
    s[0] * c[5] - s[1] * c[4] + s[2] * c[3] + s[3] * c[2] - s[4] * c[1] + s[5] * c[0]
}

/// The determinant of a 4×4 matrix.
#[inline]
pub fn det4<T: Scalar>(m: &Matrix4<T>) -> T {
    let (s, c) = minors(m);
    det_from_minors(&s, &c)
}

/// The determinant and the adjugate (det·m⁻¹, defined also when m is singular).
pub(crate) fn det_adjugate4<T: Scalar>(m: &Matrix4<T>) -> (T, Matrix4<T>) {
    let (s, c) = minors(m);
    let a = |i: usize, j: usize| m[(i, j)];
    let adj = Matrix4::new(
        a(1, 1) * c[5] - a(1, 2) * c[4] + a(1, 3) * c[3],
        -a(0, 1) * c[5] + a(0, 2) * c[4] - a(0, 3) * c[3],
        a(3, 1) * s[5] - a(3, 2) * s[4] + a(3, 3) * s[3],
        -a(2, 1) * s[5] + a(2, 2) * s[4] - a(2, 3) * s[3],
        -a(1, 0) * c[5] + a(1, 2) * c[2] - a(1, 3) * c[1],
        a(0, 0) * c[5] - a(0, 2) * c[2] + a(0, 3) * c[1],
        -a(3, 0) * s[5] + a(3, 2) * s[2] - a(3, 3) * s[1],
        a(2, 0) * s[5] - a(2, 2) * s[2] + a(2, 3) * s[1],
        a(1, 0) * c[4] - a(1, 1) * c[2] + a(1, 3) * c[0],
        -a(0, 0) * c[4] + a(0, 1) * c[2] - a(0, 3) * c[0],
        a(3, 0) * s[4] - a(3, 1) * s[2] + a(3, 3) * s[0],
        -a(2, 0) * s[4] + a(2, 1) * s[2] - a(2, 3) * s[0],
        -a(1, 0) * c[3] + a(1, 1) * c[1] - a(1, 2) * c[0],
        a(0, 0) * c[3] - a(0, 1) * c[1] + a(0, 2) * c[0],
        -a(3, 0) * s[3] + a(3, 1) * s[1] - a(3, 2) * s[0],
        a(2, 0) * s[3] - a(2, 1) * s[1] + a(2, 2) * s[0],
    );
    (det_from_minors(&s, &c), adj)
}

/// Solve `m·x = b` as `adj(m)·b / det`; `None` when det is zero or not finite.
pub(crate) fn solve4<T: Scalar>(m: &Matrix4<T>, b: &Vector4<T>) -> Option<Vector4<T>> {
    let (det, adj) = det_adjugate4(m);
    solve_with_adjugate(det, &adj, b)
}

/// `adj·b / det`, the solve of [`solve4`] from a determinant and adjugate already computed.
pub(crate) fn solve_with_adjugate<T: Scalar>(
    det: T,
    adj: &Matrix4<T>,
    b: &Vector4<T>,
) -> Option<Vector4<T>> {
    if det.value() == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = T::one() / det;
    Some(mat4_vec(adj, b) * inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Matrix4<f64> {
        Matrix4::new(
            2.0, 0.3, -1.0, 0.5, 0.1, 1.5, 0.2, -0.4, 0.7, -0.2, 3.0, 0.1, 0.0, 0.6, 0.3, 1.2,
        )
    }

    #[test]
    fn adjugate_is_det_times_inverse() {
        let m = sample();
        let (det, adj) = det_adjugate4(&m);
        assert!((det - m.determinant()).abs() < 1e-13);
        let expect = m.try_inverse().unwrap() * m.determinant();
        assert!((adj - expect).amax() < 1e-13);
        assert!((det4(&m) - det).abs() < 1e-15);
        let b = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let x = solve4(&m, &b).unwrap();
        assert!((m * x - b).amax() < 1e-13);
        assert!((mat4_vec(&m, &b) - m * b).amax() < 1e-15);
        assert!((mat4_tr_vec(&m, &b) - m.transpose() * b).amax() < 1e-15);
    }

    #[test]
    fn singular_matrix_keeps_its_adjugate() {
        let m = sample();
        let mut s = m;
        s.set_row(3, &(m.row(0) * 2.0 - m.row(1)));
        let (det, adj) = det_adjugate4(&s);
        assert!(det.abs() < 1e-14);
        assert!((s * adj).amax() < 1e-13);
        assert!(adj.amax() > 0.1);
        let z = Matrix4::<f64>::zeros();
        assert!(solve4(&z, &Vector4::zeros()).is_none());
    }
}
