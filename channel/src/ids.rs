//! Typed identifiers shared by the radio engine and the policies.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A UAV's stable index within an episode, chosen by the caller of the radio engine.
///
/// Serialised and displayed as the bare number, so traces, memories and prompts read the
/// same as when keys were plain integers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct UavKey(pub u32);

impl fmt::Display for UavKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_writes_as_the_bare_number() {
        assert_eq!(UavKey(7).to_string(), "7");
        assert_eq!(
            serde_json::to_string(&vec![UavKey(3), UavKey(4)]).unwrap(),
            "[3,4]"
        );
        assert_eq!(serde_json::from_str::<UavKey>("12").unwrap(), UavKey(12));
    }
}
