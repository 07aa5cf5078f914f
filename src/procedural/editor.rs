//! The rules editor of the panel: the text being edited and the last rules that parsed.

use super::*;
use bevy::prelude::*;
use lsystem::LSystem;

/// The rules editor's text and the last rules that parsed.
#[derive(Resource, Clone)]
pub struct RuleEditor {
    pub text: String,
    pub good: LSystem,
    pub error: Option<String>,
}

impl Default for RuleEditor {
    fn default() -> Self {
        let p = tree::preset("g").expect("preset g");
        Self {
            text: p.rules_text(),
            good: p.lsystem(),
            error: None,
        }
    }
}

impl RuleEditor {
    /// Parses the text; on success it becomes the rules custom trees use, on failure the last
    /// good rules stay and the error (with line and column) is kept for the panel.
    pub fn apply(&mut self) -> Result<(), String> {
        match LSystem::parse(&self.text) {
            Ok(l) => {
                self.good = l;
                self.error = None;
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.error = Some(msg.clone());
                Err(msg)
            }
        }
    }
}
