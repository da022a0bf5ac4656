//! Joint names of the common skeleton conventions, on the H-Anim names as the common ground.

/// How a skeleton names its joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    HAnim,
    /// CMU motion-capture BVH as converted by its authors (LeftHip, LeftKnee, LeftCollar, LeftShoulder…).
    Cmu,
    /// Mixamo and most game rigs (LeftUpLeg, LeftLeg, LeftShoulder as the clavicle, LeftArm…).
    Mixamo,
}

impl Convention {
    /// The word the command line and `--json` use.
    pub fn as_str(self) -> &'static str {
        match self {
            Convention::HAnim => "hanim",
            Convention::Cmu => "cmu",
            Convention::Mixamo => "mixamo",
        }
    }
}

/// A name lower-cased with prefixes (`mixamorig:`, `hanim_`) and separators removed.
pub fn normalise(name: &str) -> String {
    let n = name.rsplit(':').next().unwrap_or(name);
    let n = n.strip_prefix("hanim_").unwrap_or(n);
    n.chars().filter(|c| c.is_alphanumeric()).flat_map(char::to_lowercase).collect()
}

/// Guesses the convention of a skeleton from its joint names.
pub fn convention(joints: &[String]) -> Convention {
    let names: Vec<String> = joints.iter().map(|j| normalise(j)).collect();
    let has = |n: &str| names.iter().any(|x| x == n);
    if joints.iter().any(|j| j.starts_with("mixamorig")) || has("leftupleg") || has("leftarm") {
        Convention::Mixamo
    } else if has("leftcollar") || has("lhipjoint") || has("lefthip") {
        Convention::Cmu
    } else {
        Convention::HAnim
    }
}

// Left-side names; right ones follow by swapping left/right. Order: H-Anim name, then aliases.
const HANIM: &[(&str, &[&str])] = &[
    ("HumanoidRoot", &["humanoidroot", "root"]),
    ("sacroiliac", &["sacroiliac", "pelvis"]),
    ("l_hip", &["lhip"]),
    ("l_knee", &["lknee"]),
    ("l_ankle", &["lankle"]),
    ("l_midtarsal", &["lmidtarsal"]),
    ("vl5", &["vl5"]),
    ("vl1", &["vl1"]),
    ("vt1", &["vt1"]),
    ("l_sternoclavicular", &["lsternoclavicular"]),
    ("l_shoulder", &["lshoulder"]),
    ("l_elbow", &["lelbow"]),
    ("l_wrist", &["lwrist"]),
    ("vc4", &["vc4"]),
    ("skullbase", &["skullbase"]),
];

const CMU: &[(&str, &[&str])] = &[
    ("HumanoidRoot", &["hips"]),
    ("l_hip", &["lefthip", "leftupleg"]),
    ("l_knee", &["leftknee", "leftleg"]),
    ("l_ankle", &["leftankle", "leftfoot"]),
    ("l_midtarsal", &["lefttoe", "lefttoebase"]),
    ("vl1", &["lowerback", "spine"]),
    ("vt1", &["chest2", "spine1"]),
    ("l_sternoclavicular", &["leftcollar"]),
    ("l_shoulder", &["leftshoulder", "leftupperarm"]),
    ("l_elbow", &["leftelbow", "leftforearm"]),
    ("l_wrist", &["leftwrist", "lefthand"]),
    ("vc4", &["neck", "lowerneck"]),
    ("skullbase", &["head"]),
];

const MIXAMO: &[(&str, &[&str])] = &[
    ("HumanoidRoot", &["hips"]),
    ("l_hip", &["leftupleg", "leftthigh"]),
    ("l_knee", &["leftleg", "leftshin", "leftcalf"]),
    ("l_ankle", &["leftfoot"]),
    ("l_midtarsal", &["lefttoebase", "lefttoe"]),
    ("vl1", &["spine"]),
    ("vt1", &["spine2"]),
    ("l_sternoclavicular", &["leftshoulder", "leftclavicle"]),
    ("l_shoulder", &["leftarm", "leftupperarm"]),
    ("l_elbow", &["leftforearm", "leftlowerarm"]),
    ("l_wrist", &["lefthand"]),
    ("vc4", &["neck"]),
    ("skullbase", &["head"]),
];

fn swap_side(s: &str) -> Option<String> {
    if let Some(r) = s.strip_prefix("left") {
        return Some(format!("right{r}"));
    }
    if let Some(r) = s.strip_prefix("l_") {
        return Some(format!("r_{r}"));
    }
    if let Some(r) = s.strip_prefix('l') {
        return Some(format!("r{r}"));
    }
    None
}

/// The H-Anim name of a joint named `name` in a skeleton of `conv`, if the tables know it.
pub fn canonical(name: &str, conv: Convention) -> Option<String> {
    let n = normalise(name);
    let table = match conv {
        Convention::HAnim => HANIM,
        Convention::Cmu => CMU,
        Convention::Mixamo => MIXAMO,
    };
    for (hanim, aliases) in table {
        if aliases.contains(&n.as_str()) || normalise(hanim) == n {
            return Some(hanim.to_string());
        }
        // The right side of a left entry.
        if hanim.starts_with("l_") && aliases.iter().filter_map(|a| swap_side(a)).any(|a| a == n) {
            return swap_side(hanim);
        }
    }
    None
}

/// The H-Anim name of the other side (`l_knee` ↔ `r_knee`); a middle joint is its own mirror.
pub fn mirrored(hanim: &str) -> String {
    if let Some(r) = hanim.strip_prefix("l_") {
        format!("r_{r}")
    } else if let Some(r) = hanim.strip_prefix("r_") {
        format!("l_{r}")
    } else {
        hanim.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_each_convention() {
        assert_eq!(canonical("LeftUpLeg", Convention::Mixamo).as_deref(), Some("l_hip"));
        assert_eq!(canonical("mixamorig:RightForeArm", Convention::Mixamo).as_deref(), Some("r_elbow"));
        assert_eq!(canonical("mixamorig:LeftShoulder", Convention::Mixamo).as_deref(), Some("l_sternoclavicular"));
        assert_eq!(canonical("LeftShoulder", Convention::Cmu).as_deref(), Some("l_shoulder"));
        assert_eq!(canonical("RightHip", Convention::Cmu).as_deref(), Some("r_hip"));
        assert_eq!(canonical("hanim_r_knee", Convention::HAnim).as_deref(), Some("r_knee"));
        assert_eq!(canonical("LThumb", Convention::Cmu), None);
        assert_eq!(mirrored("l_wrist"), "r_wrist");
        assert_eq!(convention(&["Hips".into(), "LHipJoint".into(), "LeftHip".into()]), Convention::Cmu);
    }
}
