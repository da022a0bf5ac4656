//! A column of number fields that keys nudge (a fine or a coarse step) or a typed value sets: what the
//! Model Metadata and Motion Adjustment views edit. Each field knows the value that means "no change",
//! so a view writes only what changed.

/// How a step changes a value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Adds ± the step.
    Add { fine: f64, coarse: f64 },
    /// Multiplies or divides by 1 + the step.
    Times { fine: f64, coarse: f64 },
    /// Whole numbers, ± one (fine) or ± `coarse`.
    Whole { coarse: f64 },
    /// One of a few names, in turn.
    Choice(&'static [&'static str]),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub label: &'static str,
    pub value: f64,
    /// The value that means no change.
    pub identity: f64,
    pub step: Step,
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
    /// Shown for the value that means no change, where words say it better than the number.
    pub none: Option<&'static str>,
}

/// Numbers as a statement prints them: a step's sums without binary noise (0.3, not 0.30000000000000004).
fn clean(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    if r == 0.0 { 0.0 } else { r }
}

impl Field {
    pub fn new(label: &'static str, identity: f64, step: Step, (min, max): (f64, f64), unit: &'static str) -> Field {
        Field { label, value: identity, identity, step, min, max, unit, none: None }
    }

    pub fn changed(&self) -> bool {
        self.value != self.identity
    }

    pub fn nudge(&mut self, up: bool, coarse: bool) {
        let sign = if up { 1.0 } else { -1.0 };
        let v = match self.step {
            Step::Add { fine, coarse: c } => self.value + sign * if coarse { c } else { fine },
            Step::Times { fine, coarse: c } => {
                let f = 1.0 + if coarse { c } else { fine };
                if up { self.value * f } else { self.value / f }
            }
            Step::Whole { coarse: c } => self.value + sign * if coarse { c } else { 1.0 },
            Step::Choice(names) => {
                let n = names.len() as f64;
                (self.value + sign).rem_euclid(n)
            }
        };
        self.value = clean(v.clamp(self.min, self.max));
    }

    /// Sets the value from text; an error says what it takes.
    pub fn set(&mut self, text: &str) -> Result<(), String> {
        let text = text.trim();
        if let Step::Choice(names) = self.step {
            let k = names.iter().position(|n| n.eq_ignore_ascii_case(text));
            return match k {
                Some(k) => {
                    self.value = k as f64;
                    Ok(())
                }
                None => Err(format!("{} is one of {}", self.label, names.join(", "))),
            };
        }
        let v: f64 = text.parse().map_err(|_| format!("{}: a number, not {text:?}", self.label))?;
        if !v.is_finite() || v < self.min || v > self.max {
            return Err(format!("{} goes from {} to {}", self.label, self.min, self.max));
        }
        if matches!(self.step, Step::Whole { .. }) && v.fract() != 0.0 {
            return Err(format!("{}: a whole number, not {v}", self.label));
        }
        self.value = clean(v);
        Ok(())
    }

    pub fn shown(&self) -> String {
        if let (Some(words), false) = (self.none, self.changed()) {
            return words.to_string();
        }
        match self.step {
            Step::Choice(names) => names.get(self.value as usize).copied().unwrap_or("?").to_string(),
            _ => format!("{}{}", self.value, self.unit),
        }
    }

    /// How the value is written in the field's own text: what a prompt starts from.
    pub fn text(&self) -> String {
        match self.step {
            Step::Choice(names) => names.get(self.value as usize).copied().unwrap_or("").to_string(),
            _ => format!("{}", self.value),
        }
    }
}

/// The fields, the one the cursor is on, and whether steps are coarse.
#[derive(Debug, Clone, PartialEq)]
pub struct Fields {
    pub fields: Vec<Field>,
    pub cursor: usize,
    pub coarse: bool,
}

impl Fields {
    pub fn new(fields: Vec<Field>) -> Fields {
        Fields { fields, cursor: 0, coarse: false }
    }

    /// Runs a field command (`up`, `down`, `nudge_up`, `nudge_down`, `coarse`); false for any other.
    pub fn command(&mut self, name: &str) -> bool {
        let coarse = self.coarse;
        let Some(f) = self.fields.get_mut(self.cursor) else { return false };
        match name {
            "nudge_up" => f.nudge(true, coarse),
            "nudge_down" => f.nudge(false, coarse),
            "coarse" => self.coarse = !self.coarse,
            _ => match super::moved(self.cursor, name, self.fields.len(), 4) {
                Some(c) => self.cursor = c,
                None => return false,
            },
        }
        true
    }

    pub fn value(&self, k: usize) -> f64 {
        self.fields[k].value
    }

    /// A form for something else: no change, the first field, fine steps.
    pub fn start_over(&mut self) {
        self.reset();
        self.cursor = 0;
        self.coarse = false;
    }

    /// Every field back to no change.
    pub fn reset(&mut self) {
        for f in &mut self.fields {
            f.value = f.identity;
        }
    }

    pub fn selected(&self) -> Option<&Field> {
        self.fields.get(self.cursor)
    }

    pub fn set_selected(&mut self, text: &str) -> Result<(), String> {
        match self.fields.get_mut(self.cursor) {
            Some(f) => f.set(text),
            None => Err("no field".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_add_multiply_count_and_turn_without_noise() {
        let mut p = Field::new("x", 0.0, Step::Add { fine: 0.01, coarse: 0.1 }, (-100.0, 100.0), " m");
        for _ in 0..3 {
            p.nudge(true, false);
        }
        assert_eq!(p.value, 0.03);
        p.nudge(true, true);
        assert_eq!(p.value, 0.13);
        assert_eq!(p.shown(), "0.13 m");
        let mut s = Field::new("size", 1.0, Step::Times { fine: 0.01, coarse: 0.1 }, (0.01, 100.0), "×");
        s.nudge(true, true);
        s.nudge(false, true);
        assert_eq!(s.value, 1.0, "up then down is back");
        let mut n = Field::new("times", 1.0, Step::Whole { coarse: 5.0 }, (1.0, 100.0), "");
        n.nudge(false, false);
        assert_eq!(n.value, 1.0, "kept within its range");
        assert!(n.set("2.5").is_err() && n.set("3").is_ok() && n.value == 3.0);
        let mut a = Field::new("axis", 0.0, Step::Choice(&["x", "y", "z"]), (0.0, 2.0), "");
        a.nudge(false, false);
        assert_eq!(a.shown(), "z");
        assert!(a.set("Y").is_ok() && a.value == 1.0);
        assert!(a.set("w").unwrap_err().contains("x, y, z"));
    }

    #[test]
    fn the_cursor_moves_among_fields_and_reset_is_no_change() {
        let mut f = Fields::new(vec![
            Field::new("a", 0.0, Step::Add { fine: 1.0, coarse: 10.0 }, (-99.0, 99.0), ""),
            Field::new("b", 1.0, Step::Times { fine: 0.1, coarse: 1.0 }, (0.01, 99.0), ""),
        ]);
        assert!(f.command("down") && f.cursor == 1);
        assert!(f.command("coarse") && f.command("nudge_up"));
        assert_eq!(f.value(1), 2.0);
        assert!(f.fields[1].changed());
        f.reset();
        assert!(!f.fields.iter().any(Field::changed));
        assert!(!f.command("delete"));
    }
}
