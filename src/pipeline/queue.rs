//! A bounded queue from the worker to one sink: when it is full the oldest
//! entry is dropped and counted, so a slow sink never stalls the worker or
//! the other sinks.
//!
//! Design: the entries are allocated once (capacity + 1: the one the sink
//! holds while writing) and recycled through a free list; `push` fills a
//! recycled entry in place, so nothing is allocated per frame.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

struct State<T> {
    queued: VecDeque<T>,
    free: Vec<T>,
    closed: bool,
    dropped: u64,
}

pub struct DropQueue<T> {
    state: Mutex<State<T>>,
    cv: Condvar,
    capacity: usize,
}

impl<T> DropQueue<T> {
    /// A queue of `capacity` (>= 1) entries made by `make`.
    pub fn new(capacity: usize, mut make: impl FnMut() -> T) -> DropQueue<T> {
        let capacity = capacity.max(1);
        DropQueue {
            state: Mutex::new(State {
                queued: VecDeque::with_capacity(capacity),
                free: (0..=capacity).map(|_| make()).collect(),
                closed: false,
                dropped: 0,
            }),
            cv: Condvar::new(),
            capacity,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Appends an entry filled by `fill`; if the queue is full the oldest
    /// entry is dropped (returns true). A closed queue takes nothing.
    pub fn push(&self, fill: impl FnOnce(&mut T)) -> bool {
        self.push_carrying(fill, |_, _| {})
    }

    /// `push`, where a dropped entry first hands what must not be lost (the
    /// entered/left events of a frame) to the entries still queued:
    /// `carry(dropped, queued oldest first)`. What it leaves in the dropped
    /// entry is still there when `fill` refills it.
    pub fn push_carrying(
        &self,
        fill: impl FnOnce(&mut T),
        carry: impl FnOnce(&mut T, std::collections::vec_deque::IterMut<'_, T>),
    ) -> bool {
        let mut s = self.lock();
        if s.closed {
            return false;
        }
        let mut dropped = false;
        let mut entry = if s.queued.len() >= self.capacity || s.free.is_empty() {
            dropped = true;
            s.dropped += 1;
            let mut old = s
                .queued
                .pop_front()
                .expect("a full queue has an oldest entry");
            carry(&mut old, s.queued.iter_mut());
            old
        } else {
            s.free
                .pop()
                .expect("a queue that is not full has a free entry")
        };
        fill(&mut entry);
        s.queued.push_back(entry);
        drop(s);
        self.cv.notify_one();
        dropped
    }

    /// Appends an entry filled by `fill` only if there is room (returns
    /// false, dropping nothing, when full or closed): for what can wait for
    /// the next period, like a stats snapshot.
    pub fn try_push(&self, fill: impl FnOnce(&mut T)) -> bool {
        let mut s = self.lock();
        if s.closed || s.queued.len() >= self.capacity {
            return false;
        }
        let Some(mut entry) = s.free.pop() else {
            return false;
        };
        fill(&mut entry);
        s.queued.push_back(entry);
        drop(s);
        self.cv.notify_one();
        true
    }

    /// The oldest entry, waiting at most `timeout`; None if there is none
    /// yet or the queue is closed and drained. Give it back with `recycle`.
    pub fn pop(&self, timeout: Duration) -> Option<T> {
        let mut s = self.lock();
        if s.queued.is_empty() && !s.closed {
            s = self
                .cv
                .wait_timeout(s, timeout)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        s.queued.pop_front()
    }

    pub fn recycle(&self, entry: T) {
        self.lock().free.push(entry);
    }

    /// Takes no more entries; those queued can still be popped (drain).
    pub fn close(&self) {
        self.lock().closed = true;
        self.cv.notify_all();
    }

    /// Closed and nothing left to pop.
    pub fn is_drained(&self) -> bool {
        let s = self.lock();
        s.closed && s.queued.is_empty()
    }

    pub fn dropped(&self) -> u64 {
        self.lock().dropped
    }

    pub fn len(&self) -> usize {
        self.lock().queued.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_queue_drops_the_oldest_and_counts() {
        let q = DropQueue::new(3, || 0u32);
        for i in 1..=5 {
            q.push(|e| *e = i);
        }
        assert_eq!((q.len(), q.dropped()), (3, 2));
        let got: Vec<u32> = (0..3)
            .map(|_| {
                let e = q.pop(Duration::ZERO).unwrap();
                q.recycle(e);
                e
            })
            .collect();
        assert_eq!(got, [3, 4, 5], "the newest three survive, in order");
        assert_eq!(q.pop(Duration::ZERO), None);
    }

    #[test]
    fn an_entry_held_by_the_sink_is_not_reused() {
        let q = DropQueue::new(1, || 0u32);
        q.push(|e| *e = 1);
        let held = q.pop(Duration::ZERO).unwrap();
        // The sink holds entry 1; two pushes fill the free entry, then drop it.
        assert!(!q.push(|e| *e = 2));
        assert!(q.push(|e| *e = 3));
        assert_eq!(held, 1);
        q.recycle(held);
        q.close();
        assert!(!q.push(|e| *e = 4), "closed");
        assert_eq!(q.pop(Duration::ZERO), Some(3));
        assert!(q.is_drained());
    }

    #[test]
    fn a_dropped_entry_carries_to_the_next_and_try_push_never_drops() {
        // Entries: (frame, events of that frame).
        let q = DropQueue::new(2, || (0u32, Vec::<u32>::new()));
        let push = |frame: u32, events: &[u32]| {
            q.push_carrying(
                |e| {
                    e.0 = frame;
                    e.1.extend_from_slice(events);
                },
                |old, mut rest| {
                    if let Some(next) = rest.next() {
                        let moved: Vec<u32> = old.1.drain(..).collect();
                        next.1.splice(0..0, moved);
                    }
                },
            )
        };
        push(1, &[10]);
        push(2, &[20]);
        assert!(!q.try_push(|e| e.0 = 99), "full: try_push drops nothing");
        assert!(push(3, &[30]), "frame 1 dropped");
        let a = q.pop(Duration::ZERO).unwrap();
        let b = q.pop(Duration::ZERO).unwrap();
        assert_eq!((a.clone(), b.clone()), ((2, vec![10, 20]), (3, vec![30])));
        for mut e in [a, b] {
            e.1.clear();
            q.recycle(e);
        }
        assert!(q.try_push(|e| e.0 = 99));
    }
}
