//! The seven tools of Figure 3.3 (and the bare hand), built from rectangles.
//!
//! Tool frame: origin at the centre of the handle end, shaft along local `+y`, local `+x` to
//! the robot's right when the tool lies with angle 0 (pointing away from the robot). All
//! shafts are `W = 0.03` m wide; the dimensions are this reproduction's choice (the thesis
//! shows the tools only as pictures), made so that the protocol of §3.3.3 both succeeds and
//! fails at pulling the object, and so that §3.4.4 holds in kind: I and L have no protrusion on
//! the left, T, reverse L, J and C do, and C is longer than the others.
//!
//! | tool | shaft (m) | protrusions (m, at the far end unless said) |
//! |------|-----------|----------------------------------------------|
//! | I    | 0.40      | none |
//! | T    | 0.40      | cross bar 0.20 centred |
//! | L    | 0.40      | bar 0.10 to the right |
//! | RL   | 0.40      | bar 0.10 to the left (reverse L) |
//! | J    | 0.40      | bar 0.10 to the left, then a 0.06 prong back toward the handle |
//! | \|-  | 0.40      | bar 0.10 to the right at mid-shaft |
//! | C    | 0.50      | bars 0.08 to the left at both ends |

use serde::{Deserialize, Serialize};

use crate::error::{Result, TableError};
use crate::geometry::Rect;

/// Shaft width of every tool (m).
pub const SHAFT_WIDTH: f64 = 0.03;
/// Shaft length of the ordinary tools (m).
pub(crate) const SHAFT_LENGTH: f64 = 0.40;
/// Shaft length of the C tool (m), "longer than the other tools" (§3.4.4).
pub(crate) const C_SHAFT_LENGTH: f64 = 0.50;

/// Which tool lies on the desk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum ToolKind {
    /// No tool: the bare hand.
    Hand,
    /// I-shaped (trained).
    I,
    /// T-shaped (trained).
    T,
    /// L-shaped (untrained, similar).
    L,
    /// Reverse-L-shaped (untrained, similar).
    ReverseL,
    /// J-shaped (untrained, dissimilar).
    J,
    /// "|-"-shaped (untrained, dissimilar).
    SideBar,
    /// C-shaped (untrained, dissimilar, longer).
    C,
}

impl ToolKind {
    /// Every tool, hand first, in label order.
    pub const ALL: [ToolKind; 8] = [
        ToolKind::Hand,
        ToolKind::I,
        ToolKind::T,
        ToolKind::L,
        ToolKind::ReverseL,
        ToolKind::J,
        ToolKind::SideBar,
        ToolKind::C,
    ];

    /// Parses a tool name: `hand`, `I`, `T`, `L`, `RL` (or `reverseL`), `J`, `|-` (or `side`),
    /// `C`; case-insensitive.
    pub fn parse(name: &str) -> Result<Self> {
        let kind = match name.trim().to_ascii_lowercase().as_str() {
            "hand" | "none" => ToolKind::Hand,
            "i" => ToolKind::I,
            "t" => ToolKind::T,
            "l" => ToolKind::L,
            "rl" | "reversel" | "reverse-l" | "reverse_l" => ToolKind::ReverseL,
            "j" => ToolKind::J,
            "|-" | "|–" | "side" | "sidebar" => ToolKind::SideBar,
            "c" => ToolKind::C,
            _ => return Err(TableError::UnknownTool { name: name.to_string() }),
        };
        Ok(kind)
    }

    /// Parses a comma-separated list, e.g. `I,T`.
    pub fn parse_list(list: &str) -> Result<Vec<Self>> {
        list.split(',').map(Self::parse).collect()
    }

    /// The canonical short name (inverse of [`ToolKind::parse`]).
    pub fn name(self) -> &'static str {
        match self {
            ToolKind::Hand => "hand",
            ToolKind::I => "I",
            ToolKind::T => "T",
            ToolKind::L => "L",
            ToolKind::ReverseL => "RL",
            ToolKind::J => "J",
            ToolKind::SideBar => "|-",
            ToolKind::C => "C",
        }
    }

    /// Integer label (index in [`ToolKind::ALL`]); for analysis only, never for training.
    pub fn label(self) -> i64 {
        ToolKind::ALL.iter().position(|&k| k == self).unwrap_or(0) as i64
    }

    /// Shaft length (m).
    pub fn shaft_length(self) -> f64 {
        if self == ToolKind::C { C_SHAFT_LENGTH } else { SHAFT_LENGTH }
    }

    /// The tool's rectangles in the tool frame (empty for the bare hand).
    pub fn rects(self) -> Vec<Rect> {
        let w = SHAFT_WIDTH;
        let h = w / 2.0;
        let len = self.shaft_length();
        let shaft = Rect::span(-h, h, 0.0, len);
        let tip = |x0: f64, x1: f64| Rect::span(x0, x1, len - w, len);
        match self {
            ToolKind::Hand => vec![],
            ToolKind::I => vec![shaft],
            ToolKind::T => vec![shaft, tip(-0.10, 0.10)],
            ToolKind::L => vec![shaft, tip(h, 0.10)],
            ToolKind::ReverseL => vec![shaft, tip(-0.10, -h)],
            ToolKind::J => vec![shaft, tip(-0.10, -h), Rect::span(-0.10, -0.10 + w, len - w - 0.06, len - w)],
            ToolKind::SideBar => vec![shaft, Rect::span(h, 0.10, len / 2.0 - h, len / 2.0 + h)],
            ToolKind::C => vec![shaft, tip(-0.08, -h), Rect::span(-0.08, -h, 0.0, w)],
        }
    }
}

impl std::fmt::Display for ToolKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
