//! Cost of the integrator's kernels on the Fig. 1 chain (10 links, 40 cm, 30 g): one right-hand
//! side, and one Newton matrix update + factorisation + structured solve, without contact, with
//! one penalty contact and with one rigid contact (and the same at 50 links).
//!
//! `cargo bench -p trunkrs-core --bench kernels`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use trunkrs_core::dynamics::contact::{Active, Pair, Regime};
use trunkrs_core::dynamics::model::{Model, Workspace};
use trunkrs_core::integrator::newton::{Jacobian, Scratch};
use trunkrs_core::params::{Chain, ContactLaw, ContactModel, MassModel, Obstacle, Torque};

/// A straight chain along +x, swinging at 2 rad/s, whose link `n/2` presses 1 µm into an
/// obstacle above it; `rigid` picks the contact model. Returns the model, the state (with the
/// slip state of the contact), and the contact.
fn pressed(n: usize, rigid: bool) -> (Model, Vec<f64>, Active) {
    let chain = Chain::uniform(n, 0.4, 0.03, MassModel::Center, 5e-3, 0.0).unwrap();
    let link = n / 2;
    let l = 0.4 / n as f64;
    let r = 0.03;
    // The model inflates the radius by the link thickness: place the centre so that the
    // inflated circle reaches 1 µm below the link's axis.
    let reach = r + chain.thickness - 1e-6;
    let obstacle = Obstacle {
        x: (link as f64 + 0.5) * l,
        y: reach,
        radius: r,
    };
    let law = ContactLaw {
        friction: 1.0,
        model: if rigid {
            ContactModel::Rigid
        } else {
            ContactModel::Penalty
        },
        ..ContactLaw::default()
    };
    let model = Model::new(
        &chain,
        &[obstacle],
        law,
        [0.0, 0.0],
        Torque::Constant(0.085),
    )
    .unwrap();
    let mut y = vec![0.0; 2 * n + 1];
    for w in &mut y[n..2 * n] {
        *w = 2.0;
    }
    let contact = Active {
        pair: Pair { link, obstacle: 0 },
        regime: Regime {
            normal: true,
            stick: false,
            dir: if rigid { -1 } else { 0 },
        },
        live: false,
    };
    let mut ws = model.workspace();
    model.kinematics(&y[..n], &mut ws);
    let depth = model.pair_geometry(contact.pair, &ws).depth;
    assert!(depth > 0.0 && depth < 2e-6, "depth {depth}");
    (model, y, contact)
}

fn cases() -> Vec<(String, Model, Vec<f64>, Vec<Active>)> {
    let mut out = Vec::new();
    for n in [10, 50] {
        let (model, y, _) = pressed(n, false);
        out.push((format!("N={n} free"), model, y[..2 * n].to_vec(), vec![]));
        let (model, y, contact) = pressed(n, false);
        out.push((format!("N={n} penalty contact"), model, y, vec![contact]));
        let (model, y, contact) = pressed(n, true);
        out.push((format!("N={n} rigid contact"), model, y, vec![contact]));
    }
    out
}

fn rhs(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs");
    for (name, model, y, active) in cases() {
        let mut ws: Workspace = model.workspace();
        let mut f = vec![0.0; y.len()];
        g.bench_function(&name, |b| {
            b.iter(|| {
                model.rhs(0.1, black_box(&y), &active, &mut f, &mut ws);
                black_box(f[model.n]);
            })
        });
    }
    g.finish();
}

fn newton(c: &mut Criterion) {
    let mut g = c.benchmark_group("newton update + factorisation + solve");
    // λ = 1/(h γ) for a 1 ms step with γ = 1/4.
    let lambda = 4000.0;
    for (name, model, y, active) in cases() {
        let mut ws = model.workspace();
        let mut f = vec![0.0; y.len()];
        model.rhs(0.1, &y, &active, &mut f, &mut ws);
        let mut jac = Jacobian::at_with_rhs(&model, &y, f.clone(), &active, &mut ws);
        let mut fac = trunkrs_core::dynamics::aba::AbaFactor::new();
        let mut sc = Scratch::default();
        let mut r = vec![0.0; y.len()];
        g.bench_function(&name, |b| {
            b.iter(|| {
                jac.update(&model, black_box(&y), &f, &active, &mut ws);
                jac.factor_into(&model, lambda, &mut fac, &mut sc);
                for (k, v) in r.iter_mut().enumerate() {
                    *v = if k < model.n { 0.0 } else { 1e-3 };
                }
                jac.solve_with(&model, lambda, &fac, &mut r, &mut ws, &mut sc);
                black_box(r[model.n]);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rhs, newton);
criterion_main!(benches);
