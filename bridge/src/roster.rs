//! The vehicles in the network, from one id list per decision: which entered and which left
//! since the last one.

use std::collections::HashSet;

use crate::StepEvents;

/// The vehicles in the network at the last refresh.
#[derive(Debug, Default)]
pub(crate) struct Roster {
    known: HashSet<String>,
    current: Vec<String>,
}

impl Roster {
    /// Forgets every vehicle; called whenever SUMO (re)starts.
    pub(crate) fn clear(&mut self) {
        self.known.clear();
        self.current.clear();
    }

    /// Takes `ids`, the vehicles in the network now, and appends to `events` those that
    /// left (arrived) and those that entered (departed) since the last refresh, in the
    /// order of `ids` for the latter.
    pub(crate) fn refresh(
        &mut self,
        ids: impl IntoIterator<Item = String>,
        events: &mut StepEvents,
    ) {
        self.current.clear();
        self.current.extend(ids);
        let now: HashSet<&String> = self.current.iter().collect();
        events
            .arrived
            .extend(self.known.iter().filter(|id| !now.contains(id)).cloned());
        events.departed.extend(
            self.current
                .iter()
                .filter(|id| !self.known.contains(*id))
                .cloned(),
        );
        self.known.clear();
        self.known.extend(self.current.iter().cloned());
    }
}
