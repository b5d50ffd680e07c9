//! Generational arenas (as rapier's): slots are reused after a removal, and an id carries
//! the generation of its slot, so an id of a removed item never reaches the item that
//! took its place. Iteration walks the slots, whose number is bounded by the largest number
//! of items ever alive at once (issue 9 §3: removed items used to stay as dead slots that
//! every step walked).
//!
//! An id is `(slot, generation)`; [`Index::to_raw`] packs it as `slot | generation << 32`, the
//! integer the Python binding hands out. A first-generation id equals its slot number.

/// A slot number and the generation it was issued in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Index {
    slot: u32,
    generation: u32,
}

impl Index {
    /// The slot.
    pub fn slot(self) -> usize {
        self.slot as usize
    }
    /// The generation.
    pub fn generation(self) -> u32 {
        self.generation
    }
    /// `slot | generation << 32`.
    pub fn to_raw(self) -> u64 {
        u64::from(self.slot) | (u64::from(self.generation) << 32)
    }
    /// The inverse of [`Index::to_raw`].
    pub fn from_raw(raw: u64) -> Self {
        Index { slot: (raw & 0xffff_ffff) as u32, generation: (raw >> 32) as u32 }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Slot<T> {
    generation: u32,
    value: Option<T>,
}

/// A store of `T` addressed by [`Index`], with slot reuse.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena<T> {
    slots: Vec<Slot<T>>,
    vacant: Vec<u32>,
    live: usize,
}

impl<T> Default for Arena<T> {
    fn default() -> Self {
        Arena { slots: Vec::new(), vacant: Vec::new(), live: 0 }
    }
}

impl<T> Arena<T> {
    /// Store `value`, in a vacant slot if there is one.
    pub fn insert(&mut self, value: T) -> Index {
        self.live += 1;
        if let Some(slot) = self.vacant.pop() {
            let s = &mut self.slots[slot as usize];
            s.value = Some(value);
            return Index { slot, generation: s.generation };
        }
        let slot = u32::try_from(self.slots.len()).expect("fewer than 2³² items alive at once");
        self.slots.push(Slot { generation: 0, value: Some(value) });
        Index { slot, generation: 0 }
    }
    /// Take the item out; its slot gets a new generation and becomes vacant.
    pub fn remove(&mut self, id: Index) -> Option<T> {
        let s = self.slots.get_mut(id.slot())?;
        if s.generation != id.generation || s.value.is_none() {
            return None;
        }
        let v = s.value.take();
        s.generation = s.generation.wrapping_add(1);
        self.vacant.push(id.slot);
        self.live -= 1;
        v
    }
    /// The item `id`, if it is alive.
    pub fn get(&self, id: Index) -> Option<&T> {
        let s = self.slots.get(id.slot())?;
        if s.generation == id.generation {
            s.value.as_ref()
        } else {
            None
        }
    }
    /// The item `id`, mutable, if it is alive.
    pub fn get_mut(&mut self, id: Index) -> Option<&mut T> {
        let s = self.slots.get_mut(id.slot())?;
        if s.generation == id.generation {
            s.value.as_mut()
        } else {
            None
        }
    }
    /// Whether `id` is alive.
    pub fn contains(&self, id: Index) -> bool {
        self.get(id).is_some()
    }
    /// Number of live items.
    pub fn len(&self) -> usize {
        self.live
    }
    /// Whether no item is alive.
    pub fn is_empty(&self) -> bool {
        self.live == 0
    }
    /// Number of slots (live or vacant): the length of a slot-indexed side table.
    pub fn slot_count(&self) -> usize {
        self.slots.len()
    }
    /// Live items with their ids, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = (Index, &T)> + '_ {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.value.as_ref().map(|v| (Index { slot: k as u32, generation: s.generation }, v)))
    }
    /// Live items, mutable, with their ids.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (Index, &mut T)> + '_ {
        self.slots.iter_mut().enumerate().filter_map(|(k, s)| {
            let generation = s.generation;
            s.value.as_mut().map(|v| (Index { slot: k as u32, generation }, v))
        })
    }
    /// Live items.
    pub fn values(&self) -> impl Iterator<Item = &T> + '_ {
        self.slots.iter().filter_map(|s| s.value.as_ref())
    }
    /// Copy the value of every item alive in both arenas under the same id from `other`.
    /// False (and nothing copied) when the slots do not correspond (`other` is not a copy
    /// of this arena, taken before items were removed or added).
    pub fn copy_values_from(&mut self, other: &Arena<T>) -> bool
    where
        T: Copy,
    {
        let same = self.slots.len() == other.slots.len()
            && self
                .slots
                .iter()
                .zip(&other.slots)
                .all(|(a, b)| a.value.is_none() || b.value.is_none() || a.generation == b.generation);
        if same {
            for (a, b) in self.slots.iter_mut().zip(&other.slots) {
                if let (Some(x), Some(y)) = (a.value.as_mut(), b.value) {
                    *x = y;
                }
            }
        }
        same
    }
}

/// A typed id over [`Index`]: `$name(Index)` with raw conversions and `#raw` display.
macro_rules! typed_id {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub(crate) $crate::arena::Index);

        impl $name {
            /// The integer handed to bindings (`slot | generation << 32`).
            pub fn to_raw(self) -> u64 {
                self.0.to_raw()
            }
            /// The id an integer from [`Self::to_raw`] stands for.
            pub fn from_raw(raw: u64) -> Self {
                $name($crate::arena::Index::from_raw(raw))
            }
            /// The slot of the id (an index into slot-sized side tables).
            pub fn slot(self) -> usize {
                self.0.slot()
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "#{}", self.to_raw())
            }
        }
    };
}
pub(crate) use typed_id;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_generation_ids_are_slot_numbers() {
        let mut a = Arena::default();
        let ids: Vec<_> = (0..4).map(|k| a.insert(k)).collect();
        for (k, id) in ids.iter().enumerate() {
            assert_eq!(id.to_raw(), k as u64);
            assert_eq!(Index::from_raw(id.to_raw()), *id);
        }
        assert_eq!(a.len(), 4);
    }

    #[test]
    fn a_removed_slot_is_reused_with_a_new_generation() {
        let mut a = Arena::default();
        let x = a.insert("x");
        let y = a.insert("y");
        assert_eq!(a.remove(x), Some("x"));
        assert_eq!(a.remove(x), None, "a second remove of the same id");
        let z = a.insert("z");
        assert_eq!(z.slot(), x.slot(), "the vacant slot is taken");
        assert_eq!(z.generation(), x.generation() + 1);
        assert_eq!(a.get(x), None, "the stale id does not reach the new item");
        assert_eq!(a.get(z), Some(&"z"));
        assert_eq!(a.get(y), Some(&"y"));
        assert_eq!((a.len(), a.slot_count()), (2, 2));
        assert_eq!(a.iter().map(|(_, v)| *v).collect::<Vec<_>>(), ["z", "y"]);
    }

    #[test]
    fn many_add_remove_cycles_keep_the_slot_count_bounded() {
        let mut a = Arena::default();
        let keep: Vec<_> = (0..7).map(|k| a.insert(k)).collect();
        for k in 0..100_000 {
            let id = a.insert(k);
            assert!(a.remove(id).is_some());
        }
        assert_eq!(a.len(), keep.len());
        assert_eq!(a.slot_count(), keep.len() + 1, "one slot serves every cycle");
    }

    #[test]
    fn copying_values_needs_matching_generations() {
        let mut a = Arena::default();
        let x = a.insert(1.0);
        let snap = a.clone();
        *a.get_mut(x).unwrap() = 2.0;
        assert!(a.copy_values_from(&snap));
        assert_eq!(a.get(x), Some(&1.0));
        a.remove(x);
        let y = a.insert(3.0);
        assert!(!a.copy_values_from(&snap), "slot reused since the copy");
        assert_eq!(a.get(y), Some(&3.0));
    }
}
