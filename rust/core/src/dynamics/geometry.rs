//! Planar geometry used by contact detection, validation and the planner: chain joint positions
//! (docs/model.md), the closest point of a link segment to an obstacle centre, and how deep a
//! pose reaches into obstacles.

use crate::params::Obstacle;

/// Joint positions `p_0 = 0, p_i = p_{i-1} + L_i (cos θ_i, sin θ_i)` (docs/model.md), written into
/// `out` (length N+1). Angles are absolute, from +x, CCW.
pub fn joint_positions_into(lengths: &[f64], angles: &[f64], out: &mut Vec<[f64; 2]>) {
    out.clear();
    let mut p = [0.0, 0.0];
    out.push(p);
    for (l, th) in lengths.iter().zip(angles) {
        let (s, c) = libm::sincos(*th); // as the simulator's kinematics, bit for bit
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
