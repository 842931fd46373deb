//! Mission storage without heap: [`MissionPlan`], up to [`MISSION_CAPACITY`] validated items,
//! and the whole-plan checks (jump targets).

use super::items::{ItemError, MissionItem};
use super::MISSION_CAPACITY;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Entry {
    item: MissionItem,
    autocontinue: bool,
}

const EMPTY: Entry = Entry {
    item: MissionItem::ReturnToLaunch,
    autocontinue: true,
};

/// A mission: up to [`MISSION_CAPACITY`] validated items, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct MissionPlan {
    items: [Entry; MISSION_CAPACITY],
    len: usize,
}

impl Default for MissionPlan {
    fn default() -> Self {
        Self::new()
    }
}

impl MissionPlan {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            items: [EMPTY; MISSION_CAPACITY],
            len: 0,
        }
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No items.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Remove every item.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// As [`Self::new`], in place: every slot back to its empty value too (a `clear` leaves the
    /// old items behind the length, where nothing reads them, but `==` compares them).
    pub fn reset(&mut self) {
        self.items.fill(EMPTY);
        self.len = 0;
    }

    /// Append an item; [`ItemError::NoSpace`] when full.
    pub fn push(&mut self, item: MissionItem, autocontinue: bool) -> Result<(), ItemError> {
        let Some(slot) = self.items.get_mut(self.len) else {
            return Err(ItemError::NoSpace);
        };
        *slot = Entry { item, autocontinue };
        self.len += 1;
        Ok(())
    }

    /// Item `seq`.
    pub fn get(&self, seq: usize) -> Option<&MissionItem> {
        self.items.get(..self.len)?.get(seq).map(|e| &e.item)
    }

    /// Autocontinue flag of item `seq`.
    pub fn autocontinue(&self, seq: usize) -> bool {
        seq < self.len && self.items.get(seq).is_some_and(|e| e.autocontinue)
    }

    /// Whole-mission checks: every DO_JUMP targets an existing item other than itself
    /// (MAV_MISSION_INVALID_PARAM1 otherwise). Returns the first bad item's index.
    pub fn validate(&self) -> Result<(), (u16, ItemError)> {
        for (k, e) in self.items.iter().take(self.len).enumerate() {
            if let MissionItem::Jump { target, .. } = e.item {
                let t = usize::from(target);
                if t >= self.len || t == k {
                    return Err((k as u16, ItemError::InvalidParam(1)));
                }
            }
        }
        Ok(())
    }
}
