//! The physics of the chain: the equations of motion (paper Eq. 1–6) in O(N), the articulated-body
//! recursion that solves them, the link–obstacle contact law and the planar geometry under it.

pub mod aba;
pub mod contact;
pub mod geometry;
pub mod impact;
pub mod model;
pub mod rigid;
