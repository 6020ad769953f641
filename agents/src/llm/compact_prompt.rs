//! The compact rendering of a UAV prompt's variable blocks (`prompts.style = "compact"`).
//!
//! The server processes the variable part anew for every UAV and step, so its length bounds
//! the decision rate. The compact form carries what the paper's blocks carry, in fewer
//! tokens: decisions as two-character codes (`F1` = FASTER t1), recalled examples grouped by
//! decision in one fixed order, the observation as bare integers with the rows that are
//! zero by construction left out, and rewards in whole tenths (the paper's template prints 0.01).
//! The codes and the layout are explained once, in the constant system part.

use std::fmt::Write as _;

use super::actions::{UavDecision, transport_letter};
use super::memory::Neighbour;
use crate::ActionMask;
use crate::encoder::Grid;

/// What an empty example list reads as.
const NONE: &str = "none";

/// The ego row without its longitudinal offset (always 0), then every neighbour row that is
/// not all zero, rows separated by `|`: the grid with only what is 0 by construction left out.
pub fn observation(grid: &Grid) -> String {
    let mut rows: Vec<String> = Vec::with_capacity(grid.rows.len());
    if let Some(ego) = grid.rows.first() {
        rows.push(integers(&ego[1..]));
    }
    rows.extend(
        grid.rows
            .iter()
            .skip(1)
            .filter(|row| row.iter().any(|&v| v != 0))
            .map(|row| integers(row)),
    );
    rows.join("|")
}

/// Recalled examples in one canonical order, whatever order recall found them in, so that
/// equal recollections render to equal text (and so to equal cache keys): decisions in
/// [`TransportAction::ALL`] then telecom order, each written once with its rewards from the
/// highest down, decisions one after another; `!` marks a reward that ended in a collision.
pub fn examples(list: &[Neighbour<'_, UavDecision>]) -> String {
    if list.is_empty() {
        return NONE.into();
    }
    let mut sorted: Vec<&Neighbour<'_, UavDecision>> = list.iter().collect();
    sorted.sort_by(|a, b| {
        decision_rank(a.action)
            .cmp(&decision_rank(b.action))
            .then(b.reward.total_cmp(&a.reward))
    });
    let mut out = String::new();
    let mut previous: Option<&UavDecision> = None;
    for n in sorted {
        if previous != Some(n.action) {
            if previous.is_some() {
                // A space, not a comma: a code starts with a letter and a reward does
                // not, and SmolLM2's tokenizer then merges it into the code (" F").
                out.push(' ');
            }
            out.push_str(&n.action.code());
            previous = Some(n.action);
        }
        let _ = write!(out, " {}", tenths(n.reward));
        if n.collided {
            out.push('!');
        }
    }
    out
}

/// The shield's sentence in the compact form: `safe F,S,I`; `None` when it allows all.
pub fn shield_line(allowed: ActionMask) -> Option<String> {
    if allowed.is_all() {
        return None;
    }
    let letters: Vec<String> = allowed
        .transports()
        .map(|t| transport_letter(t).to_string())
        .collect();
    Some(format!("safe {}", letters.join(",")))
}

fn decision_rank(d: &UavDecision) -> (usize, usize) {
    let telecom = channel::TelecomAction::ALL
        .iter()
        .position(|t| *t == d.telecom)
        .unwrap_or(usize::MAX);
    (d.transport.index(), telecom)
}

fn integers(values: &[i32]) -> String {
    let text: Vec<String> = values.iter().map(i32::to_string).collect();
    text.join(" ")
}

/// A reward in tenths, as an integer: `9` for 0.9, `-3` for -0.29, `13` for 1.31. Each
/// value is then one token shorter than `.9` or `1.3` with a tokenizer that splits digits
/// and points, and the rounding is the same.
fn tenths(reward: f64) -> String {
    let tenths = (reward * 10.0).round();
    if tenths == 0.0 || !tenths.is_finite() {
        return "0".into();
    }
    format!("{tenths:.0}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransportAction;
    use crate::llm::TelecomAction;

    fn decision(transport: TransportAction, telecom: TelecomAction) -> UavDecision {
        UavDecision { transport, telecom }
    }

    fn neighbour(action: &UavDecision, reward: f64, collided: bool) -> Neighbour<'_, UavDecision> {
        Neighbour {
            state: &[],
            action,
            reward,
            collided,
            distance: 0.0,
        }
    }

    #[test]
    fn rewards_are_whole_tenths() {
        let cases = [
            (0.9, "9"),
            (-0.29, "-3"),
            (1.31, "13"),
            (0.04, "0"),
            (-0.04, "0"),
            (2.0, "20"),
            (-10.26, "-103"),
        ];
        for (reward, text) in cases {
            assert_eq!(tenths(reward), text, "{reward}");
        }
    }

    #[test]
    fn examples_render_the_same_whatever_order_recall_found_them_in() {
        let f1 = decision(TransportAction::Faster, TelecomAction::T1);
        let r1 = decision(TransportAction::LaneRight, TelecomAction::T1);
        let i2 = decision(TransportAction::Idle, TelecomAction::T2);
        let found = [
            neighbour(&r1, 0.41, false),
            neighbour(&f1, 0.9, false),
            neighbour(&r1, 1.3, false),
            neighbour(&i2, -1.35, true),
        ];
        let mut reversed = found;
        reversed.reverse();
        let text = examples(&found);
        assert_eq!(text, "I2 -14! R1 13 4 F1 9");
        assert_eq!(examples(&reversed), text);
        assert_eq!(examples(&[]), "none");
    }

    #[test]
    fn the_observation_leaves_out_only_what_is_zero_by_construction() {
        let grid = Grid {
            rows: vec![[0, 1, 4, 0], [4, 0, 1, 0], [0, 0, 0, 0], [-2, -1, 3, 1]],
            gbs_cnt: 2,
            haps_cnt: 1,
        };
        assert_eq!(observation(&grid), "1 4 0|4 0 1 0|-2 -1 3 1");
    }

    #[test]
    fn the_shield_line_names_the_allowed_letters() {
        assert_eq!(shield_line(ActionMask::ALL), None);
        let only = ActionMask::NONE
            .with(TransportAction::Slower)
            .with(TransportAction::Idle);
        assert_eq!(shield_line(only).as_deref(), Some("safe I,S"));
    }
}
