//! What one statement may build. Each statement is checked on its own (a factor above 0, a window
//! inside the motion), but what grows is the result: DUPLICATE twice by 1000, a scene inserted into
//! itself twenty times, a speed of 1e-307. A result past these limits is refused, naming the
//! statement, before the session takes it; and a result holding a number that is not finite is
//! refused too, since no VRML reader (this one included) takes it back.

use crate::scene::{FieldValue, Scene};

/// Nodes in one scene or motion.
pub const MAX_NODES: usize = 1_000_000;
/// Numbers in its fields (keys and key values above all).
pub const MAX_NUMBERS: usize = 50_000_000;
/// Seconds a motion may last: a little over eleven days.
pub const MAX_DURATION: f64 = 1e6;
/// Keys a retimed motion may have.
pub const MAX_KEYS: usize = 1_000_000;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("the result would have {0} nodes, more than the {MAX_NODES} a scene may have")]
    Nodes(usize),
    #[error("the result would hold {0} numbers, more than the {MAX_NUMBERS} a scene may hold")]
    Numbers(usize),
    #[error("the result would last {0:e} s, longer than the {MAX_DURATION:e} s a motion may last")]
    Duration(f64),
    #[error(
        "the result would hold a number that is not finite ({value}) in {field} of {node}: no VRML reader takes it back"
    )]
    NotFinite { value: String, field: String, node: String },
}

/// Checks a statement's result.
pub fn check(scene: &Scene) -> Result<(), LimitError> {
    if scene.nodes.len() > MAX_NODES {
        return Err(LimitError::Nodes(scene.nodes.len()));
    }
    let mut numbers = 0usize;
    for node in scene.nodes.iter() {
        for f in node.fields.iter() {
            numbers = numbers.saturating_add(count(&f.value));
            if let Some(bad) = first_not_finite(&f.value) {
                let name = node.def.map(str::to_string).unwrap_or_else(|| node.type_name().to_string());
                return Err(LimitError::NotFinite { value: bad, field: f.name.to_string(), node: name });
            }
            if f.name == "cycleInterval"
                && let FieldValue::Time(t) = f.value
                && t > MAX_DURATION
            {
                return Err(LimitError::Duration(t));
            }
        }
    }
    if numbers > MAX_NUMBERS {
        return Err(LimitError::Numbers(numbers));
    }
    Ok(())
}

/// Checks what a statement that puts `part` into `target` would build, before it builds it: a scene
/// inserted into itself doubles each time, and building past the limit first would take the memory
/// the limit is there to keep.
pub fn check_sum(target: &Scene, part: &Scene) -> Result<(), LimitError> {
    let nodes = target.nodes.len().saturating_add(part.nodes.len());
    if nodes > MAX_NODES {
        return Err(LimitError::Nodes(nodes));
    }
    let numbers = numbers(target).saturating_add(numbers(part));
    if numbers > MAX_NUMBERS {
        return Err(LimitError::Numbers(numbers));
    }
    Ok(())
}

fn numbers(scene: &Scene) -> usize {
    scene.nodes.iter().flat_map(|n| n.fields).fold(0usize, |sum, f| sum.saturating_add(count(&f.value)))
}

fn count(v: &FieldValue) -> usize {
    match v {
        FieldValue::MColor(x) | FieldValue::MVec3f(x) => x.len() * 3,
        FieldValue::MFloat(x) => x.len(),
        FieldValue::MInt32(x) => x.len(),
        FieldValue::MRotation(x) => x.len() * 4,
        FieldValue::MTime(x) => x.len(),
        FieldValue::MVec2f(x) => x.len() * 2,
        _ => 1,
    }
}

fn first_not_finite(v: &FieldValue) -> Option<String> {
    let f32s: &[f32] = match v {
        FieldValue::Float(x) => std::slice::from_ref(x),
        FieldValue::Color(x) | FieldValue::Vec3f(x) => x,
        FieldValue::Rotation(x) => x,
        FieldValue::Vec2f(x) => x,
        FieldValue::MFloat(x) => x,
        FieldValue::MColor(x) | FieldValue::MVec3f(x) => x.as_flattened(),
        FieldValue::MRotation(x) => x.as_flattened(),
        FieldValue::MVec2f(x) => x.as_flattened(),
        FieldValue::Time(t) => return (!t.is_finite()).then(|| t.to_string()),
        FieldValue::MTime(x) => return x.iter().find(|t| !t.is_finite()).map(|t| t.to_string()),
        _ => return None,
    };
    f32s.iter().find(|x| !x.is_finite()).map(|x| x.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_result_past_a_limit_or_not_finite_is_refused() {
        let mut p = crate::vrml::read_str(
            "#VRML V2.0 utf8\nDEF T TimeSensor { cycleInterval 2 }\nDEF X Transform { translation 1 2 3 }\n",
        )
        .unwrap();
        assert_eq!(check(&p.scene), Ok(()));
        let x = p.scene.find_def("X").unwrap();
        p.scene.node_mut(x).fields[0].value = FieldValue::Vec3f([f32::NAN, 0.0, 0.0]);
        assert!(matches!(check(&p.scene), Err(LimitError::NotFinite { ref node, .. }) if node == "X"));
        p.scene.node_mut(x).fields[0].value = FieldValue::Vec3f([0.0; 3]);
        let t = p.scene.find_def("T").unwrap();
        p.scene.node_mut(t).fields[0].value = FieldValue::Time(f64::INFINITY);
        assert!(matches!(check(&p.scene), Err(LimitError::NotFinite { .. })));
        p.scene.node_mut(t).fields[0].value = FieldValue::Time(1e7);
        assert_eq!(check(&p.scene), Err(LimitError::Duration(1e7)));
    }

    #[test]
    fn a_sum_past_a_limit_is_refused_before_it_is_built() {
        let mut big = Scene::default();
        for _ in 0..MAX_NODES / 2 + 1 {
            big.add_node(crate::scene::Node::new("Group", crate::scene::NodeKind::Unknown));
        }
        let small = crate::vrml::read_str("#VRML V2.0 utf8\nGroup { }\n").unwrap().scene;
        assert_eq!(check_sum(&big, &small), Ok(()));
        assert_eq!(check_sum(&big, &big), Err(LimitError::Nodes(2 * (MAX_NODES / 2 + 1))));
        let mut many = Scene::default();
        let mut n = crate::scene::Node::new("Coordinate", crate::scene::NodeKind::Unknown);
        n.push_field(crate::scene::Field::new("point", FieldValue::MFloat(vec![0.0; MAX_NUMBERS / 2 + 1])));
        many.add_node(n);
        assert_eq!(check_sum(&many, &small), Ok(()));
        assert!(matches!(check_sum(&many, &many), Err(LimitError::Numbers(_))));
    }
}
