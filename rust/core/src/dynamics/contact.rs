//! Link–obstacle contact (docs/model.md "Contact law", paper §3 "plastic" contact): detection on
//! the closest point of each link segment, the event function that switches a contact on and off,
//! and the force law (normal spring-damper plus a tangential spring-damper on the material slip,
//! Coulomb-capped).

use crate::dynamics::geometry::segment_closest;
use crate::params::ContactLaw;

/// A (link, obstacle) pair; the identity of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Pair {
    pub link: usize,
    pub obstacle: usize,
}

/// The branch of the contact law an active contact is on. Between located events it is frozen,
/// so the right-hand side is smooth inside every integration segment (the law itself is only
/// continuous: `max(0, ·)` on the normal force and the Coulomb cap on the tangential one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Regime {
    /// The normal spring-damper pushes (k d − c v_n > 0).
    pub normal: bool,
    /// The tangential spring-damper is within the friction cap (stick).
    pub stick: bool,
    /// Rigid model only: the slip direction while slipping (+1 or −1 along t), else 0.
    pub dir: i8,
}

/// An active contact: its identity and its current regime.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Active {
    pub pair: Pair,
    pub regime: Regime,
    /// The law is evaluated live (`force`, with its kinks) instead of on the frozen `regime`.
    /// Set for a contact whose regime flips back and forth faster than the integrator can
    /// follow: there the regime test reads `k d − c v_n`, in which the rate error is amplified by
    /// c, and every flip would cost a restart.
    pub live: bool,
}

/// Geometry of a link segment against one obstacle.
#[derive(Debug, Clone, Copy)]
pub struct ContactGeometry {
    /// Arc fraction of the closest point (the material point the force acts on).
    pub s: f64,
    /// The closest point q, m.
    pub q: [f64; 2],
    /// Penetration depth d = R − |q − o|, m (positive inside).
    pub depth: f64,
    /// Outward unit normal n = (q − o)/|q − o|.
    pub normal: [f64; 2],
    /// Event function, m: d for the base link, min(d, σ L) otherwise, so that a contact at a
    /// link's proximal joint is counted once, by the previous link (docs/model.md).
    pub event: f64,
}

/// Closest-point geometry of link `link` (segment a→b, length `len`) against circle (o, radius).
#[inline]
pub fn geometry(
    link: usize,
    a: [f64; 2],
    b: [f64; 2],
    len: f64,
    o: [f64; 2],
    radius: f64,
) -> ContactGeometry {
    let c = segment_closest(a, b, o);
    let depth = radius - c.dist;
    let normal = if c.dist > 0.0 {
        [(c.q[0] - o[0]) / c.dist, (c.q[1] - o[1]) / c.dist]
    } else {
        // Degenerate (segment through the centre): any direction; the perpendicular of the link.
        let u = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        [-u[1], u[0]]
    };
    let event = if link == 0 {
        depth
    } else {
        depth.min(c.sigma * len)
    };
    ContactGeometry {
        s: c.s,
        q: c.q,
        depth,
        normal,
        event,
    }
}

/// The force of one active contact and what the integrator's Jacobian needs to know about it.
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// Force on the link at q, N.
    pub force: [f64; 2],
    /// Normal force magnitude F_n ≥ 0, N.
    pub normal_force: f64,
    /// Tangential force along t, N.
    pub tangential_force: f64,
    /// Rate of the slip state ξ̇, m/s (v_t while sticking; relaxing towards the cap while slipping).
    pub xi_rate: f64,
    /// Is the normal spring-damper pushing (k d − c v_n > 0)?
    pub normal_active: bool,
    /// Is the contact sticking (tangential spring-damper uncapped)?
    pub sticking: bool,
}

/// The friction coefficients `[μ₊, μ₋]` of a contact with friction `mu` for the two signs
/// σ = +1, −1 of its slip (the friction force is −μ_σ F_n σ t; σ is the sign of the tangential
/// trial force in the penalty law, the slip direction in the rigid model), given the contact
/// point's inverse inertia `W_nn = n·J M⁻¹ Jᵀ n` and `W_nt = n·J M⁻¹ Jᵀ t` (1/kg). With the slip
/// cap f (`ContactLaw::slip_cap` > 0), `μ_σ = min(μ, f W_nn / (σ W_nt))` where `σ W_nt > 0`, so
/// that `W_nn − μ_σ σ W_nt ≥ (1 − f) W_nn > 0`: the friction force can never move the contact
/// point along the normal more than the normal force does (Painlevé's case, docs/integrator.md
/// "Bouncing at μ = 10"). Otherwise both are μ.
#[inline]
pub fn capped_friction(mu: f64, slip_cap: f64, w_nn: f64, w_nt: f64) -> [f64; 2] {
    if !(slip_cap > 0.0 && mu > 0.0 && mu.is_finite()) {
        return [mu, mu];
    }
    let cap = |sigma: f64| {
        let sw = sigma * w_nt;
        if sw > 0.0 {
            mu.min(slip_cap * w_nn / sw)
        } else {
            mu
        }
    };
    [cap(1.0), cap(-1.0)]
}

/// The coefficient of `mu = [μ₊, μ₋]` for a slip sign read from `x` as `f64::signum` reads it
/// (the tangential trial force, or the rigid model's slip direction).
#[inline]
pub fn mu_for(mu: [f64; 2], x: f64) -> f64 {
    if x.is_sign_negative() {
        mu[1]
    } else {
        mu[0]
    }
}

/// The law's trial forces at a state: the normal spring-damper `k d − c v_n` and the tangential
/// one `k ξ + c v_t` (N), with the tangent `t` (n turned +90°) and `v_t = v·t` (m/s) they read.
struct Trial {
    t: [f64; 2],
    vt: f64,
    normal: f64,
    tangential: f64,
}

impl Trial {
    #[inline]
    fn at(law: &ContactLaw, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> Self {
        let t = [-n[1], n[0]];
        let vn = v[0] * n[0] + v[1] * n[1];
        let vt = v[0] * t[0] + v[1] * t[1];
        Trial {
            t,
            vt,
            normal: law.stiffness * depth - law.damping * vn,
            tangential: law.stiffness * xi + law.damping * vt,
        }
    }
}

/// The contact law with the friction coefficients `mu = [μ₊, μ₋]` of [`capped_friction`]
/// ([`CappedLaw::uncapped`]: both the law's μ).
#[derive(Debug, Clone, Copy)]
pub struct CappedLaw<'a> {
    pub law: &'a ContactLaw,
    pub mu: [f64; 2],
}

impl<'a> CappedLaw<'a> {
    /// `law` without the slip cap: both coefficients are its friction μ.
    #[inline]
    pub fn uncapped(law: &'a ContactLaw) -> Self {
        CappedLaw {
            law,
            mu: [law.friction; 2],
        }
    }

    /// Regime-switching functions: `(k d − c v_n, μ max(F_n, 0) − |k ξ + c v_t|)`; the first is
    /// positive while the normal law pushes, the second non-negative while the contact sticks.
    #[inline]
    pub fn switching_values(&self, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> (f64, f64) {
        let trial = Trial::at(self.law, depth, n, v, xi);
        let gt = if self.law.friction.is_infinite() {
            f64::INFINITY
        } else {
            mu_for(self.mu, trial.tangential) * trial.normal.max(0.0) - trial.tangential.abs()
        };
        (trial.normal, gt)
    }

    /// The regime the law selects at this state (used at contact onset and after each switch).
    #[inline]
    pub fn regime(&self, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> Regime {
        let (gn, gt) = self.switching_values(depth, n, v, xi);
        Regime {
            normal: gn > 0.0,
            stick: self.law.friction > 0.0 && gt >= 0.0,
            dir: 0,
        }
    }

    /// The contact law on a frozen regime (the right-hand side inside an integration segment).
    #[inline]
    pub fn force_in(
        &self,
        regime: Regime,
        depth: f64,
        n: [f64; 2],
        v: [f64; 2],
        xi: f64,
    ) -> ContactForce {
        let law = self.law;
        let Trial {
            t,
            vt,
            normal: trial_n,
            tangential: trial_t,
        } = Trial::at(law, depth, n, v, xi);
        let fn_ = if regime.normal { trial_n } else { 0.0 };
        let (ft, xi_rate) = if law.friction == 0.0 {
            (0.0, 0.0)
        } else if regime.stick {
            (-trial_t, vt)
        } else {
            // Slip: Kelvin–Voigt element in series with a Coulomb slider (see `force`).
            let target = mu_for(self.mu, trial_t) * fn_.max(0.0) * trial_t.signum();
            let rate = if law.damping > 0.0 {
                (target - law.stiffness * xi) / law.damping
            } else {
                0.0
            };
            (-target, rate)
        };
        ContactForce {
            force: [fn_ * n[0] + ft * t[0], fn_ * n[1] + ft * t[1]],
            normal_force: fn_,
            tangential_force: ft,
            xi_rate,
            normal_active: regime.normal,
            sticking: regime.stick,
        }
    }

    /// The contact law of docs/model.md. `v` is the velocity of the material point at q, `xi`
    /// the accumulated slip, `n` the outward normal. It is [`CappedLaw::force_in`] on the regime
    /// the law selects at this state ([`CappedLaw::regime`]), so the frozen and the live law
    /// cannot drift apart. In slip the spring-damper (Kelvin–Voigt) element sits in series with
    /// a Coulomb slider and carries exactly the cap, `k ξ + c ξ̇ = μ F_n sgn(T)`: the law stays
    /// passive and ξ̇ is continuous at the stick/slip boundary. μ = inf never caps (and never
    /// forms inf × 0 = NaN when F_n = 0).
    #[inline]
    pub fn force(&self, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> ContactForce {
        self.force_in(self.regime(depth, n, v, xi), depth, n, v, xi)
    }
}

/// [`CappedLaw::regime`] without the slip cap.
#[inline]
pub fn regime_of(law: &ContactLaw, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> Regime {
    CappedLaw::uncapped(law).regime(depth, n, v, xi)
}

/// [`CappedLaw::force`] without the slip cap.
#[inline]
pub fn force(law: &ContactLaw, depth: f64, n: [f64; 2], v: [f64; 2], xi: f64) -> ContactForce {
    CappedLaw::uncapped(law).force(depth, n, v, xi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_force_is_spring_minus_damper_and_never_pulls() {
        let law = ContactLaw::default();
        let f = force(&law, 1e-7, [0.0, 1.0], [0.0, -1e-3], 0.0);
        assert!((f.normal_force - (5e6 * 1e-7 + 5e4 * 1e-3)).abs() < 1e-9);
        let f = force(&law, 1e-7, [0.0, 1.0], [0.0, 1.0], 0.0);
        assert_eq!(f.normal_force, 0.0);
        assert!(!f.normal_active);
    }

    #[test]
    fn tangential_force_caps_at_mu_fn_and_then_slips() {
        let law = ContactLaw {
            friction: 0.5,
            ..ContactLaw::default()
        };
        // Normal force 0.5 N; a large slip velocity asks for far more: capped at 0.25 N.
        let f = force(&law, 1e-7, [0.0, 1.0], [1.0, 0.0], 0.0);
        assert!(!f.sticking);
        assert!((f.tangential_force.abs() - 0.25).abs() < 1e-12);
        // The element carries the cap: k ξ + c ξ̇ = μ F_n sgn(T), here with ξ = 0.
        assert!((f.xi_rate - (-0.25 / 5e4)).abs() < 1e-15);
        // t = (-1, 0) for n = (0, 1): v = +x is v_t = -1, the force opposes the slip (along +x... )
        assert!(
            f.force[0] < 0.0,
            "friction must oppose the sliding velocity"
        );
    }

    #[test]
    fn frozen_regime_agrees_with_the_switching_law_on_its_own_branch() {
        let law = ContactLaw {
            friction: 0.7,
            ..ContactLaw::default()
        };
        for (d, v, xi) in [
            (1e-7, [0.1, -1e-3], 0.0),
            (1e-7, [1e-6, -1e-3], 1e-9),
            (1e-7, [0.0, 1.0], 0.0),
        ] {
            let n = [0.0, 1.0];
            let a = force(&law, d, n, v, xi);
            let b = CappedLaw::uncapped(&law).force_in(regime_of(&law, d, n, v, xi), d, n, v, xi);
            assert_eq!(a.force, b.force);
            assert_eq!(a.xi_rate, b.xi_rate);
        }
    }

    #[test]
    fn the_slip_cap_keeps_a_slip_out_of_painleves_case() {
        // W_nn = 2, W_nt = 0.5 (1/kg): at μ = 10 a slip with σ = +1 has W_nn − μ σ W_nt = −3.
        let mu = capped_friction(10.0, 0.9, 2.0, 0.5);
        assert!((mu[0] - 3.6).abs() < 1e-12, "{mu:?}");
        assert!((2.0 - mu[0] * 0.5 - 0.1 * 2.0).abs() < 1e-12);
        assert_eq!(
            mu[1], 10.0,
            "σ W_nt < 0: the friction pulls the point out, no cap"
        );
        assert_eq!(capped_friction(10.0, 0.0, 2.0, 0.5), [10.0, 10.0], "off");
        assert_eq!(
            capped_friction(0.5, 0.9, 2.0, 0.5),
            [0.5, 0.5],
            "μ below the cap"
        );
        let inf = f64::INFINITY;
        assert_eq!(capped_friction(inf, 0.9, 2.0, 0.5), [inf, inf]);
        // The capped law slips at μ_eff F_n, and sticks only inside that cap.
        let law = ContactLaw::default();
        let (n, v) = ([0.0, 1.0], [-1.0, 0.0]); // v_t = +1: trial force > 0, σ = +1
        let f = CappedLaw { law: &law, mu }.force(1e-7, n, v, 0.0);
        assert!(!f.sticking);
        assert!((f.tangential_force + mu[0] * f.normal_force).abs() < 1e-12);
        let (_, gt) = CappedLaw { law: &law, mu }.switching_values(1e-7, n, [-1e-5, 0.0], 0.0);
        assert!((gt - (mu[0] * 0.5 - 0.5)).abs() < 1e-12, "{gt}");
    }

    #[test]
    fn frictionless_has_no_tangential_force() {
        let law = ContactLaw {
            friction: 0.0,
            ..ContactLaw::default()
        };
        let f = force(&law, 1e-7, [1.0, 0.0], [0.0, 3.0], 1e-6);
        assert_eq!(f.tangential_force, 0.0);
    }

    #[test]
    fn uncapped_friction_acts_as_glue() {
        let law = ContactLaw {
            friction: f64::INFINITY,
            ..ContactLaw::default()
        };
        // Pulling away (no normal force) still transmits tangential force: the ill-posed case.
        let f = force(&law, 1e-9, [1.0, 0.0], [1.0, 0.1], 1e-6);
        assert_eq!(f.normal_force, 0.0);
        assert!(f.sticking && f.tangential_force.abs() > 0.0);
    }

    #[test]
    fn proximal_joint_contact_is_left_to_the_previous_link() {
        // Obstacle centre behind the start of link 1: closest point is its proximal joint.
        let g = geometry(1, [0.0, 0.0], [1.0, 0.0], 1.0, [-0.1, 0.05], 0.2);
        assert!(g.depth > 0.0 && g.event < 0.0);
        let g0 = geometry(0, [0.0, 0.0], [1.0, 0.0], 1.0, [-0.1, 0.05], 0.2);
        assert!(g0.event > 0.0);
    }
}
