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

impl How {
    /// The word the command line and `--json` use.
    pub fn as_str(self) -> &'static str {
        match self {
            How::Explicit => "explicit",
            How::Name => "name",
            How::Alias => "alias",
        }
    }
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

/// A pair naming a joint its skeleton lacks, or a skeleton with no joints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error("{side} has no joint named {name}{}", closest_text(closest))]
    NoJoint { side: &'static str, name: String, closest: Vec<String> },
    #[error("{side} has no skeleton: no Humanoid, Joint or BVH joint to map")]
    NoSkeleton { side: &'static str },
}

impl MapError {
    /// Which skeleton the error is about: "the source" or "the target".
    pub fn side(&self) -> &'static str {
        match self {
            MapError::NoJoint { side, .. } | MapError::NoSkeleton { side } => side,
        }
    }
}

fn closest_text(closest: &[String]) -> String {
    if closest.is_empty() { String::new() } else { format!("; the closest: {}", closest.join(", ")) }
}

/// The three joint names closest to `name` (by edit distance, ties by name).
pub fn closest_joints(name: &str, joints: &[String]) -> Vec<String> {
    let lower = name.to_lowercase();
    let mut by: Vec<(usize, &String)> =
        joints.iter().map(|j| (crate::vrml::error::edit_distance(&lower, &j.to_lowercase()), j)).collect();
    by.sort();
    by.into_iter().take(3).map(|(_, j)| j.clone()).collect()
}

/// Checks that both skeletons have joints and that every explicit pair names joints they have.
pub fn check_pairs(source: &[String], target: &[String], explicit: &[(String, String)]) -> Result<(), MapError> {
    for (side, joints) in [("the source", source), ("the target", target)] {
        if joints.is_empty() {
            return Err(MapError::NoSkeleton { side });
        }
    }
    for (a, b) in explicit {
        for (side, name, joints) in [("the source", a, source), ("the target", b, target)] {
            if !joints.iter().any(|j| j == name) {
                return Err(MapError::NoJoint { side, name: name.clone(), closest: closest_joints(name, joints) });
            }
        }
    }
    Ok(())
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
