//! The Motion Adjustment view (Table 1 tasks 17–19): a motion's crop, the distance it travels besides
//! its own, its speed and repeat count, nudged or typed. What changed becomes CROP, JOIN … WITH
//! translation, CHANGE SPEED and DUPLICATE, in that order, previewed on every key and accepted together
//! with Enter; Esc puts them back.

use animdb::ops::ast::{JoinWith, Path, Statement};

use super::fields::{Field, Fields, Step};

const CROP: usize = 0;
const TRAVEL: usize = 1;
const SPEED: usize = 4;
const TIMES: usize = 5;

pub struct AdjustView {
    /// The motion, as statements name it: `petting`, `Scene.model.motion`.
    pub target: Option<String>,
    pub fields: Fields,
    /// Its duration now (seconds), when known.
    pub duration: Option<f64>,
}

fn travel(label: &'static str) -> Field {
    Field::new(label, 0.0, Step::Add { fine: 0.01, coarse: 0.1 }, (-1000.0, 1000.0), " m")
}

impl Default for AdjustView {
    fn default() -> Self {
        AdjustView {
            target: None,
            fields: Fields::new(vec![
                Field::new("keep the first", 100.0, Step::Add { fine: 1.0, coarse: 10.0 }, (1.0, 100.0), " %"),
                travel("travel x"),
                travel("travel y"),
                travel("travel z"),
                Field::new("speed", 1.0, Step::Times { fine: 0.1, coarse: 1.0 }, (0.01, 100.0), "×"),
                Field::new("play it", 1.0, Step::Whole { coarse: 5.0 }, (1.0, 1000.0), " times"),
            ]),
            duration: None,
        }
    }
}

impl AdjustView {
    /// Adjusts motion `path`; another motion starts with no change.
    pub fn open(&mut self, path: &str) {
        if self.target.as_deref() != Some(path) {
            self.target = Some(path.to_string());
            self.fields.start_over();
        }
    }

    /// The duration the adjustments give: cropped, sped up, repeated.
    pub fn adjusted(&self) -> Option<f64> {
        let f = &self.fields;
        Some(self.duration? * f.value(CROP) / 100.0 / f.value(SPEED) * f.value(TIMES))
    }

    pub fn pending(&self) -> Vec<Statement> {
        let Some(m) = &self.target else { return Vec::new() };
        let motion = || Path(m.split('.').map(str::to_string).collect());
        let f = &self.fields;
        let mut out = Vec::new();
        if f.fields[CROP].changed() {
            out.push(Statement::Crop { motion: motion(), percent: f.value(CROP), save_as: None });
        }
        if (TRAVEL..TRAVEL + 3).any(|k| f.fields[k].changed()) {
            let t = [f.value(TRAVEL), f.value(TRAVEL + 1), f.value(TRAVEL + 2)];
            out.push(Statement::Join { motion: motion(), with: JoinWith::Translation(t), when: None, save_as: None });
        }
        if f.fields[SPEED].changed() {
            out.push(Statement::ChangeSpeed { motion: motion(), factor: f.value(SPEED), save_as: None });
        }
        if f.fields[TIMES].changed() {
            out.push(Statement::Duplicate { motion: motion(), times: f.value(TIMES), save_as: None });
        }
        out
    }

    pub fn command(&mut self, name: &str) {
        if name == "back" {
            self.fields.reset();
        } else {
            self.fields.command(name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_changed_becomes_crop_speed_and_duplicate_in_that_order() {
        let mut a = AdjustView::default();
        a.open("Maggie_kickingDog_rollingBall.green_ball.rolling");
        a.duration = Some(1.0);
        assert!(a.pending().is_empty());
        a.fields.cursor = SPEED;
        a.command("coarse");
        a.command("nudge_up");
        a.command("down");
        a.command("coarse");
        a.command("nudge_up");
        let texts: Vec<String> = a.pending().iter().map(|s| s.to_string()).collect();
        assert_eq!(
            texts,
            [
                "CHANGE SPEED Maggie_kickingDog_rollingBall.green_ball.rolling BY 2",
                "DUPLICATE Maggie_kickingDog_rollingBall.green_ball.rolling BY 2"
            ]
        );
        assert_eq!(a.adjusted(), Some(1.0), "twice as fast, twice over");
        a.fields.cursor = CROP;
        a.fields.set_selected("10").unwrap();
        assert_eq!(a.pending()[0].to_string(), "CROP Maggie_kickingDog_rollingBall.green_ball.rolling BY 10");
        a.fields.cursor = TRAVEL;
        a.fields.set_selected("0.6").unwrap();
        a.command("down");
        a.fields.set_selected("0.4").unwrap();
        let texts: Vec<String> = a.pending().iter().map(|s| s.to_string()).collect();
        assert_eq!(texts[1], "JOIN Maggie_kickingDog_rollingBall.green_ball.rolling WITH translation (0.6, 0.4, 0)");
        assert_eq!(texts.len(), 4, "crop, travel, speed, repeat");
        a.command("back");
        assert!(a.pending().is_empty());
    }
}
