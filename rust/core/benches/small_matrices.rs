//! The hand-written small matrices against nalgebra's stack matrices (`SMatrix`), over `f64` and
//! `Complex64` (Radau IIA's complex Newton system runs the same code):
//!
//! * the articulated-body factorisation's 3×3 spatial inertias (`aba::Inertia3` in
//!   `AbaFactor::factor`) against the same recursion on `SMatrix<T, 3, 3>`, for 10 and 50 links;
//! * the contact solve (`rigid::solve_small`, Gaussian elimination with partial pivoting on stack
//!   arrays) against `SMatrix::lu().solve` for k = 2, 4 and 12 (one, two and six contacts).
//!
//! Both variants are checked to agree before they are timed.
//!
//! `cargo bench -p trunkrs-core --bench small_matrices`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::{ComplexField, SMatrix, SVector, Vector3};
use num_complex::Complex64;
use trunkrs_core::dynamics::aba::{joint_axis, AbaFactor, Inertia3};
use trunkrs_core::dynamics::rigid::solve_small;
use trunkrs_core::scalar::Scalar;

/// A deterministic chain of `n` links with point masses and armature, as 3×3 inertias, joint
/// axes and armature terms; `scale` makes the entries complex when `T` is (as in Radau's shifted
/// system, `λ M + ...` with complex λ).
fn chain<T: Scalar>(n: usize, scale: T) -> (Vec<Inertia3<T>>, Vec<T>, Vec<[f64; 3]>) {
    let mut x = 0.37_f64;
    let mut next = || {
        x = (x * 3.7 + 0.11).fract();
        x
    };
    let (mut bodies, mut axes, mut armature) = (Vec::new(), Vec::new(), Vec::new());
    let mut p = [0.0, 0.0];
    for _ in 0..n {
        axes.push(joint_axis(p));
        p = [p[0] + 0.05 * next(), p[1] + 0.05 * (next() - 0.5)];
        let mut b = Inertia3::zero();
        let (w11, w22) = (scale * (0.01 + next()), scale * (0.01 + next()));
        // A slipping contact's point "mass" is not symmetric: w12 != w21.
        b.add_point_general(p, w11, scale * (0.1 * next()), scale * (0.05 * next()), w22);
        b.add_rotational(scale * 1e-4);
        bodies.push(b);
        armature.push(scale * (1e-3 * next()));
    }
    (bodies, armature, axes)
}

/// The output of the factorisation on nalgebra matrices: `U_i`, `V_i`, `1/D_i`.
struct NaFactor<T: ComplexField> {
    u: Vec<SVector<T, 3>>,
    v: Vec<SVector<T, 3>>,
    inv_d: Vec<T>,
}

/// `AbaFactor::factor`'s recursion on `SMatrix<T, 3, 3>`.
fn factor_nalgebra<T: ComplexField<RealField = f64> + Copy>(
    bodies: &[SMatrix<T, 3, 3>],
    armature: &[T],
    axes: &[Vector3<f64>],
    out: &mut NaFactor<T>,
) {
    let n = bodies.len();
    out.u.resize(n, SVector::zeros());
    out.v.resize(n, SVector::zeros());
    out.inv_d.resize(n, T::zero());
    let mut child = SMatrix::<T, 3, 3>::zeros();
    for i in (0..n).rev() {
        let mut ia = bodies[i] + child;
        let s: SVector<T, 3> = axes[i].map(T::from_real);
        let u = ia * s;
        let v = ia.tr_mul(&s);
        let d = s.dot(&u) + armature[i];
        let inv_d = T::one() / d;
        out.u[i] = u;
        out.v[i] = v;
        out.inv_d[i] = inv_d;
        ia -= (u * inv_d) * v.transpose();
        child = ia;
    }
}

fn to_nalgebra<T: Scalar + ComplexField>(b: &Inertia3<T>) -> SMatrix<T, 3, 3> {
    SMatrix::<T, 3, 3>::from_row_slice(&b.0)
}

fn close<T: Scalar>(a: T, b: T) -> bool {
    let (d, m) = ((a - b).parts(), a.parts());
    (d.0 * d.0 + d.1 * d.1).sqrt() <= 1e-9 * (m.0 * m.0 + m.1 * m.1).sqrt().max(1e-300)
}

fn bench_factor<T: Scalar + ComplexField<RealField = f64> + Copy>(
    c: &mut Criterion,
    kind: &str,
    scale: T,
) {
    let mut g = c.benchmark_group(format!("3x3 factor {kind}"));
    for n in [10, 50] {
        let (bodies, armature, axes) = chain::<T>(n, scale);
        let na_bodies: Vec<_> = bodies.iter().map(to_nalgebra).collect();
        let na_axes: Vec<_> = axes.iter().map(|a| Vector3::from(*a)).collect();
        let mut hand = AbaFactor::<T>::new();
        let mut na = NaFactor {
            u: Vec::new(),
            v: Vec::new(),
            inv_d: Vec::new(),
        };
        hand.factor(&bodies, &armature, &axes);
        factor_nalgebra(&na_bodies, &armature, &na_axes, &mut na);
        for i in 0..n {
            assert!(close(hand.inv_d[i], na.inv_d[i]), "1/D_{i}");
            for r in 0..3 {
                assert!(close(hand.u[i][r], na.u[i][r]) && close(hand.v[i][r], na.v[i][r]));
            }
        }
        g.bench_function(format!("N={n} hand-written"), |b| {
            b.iter(|| {
                hand.factor(black_box(&bodies), &armature, &axes);
                black_box(hand.inv_d[0]);
            })
        });
        g.bench_function(format!("N={n} nalgebra SMatrix"), |b| {
            b.iter(|| {
                factor_nalgebra(black_box(&na_bodies), &armature, &na_axes, &mut na);
                black_box(na.inv_d[0]);
            })
        });
    }
    g.finish();
}

/// A diagonally dominant `K × K` system (row-major) and its right-hand side.
fn system<T: Scalar, const K: usize>(scale: T) -> ([T; 144], [T; 12]) {
    let mut a = [T::zero(); 144];
    let mut b = [T::zero(); 12];
    for i in 0..K {
        for j in 0..K {
            let v = ((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5;
            a[i * K + j] = scale * (v + if i == j { K as f64 } else { 0.0 });
        }
        b[i] = scale * (i as f64 + 1.0);
    }
    (a, b)
}

/// The contact solve of one size `K` (a macro: nalgebra's LU needs a concrete dimension).
macro_rules! bench_solve_k {
    ($g:expr, $t:ty, $k:literal, $scale:expr) => {{
        const K: usize = $k;
        let (full_a, full_b) = system::<$t, K>($scale);
        // Stack arrays of the system's own size: each iteration copies K² + K entries, as the
        // nalgebra variant does.
        let mut a = [<$t as Scalar>::zero(); K * K];
        let mut b = [<$t as Scalar>::zero(); K];
        a.copy_from_slice(&full_a[..K * K]);
        b.copy_from_slice(&full_b[..K]);
        let na_a = SMatrix::<$t, K, K>::from_row_slice(&a);
        let na_b = SVector::<$t, K>::from_column_slice(&b);
        let (mut a1, mut b1) = (a, b);
        assert!(solve_small(&mut a1, &mut b1, K));
        let x = na_a.lu().solve(&na_b).expect("regular");
        for i in 0..K {
            assert!(close(b1[i], x[i]), "x_{i}");
        }
        $g.bench_function(format!("k={K} hand-written"), |bch| {
            bch.iter(|| {
                let (mut a1, mut b1) = (black_box(a), black_box(b));
                let ok = solve_small(&mut a1, &mut b1, K);
                black_box((ok, b1[0]));
            })
        });
        $g.bench_function(format!("k={K} nalgebra SMatrix LU"), |bch| {
            bch.iter(|| {
                let x = black_box(na_a).lu().solve(&black_box(na_b));
                black_box(x);
            })
        });
    }};
}

macro_rules! bench_solve {
    ($c:expr, $t:ty, $kind:literal, $scale:expr) => {{
        let mut g = $c.benchmark_group(concat!("small solve ", $kind));
        bench_solve_k!(g, $t, 2, $scale);
        bench_solve_k!(g, $t, 4, $scale);
        bench_solve_k!(g, $t, 12, $scale);
        g.finish();
    }};
}

fn small_matrices(c: &mut Criterion) {
    let z = Complex64::new(0.8, 0.6);
    bench_factor::<f64>(c, "f64", 1.0);
    bench_factor::<Complex64>(c, "Complex64", z);
    bench_solve!(c, f64, "f64", 1.0);
    bench_solve!(c, Complex64, "Complex64", z);
}

criterion_group!(benches, small_matrices);
criterion_main!(benches);
