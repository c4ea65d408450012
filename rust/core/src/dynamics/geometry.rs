//! Planar geometry used by contact detection, validation and the planner: chain joint positions
//! (docs/model.md), the closest point of a link segment to an obstacle centre, and how deep a
//! pose reaches into obstacles.

use crate::params::Obstacle;

/// `(sin x, cos x)`, bit for bit `libm::sincos` (the Rust port of musl's, from FreeBSD's
/// msun: within 1 ulp), with its argument reduction and kernels inlined for |x| ≤ 9π/4, where
/// the chain's angles are; other arguments, and those within its reduction's cancellation test
/// of a multiple of π/2, go to `libm::sincos` itself. Every angle of a right-hand side passes
/// here, and the call, the tuple returns and the generic reduction were half of its cost.
#[inline(always)]
pub fn sincos(x: f64) -> (f64, f64) {
    // The constants (bit for bit) and operations of libm's `rem_pio2`, `k_sin` and `k_cos`.
    const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000); // first 33 bits of π/2
    const PIO2_1T: f64 = f64::from_bits(0x3dd0_b461_1a62_6331); // π/2 − PIO2_1
    let ix = (x.to_bits() >> 32) as u32 & 0x7fff_ffff;
    if ix <= 0x3fe9_21fb {
        // |x| ~≤ π/4: no reduction.
        if ix < 0x3e46_a09e {
            return (x, 1.0); // |x| < 2^-27 √2
        }
        return (k_sin(x, 0.0, false), k_cos(x, 0.0));
    }
    // The multiple k of π/2 of libm's fast cases (|x| ~≤ 9π/4), 0 where it takes the medium path.
    let k: i32 = if ix <= 0x400f_6a7a {
        if (ix & 0xfffff) == 0x921fb {
            0 // |x| ~= π/2 or π
        } else if ix <= 0x4002_d97c {
            1 // |x| ~≤ 3π/4
        } else {
            2
        }
    } else if ix <= 0x401c_463b {
        if ix <= 0x4015_fdbc {
            if ix == 0x4012_d97c {
                0 // |x| ~= 3π/2
            } else {
                3
            }
        } else if ix == 0x4019_21fb {
            0 // |x| ~= 2π
        } else {
            4
        }
    } else {
        0
    };
    if k == 0 {
        return libm::sincos(x);
    }
    let n = if x.is_sign_negative() { -k } else { k };
    let fk = f64::from(n);
    let (a, at) = (fk * PIO2_1, fk * PIO2_1T);
    let z = x - a;
    let y0 = z - at;
    let y1 = (z - y0) - at;
    let s = k_sin(y0, y1, true);
    let c = k_cos(y0, y1);
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// libm's `k_sin`: sin(x + y) for |x| ≤ π/4, y the tail of x (used when `iy`).
#[inline(always)]
fn k_sin(x: f64, y: f64, iy: bool) -> f64 {
    const S1: f64 = f64::from_bits(0xbfc5_5555_5555_5549);
    const S2: f64 = f64::from_bits(0x3f81_1111_1110_f8a6);
    const S3: f64 = f64::from_bits(0xbf2a_01a0_19c1_61d5);
    const S4: f64 = f64::from_bits(0x3ec7_1de3_57b1_fe7d);
    const S5: f64 = f64::from_bits(0xbe5a_e5e6_8a2b_9ceb);
    const S6: f64 = f64::from_bits(0x3de5_d93a_5acf_d57c);
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if iy {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    } else {
        x + v * (S1 + z * r)
    }
}

/// libm's `k_cos`: cos(x + y) for |x| ≤ π/4, y the tail of x.
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    const C1: f64 = f64::from_bits(0x3fa5_5555_5555_554c);
    const C2: f64 = f64::from_bits(0xbf56_c16c_16c1_5177);
    const C3: f64 = f64::from_bits(0x3efa_01a0_19cb_1590);
    const C4: f64 = f64::from_bits(0xbe92_7e4f_809c_52ad);
    const C5: f64 = f64::from_bits(0x3e21_ee9e_bdb4_b1c4);
    const C6: f64 = f64::from_bits(0xbda8_fae9_be88_38d4);
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// Joint positions `p_0 = 0, p_i = p_{i-1} + L_i (cos θ_i, sin θ_i)` (docs/model.md), written into
/// `out` (length N+1). Angles are absolute, from +x, CCW.
pub fn joint_positions_into(lengths: &[f64], angles: &[f64], out: &mut Vec<[f64; 2]>) {
    out.clear();
    let mut p = [0.0, 0.0];
    out.push(p);
    for (l, th) in lengths.iter().zip(angles) {
        let (s, c) = sincos(*th); // as the simulator's kinematics, bit for bit
        p = [p[0] + l * c, p[1] + l * s];
        out.push(p);
    }
}

/// Joint positions as a new vector (length N+1).
pub fn joint_positions(lengths: &[f64], angles: &[f64]) -> Vec<[f64; 2]> {
    let mut out = Vec::with_capacity(lengths.len() + 1);
    joint_positions_into(lengths, angles, &mut out);
    out
}

/// Closest point of segment `[a, b]` to point `o`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentClosest {
    /// Arc fraction of the closest point, clamped to [0, 1].
    pub s: f64,
    /// Unclamped projection fraction of `o` onto the segment's line.
    pub sigma: f64,
    /// The closest point.
    pub q: [f64; 2],
    /// Distance |q - o|.
    pub dist: f64,
}

/// Closest point of segment `[a, b]` to `o`.
#[inline]
pub fn segment_closest(a: [f64; 2], b: [f64; 2], o: [f64; 2]) -> SegmentClosest {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let sigma = if len2 > 0.0 {
        ((o[0] - a[0]) * d[0] + (o[1] - a[1]) * d[1]) / len2
    } else {
        0.0
    };
    let s = sigma.clamp(0.0, 1.0);
    let q = [a[0] + s * d[0], a[1] + s * d[1]];
    let dist = ((q[0] - o[0]).powi(2) + (q[1] - o[1]).powi(2)).sqrt();
    SegmentClosest { s, sigma, q, dist }
}

/// `(link i, obstacle j, closest distance between them)` for every link of the chain through
/// `joints` and every obstacle, links outer, obstacles inner, m.
pub fn link_obstacle_distances<'a>(
    joints: &'a [[f64; 2]],
    obstacles: &'a [Obstacle],
) -> impl Iterator<Item = (usize, usize, f64)> + 'a {
    joints.windows(2).enumerate().flat_map(move |(i, seg)| {
        obstacles
            .iter()
            .enumerate()
            .map(move |(j, o)| (i, j, segment_closest(seg[0], seg[1], [o.x, o.y]).dist))
    })
}

/// Summed penetration of the chain pose `angles` into `obstacles`,
/// `Σ max(0, r + thickness − dist(link, centre))` over links and obstacles (0 when free), m.
pub fn penetration(lengths: &[f64], angles: &[f64], thickness: f64, obstacles: &[Obstacle]) -> f64 {
    if obstacles.is_empty() {
        return 0.0;
    }
    let joints = joint_positions(lengths, angles);
    link_obstacle_distances(&joints, obstacles)
        .map(|(_, j, d)| (obstacles[j].radius + thickness - d).max(0.0))
        .fold(0.0, |total, depth| total + depth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sincos_is_libms_bit_for_bit() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        let mut xs = vec![0.0, -0.0, 1e-300, 1e-9, -3e-8, 1.0, 100.0, -1e6, 1e300];
        xs.extend([
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
        ]);
        // A dense sweep over ±3π, every multiple of π/4 with its neighbours a few ulp away
        // (the fast cases' bounds and libm's near-multiple tests), and random arguments.
        for i in -300_000..=300_000 {
            xs.push(i as f64 * 3.2e-5);
        }
        for k in -12..=12 {
            let c = k as f64 * FRAC_PI_4;
            for d in -64i64..=64 {
                xs.push(f64::from_bits((c.to_bits() as i64 + d) as u64));
                xs.push(c + d as f64 * 1e-7);
            }
            let m = k as f64 * FRAC_PI_2;
            for d in -8i64..=8 {
                xs.push(f64::from_bits((m.to_bits() as i64 + d) as u64));
            }
        }
        let mut r = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..200_000 {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            xs.push((r >> 11) as f64 / (1u64 << 53) as f64 * 16.0 - 8.0);
        }
        for x in xs {
            let (s, c) = sincos(x);
            let (ls, lc) = libm::sincos(x);
            assert!(
                s.to_bits() == ls.to_bits() || (s.is_nan() && ls.is_nan()),
                "sin({x:e}): {s:e} against {ls:e}"
            );
            assert!(
                c.to_bits() == lc.to_bits() || (c.is_nan() && lc.is_nan()),
                "cos({x:e}): {c:e} against {lc:e}"
            );
        }
    }

    #[test]
    fn straight_chain_along_x() {
        let p = joint_positions(&[0.1, 0.2], &[0.0, 0.0]);
        assert!((p[2][0] - 0.3).abs() < 1e-15 && p[2][1].abs() < 1e-15);
    }

    #[test]
    fn closest_point_interior_and_clamped() {
        let c = segment_closest([0.0, 0.0], [1.0, 0.0], [0.25, 0.5]);
        assert!((c.s - 0.25).abs() < 1e-15 && (c.dist - 0.5).abs() < 1e-15);
        let c = segment_closest([0.0, 0.0], [1.0, 0.0], [2.0, 0.0]);
        assert_eq!(c.s, 1.0);
        assert!((c.sigma - 2.0).abs() < 1e-15 && (c.dist - 1.0).abs() < 1e-15);
    }

    #[test]
    fn penetration_sums_the_overlap_of_each_link() {
        // A straight chain of two 0.1 m links along +x, an obstacle of radius 0.02 m centred
        // 0.01 m above the joint between them: both links pass 0.01 m from its centre.
        let o = [Obstacle {
            x: 0.1,
            y: 0.01,
            radius: 0.02,
        }];
        let p = penetration(&[0.1, 0.1], &[0.0, 0.0], 0.005, &o);
        assert!((p - 2.0 * (0.02 + 0.005 - 0.01)).abs() < 1e-15, "{p}");
        assert_eq!(penetration(&[0.1, 0.1], &[0.0, 0.0], 0.005, &[]), 0.0);
        // Pointing away (along -x), nothing touches.
        let away = std::f64::consts::PI;
        assert_eq!(penetration(&[0.1, 0.1], &[away, away], 0.005, &o), 0.0);
    }
}
