//! Motion mapping (the paper's Motion Mapping view): which joint of one model each joint of another
//! corresponds to, found by name through alias tables (H-Anim, CMU BVH, Mixamo) with L/R mirroring and
//! explicit pairs, and the transfer of a motion through such a mapping onto a model with other bone
//! lengths and another rest pose.

pub mod aliases;
pub mod transfer;

use std::collections::HashMap;

pub use aliases::Convention;

/// How a pair was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum How {
    /// Given by the user (`MAP a TO b`).
    Explicit,
    /// The same name.
    Name,
    /// Names of the same joint in the conventions' tables.
    Alias,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Pair {
    pub source: String,
    pub target: String,
    pub how: How,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mapping {
    pub source_convention: Convention,
    pub target_convention: Convention,
    pub pairs: Vec<Pair>,
    pub unmatched_source: Vec<String>,
    pub unmatched_target: Vec<String>,
}

impl Mapping {
    pub fn target_of(&self, source: &str) -> Option<&str> {
        self.pairs.iter().find(|p| p.source == source).map(|p| p.target.as_str())
    }
}

/// Assigns each source joint a target joint: explicit pairs first, then equal names, then the alias
/// tables (with left and right swapped when `mirror`).
pub fn auto_map(source: &[String], target: &[String], explicit: &[(String, String)], mirror: bool) -> Mapping {
    let sc = aliases::convention(source);
    let tc = aliases::convention(target);
    let mut pairs: Vec<Pair> = Vec::new();
    let mut used_t: Vec<bool> = vec![false; target.len()];
    let mut done_s: Vec<bool> = vec![false; source.len()];
    let take = |si: usize, ti: usize, how: How, pairs: &mut Vec<Pair>, used_t: &mut [bool], done_s: &mut [bool]| {
        if !done_s[si] && !used_t[ti] {
            pairs.push(Pair { source: source[si].clone(), target: target[ti].clone(), how });
            done_s[si] = true;
            used_t[ti] = true;
        }
    };
    for (a, b) in explicit {
        if let (Some(si), Some(ti)) = (source.iter().position(|s| s == a), target.iter().position(|t| t == b)) {
            take(si, ti, How::Explicit, &mut pairs, &mut used_t, &mut done_s);
        }
    }
    if !mirror {
        for (si, name) in source.iter().enumerate() {
            if let Some(ti) = target.iter().position(|t| t == name) {
                take(si, ti, How::Name, &mut pairs, &mut used_t, &mut done_s);
            }
        }
    }
    let target_canon: HashMap<String, usize> =
        target.iter().enumerate().filter_map(|(k, t)| aliases::canonical(t, tc).map(|c| (c, k))).collect();
    for (si, name) in source.iter().enumerate() {
        let Some(mut c) = aliases::canonical(name, sc) else { continue };
        if mirror {
            c = aliases::mirrored(&c);
        }
        if let Some(&ti) = target_canon.get(&c) {
            take(si, ti, How::Alias, &mut pairs, &mut used_t, &mut done_s);
        }
    }
    Mapping {
        source_convention: sc,
        target_convention: tc,
        unmatched_source: source.iter().zip(&done_s).filter(|(_, d)| !**d).map(|(s, _)| s.clone()).collect(),
        unmatched_target: target.iter().zip(&used_t).filter(|(_, u)| !**u).map(|(t, _)| t.clone()).collect(),
        pairs,
    }
}

/// The joint names of a scene's first skeleton (a Humanoid's, else any joints'), parents first.
pub fn joint_names(scene: &crate::scene::Scene) -> Vec<String> {
    use crate::scene::hanim;
    let root = hanim::humanoids(scene).into_iter().next();
    match root {
        Some(h) => hanim::joints_under(scene, h).into_iter().map(|j| j.name).collect(),
        None => scene.roots().into_iter().flat_map(|r| hanim::joints_under(scene, r)).map(|j| j.name).collect(),
    }
}
