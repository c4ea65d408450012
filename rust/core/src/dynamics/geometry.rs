//! Planar geometry used by contact detection and validation: chain joint positions (docs/model.md) and
//! the closest point of a link segment to an obstacle centre.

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
}
