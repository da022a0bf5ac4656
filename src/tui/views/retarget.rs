//! The Retarget view (Table 1 task 20): a motion, the object its end effector goes to and the offset
//! from the object's origin (nudged by keys), the end effector (inferred unless chosen), the contact
//! (the playhead, when set), the chain's length and HOLD. The RETARGET they make is pending and
//! previewed on every key, with what the result measures; Enter accepts it.

use animdb::ops::ast::{Keep, Path, Statement, Time};

use super::fields::{Field, Fields, Step};

pub struct RetargetView {
    /// The motion, as statements name it: `Scene.model.motion`.
    pub motion: Option<String>,
    /// The object the end effector goes to (`nothing`: the world's origin).
    pub target: Option<String>,
    pub effector: Option<String>,
    /// Seconds; None: found from the motion.
    pub contact: Option<f64>,
    pub hold: bool,
    /// The joint KEEP holds below or above a height, if any.
    pub keep: Option<String>,
    /// Offset x, y, z from the target's origin, the chain's length (0: as long as it takes), and
    /// KEEP's side and height.
    pub fields: Fields,
}

const CHAIN: usize = 3;
const KEEP_SIDE: usize = 4;
const KEEP_HEIGHT: usize = 5;

impl Default for RetargetView {
    fn default() -> Self {
        let offset = |l| Field::new(l, 0.0, Step::Add { fine: 0.01, coarse: 0.1 }, (-100.0, 100.0), " m");
        let mut chain = Field::new("chain", 0.0, Step::Whole { coarse: 1.0 }, (0.0, 8.0), " joints");
        chain.none = Some("as long as it takes");
        RetargetView {
            motion: None,
            target: None,
            effector: None,
            contact: None,
            hold: false,
            keep: None,
            fields: Fields::new(vec![
                offset("offset x"),
                offset("offset y"),
                offset("offset z"),
                chain,
                Field::new("keep it", 0.0, Step::Choice(&["below", "above"]), (0.0, 1.0), ""),
                Field::new("keep at height", 1.0, Step::Add { fine: 0.01, coarse: 0.1 }, (-100.0, 100.0), " m"),
            ]),
        }
    }
}

impl RetargetView {
    /// Retargets motion `path`; another motion starts afresh.
    pub fn open(&mut self, path: &str) {
        if self.motion.as_deref() != Some(path) {
            *self = RetargetView { target: self.target.take(), ..RetargetView::default() };
            self.motion = Some(path.to_string());
        }
    }

    pub fn pending(&self) -> Option<Statement> {
        let motion = Path(self.motion.as_ref()?.split('.').map(str::to_string).collect());
        let target = Path(vec![self.target.clone()?]);
        let f = &self.fields;
        let point = Some([f.value(0), f.value(1), f.value(2)]);
        let chain = (f.value(CHAIN) > 0.0).then_some(f.value(CHAIN) as usize);
        Some(Statement::Retarget {
            motion,
            target,
            point,
            effector: self.effector.clone(),
            keep: self
                .keep
                .iter()
                .map(|j| Keep { joint: j.clone(), below: f.value(KEEP_SIDE) == 0.0, height: f.value(KEEP_HEIGHT) })
                .collect(),
            contact: self.contact.map(Time::Seconds),
            chain,
            hold: self.hold,
            save_as: None,
        })
    }

    /// Runs a command at playhead `time`; an error says why it did nothing.
    pub fn command(&mut self, name: &str, time: f64) -> Result<(), String> {
        match name {
            "contact_here" => self.contact = Some((time * 1000.0).round() / 1000.0),
            "contact_found" if self.contact.is_none() => {
                return Err("the contact is found from the motion already".into());
            }
            "contact_found" => self.contact = None,
            "hold" => self.hold = !self.hold,
            "effector_found" if self.effector.is_none() => return Err("the end effector is inferred already".into()),
            "effector_found" => self.effector = None,
            "back" => {
                let keep = (self.motion.take(), self.target.take());
                *self = RetargetView::default();
                (self.motion, self.target) = keep;
            }
            _ => {
                self.fields.command(name);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_form_makes_table3s_retarget() {
        let mut r = RetargetView::default();
        assert_eq!(r.pending(), None);
        r.open("Maggie_pettingDog.Maggie.petting");
        r.target = Some("dog".into());
        r.fields.coarse = true;
        r.fields.command("nudge_up");
        r.fields.command("down");
        for _ in 0..3 {
            r.fields.command("nudge_up");
        }
        assert_eq!(r.pending().unwrap().to_string(), "RETARGET Maggie_pettingDog.Maggie.petting TO dog (0.1, 0.3, 0)");
        r.command("contact_here", 0.4).unwrap();
        r.command("hold", 0.0).unwrap();
        r.fields.cursor = CHAIN;
        r.fields.coarse = false;
        r.fields.command("nudge_up");
        r.fields.command("nudge_up");
        r.fields.command("nudge_up");
        let s = r.pending().unwrap().to_string();
        assert!(s.ends_with("TO dog (0.1, 0.3, 0) CONTACT 0.4s CHAIN 3 HOLD"), "{s}");
        r.keep = Some("r_elbow".into());
        r.fields.cursor = KEEP_HEIGHT;
        r.fields.set_selected("1.1").unwrap();
        assert!(r.pending().unwrap().to_string().contains("KEEP r_elbow BELOW 1.1"), "{}", r.pending().unwrap());
        r.command("back", 0.0).unwrap();
        assert!(r.command("effector_found", 0.0).is_err());
        assert_eq!(r.pending().unwrap().to_string(), "RETARGET Maggie_pettingDog.Maggie.petting TO dog (0, 0, 0)");
    }
}
