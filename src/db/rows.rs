//! An object's scene graph as rows for the `node` table, held by columns.
//!
//! A scene of two million top-level Transforms has six million nodes: as a struct a row with three
//! strings of its own they were 900 MB beside a scene graph of 540 MB. Here a row is its parent, the
//! number of its type among the few an object has, and where its DEF and H-Anim names lie in one
//! string each: under 30 bytes.

const NONE: u32 = u32::MAX;

/// Optional strings in one buffer: each is a span of `text`, or [`NONE`].
#[derive(Debug, Clone, Default, PartialEq)]
struct Texts {
    text: String,
    spans: Vec<(u32, u32)>,
}

impl Texts {
    fn push(&mut self, s: Option<&str>) {
        self.spans.push(match s {
            Some(s) => {
                let start = self.text.len() as u32;
                self.text.push_str(s);
                (start, s.len() as u32)
            }
            None => (NONE, 0),
        });
    }

    fn get(&self, k: usize) -> Option<&str> {
        let (start, len) = self.spans[k];
        (start != NONE).then(|| &self.text[start as usize..(start + len) as usize])
    }
}

/// The rows, depth first, each numbered by its place.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NodeRows {
    parents: Vec<u32>,
    types: Vec<u16>,
    type_names: Vec<String>,
    defs: Texts,
    names: Texts,
}

/// One row, borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row<'a> {
    pub index: u32,
    pub parent: Option<u32>,
    pub node_type: &'a str,
    pub def: Option<&'a str>,
    pub name: Option<&'a str>,
}

impl NodeRows {
    /// Adds a row; returns its index.
    pub fn push(&mut self, parent: Option<u32>, node_type: &str, def: Option<&str>, name: Option<&str>) -> u32 {
        let index = self.parents.len() as u32;
        let t = match self.type_names.iter().position(|t| t == node_type) {
            Some(t) => t,
            None => {
                self.type_names.push(node_type.to_string());
                self.type_names.len() - 1
            }
        };
        self.parents.push(parent.unwrap_or(NONE));
        self.types.push(u16::try_from(t).unwrap_or(u16::MAX));
        self.defs.push(def);
        self.names.push(name);
        index
    }

    pub fn len(&self) -> usize {
        self.parents.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    pub fn get(&self, k: usize) -> Row<'_> {
        let parent = self.parents[k];
        // More types than a u16 numbers (a file of that many PROTOs) share the last number's name.
        let t = (self.types[k] as usize).min(self.type_names.len() - 1);
        Row {
            index: k as u32,
            parent: (parent != NONE).then_some(parent),
            node_type: &self.type_names[t],
            def: self.defs.get(k),
            name: self.names.get(k),
        }
    }

    pub fn iter(&self) -> impl ExactSizeIterator<Item = Row<'_>> + '_ {
        (0..self.len()).map(|k| self.get(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_come_back_as_they_were_put() {
        let mut rows = NodeRows::default();
        assert_eq!(rows.push(None, "Transform", Some("T0"), None), 0);
        assert_eq!(rows.push(Some(0), "Shape", None, None), 1);
        assert_eq!(rows.push(Some(1), "Joint", Some(""), Some("l_knee")), 2);
        assert_eq!(rows.push(None, "Transform", Some("T1"), None), 3);
        assert_eq!(rows.len(), 4);
        assert_eq!(
            rows.get(2),
            Row { index: 2, parent: Some(1), node_type: "Joint", def: Some(""), name: Some("l_knee") }
        );
        let types: Vec<&str> = rows.iter().map(|r| r.node_type).collect();
        assert_eq!(types, ["Transform", "Shape", "Joint", "Transform"]);
        assert_eq!((rows.get(3).def, rows.get(1).def, rows.get(0).parent), (Some("T1"), None, None));
    }
}
