//! One-to-one assignment of tracks (rows) to detections (columns) with gating.
//!
//! Owns the per-frame association solver: a hand-written Hungarian /
//! Jonker-Volgenant shortest-augmenting-path algorithm (O(n^3)) running on
//! buffers preallocated in [`Assigner::new`], so that [`Assigner::solve`]
//! performs no heap allocation.
//!
//! The problem solved is the gated assignment: every row and every column may
//! stay unassigned at cost `gate / 2`, and pairs costing more than `gate`
//! (or with a non-finite cost) are forbidden. Internally this is the square
//! `(rows + cols)` matrix
//!
//! ```text
//!            cols         rows
//!   rows [ cost / inf | gate/2 ... ]
//!   cols [ gate/2 ... |     0      ]
//! ```
//!
//! where forbidden pairs cost +inf, which the shortest-path search never
//! crosses (same as any large finite value: the dummy blocks always admit a
//! finite perfect matching).

/// What a row or a column left unassigned costs, in gates: half, so that a
/// row and a column left apart cost what the dearest allowed pair costs.
const UNASSIGNED_GATES: f64 = 0.5;

/// Preallocated solver for gated one-to-one assignment.
#[derive(Debug, Clone)]
pub struct Assigner {
    capacity: usize,
    /// Row potentials, index 1..=n (index 0 is the virtual root).
    u: Vec<f64>,
    /// Column potentials, index 0..=n.
    v: Vec<f64>,
    /// `p[j]` = 1-based row matched to 1-based column `j` (0 = none).
    p: Vec<usize>,
    /// Predecessor column on the shortest path tree.
    way: Vec<usize>,
    /// Tentative reduced distances to columns.
    minv: Vec<f64>,
    used: Vec<bool>,
    row_out: Vec<Option<usize>>,
    col_out: Vec<Option<usize>>,
    last_rows: usize,
    last_cols: usize,
}

impl Assigner {
    /// A solver for up to `capacity` rows and up to `capacity` columns.
    pub fn new(capacity: usize) -> Assigner {
        let m = 2 * capacity + 1;
        Assigner {
            capacity,
            u: vec![0.0; m],
            v: vec![0.0; m],
            p: vec![0; m],
            way: vec![0; m],
            minv: vec![0.0; m],
            used: vec![false; m],
            row_out: vec![None; capacity],
            col_out: vec![None; capacity],
            last_rows: 0,
            last_cols: 0,
        }
    }

    /// Maximum number of rows, and of columns, accepted by [`Assigner::solve`].
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Solves the gated assignment for the row-major `rows x cols` matrix
    /// `cost` and returns, per row, the assigned column or `None`.
    ///
    /// Minimises `sum(assigned costs) + gate / 2 * (unassigned rows +
    /// unassigned cols)`: a row and a column left apart cost one gate, what
    /// the dearest allowed pair costs, so two dear pairs crosswise (a track
    /// lagging behind a person who passes behind another, taking that one's
    /// detection) do not beat one cheap pair with a row and a column left
    /// apart. A pair is allowed iff its cost is finite and `<= gate`; every
    /// returned pair is allowed. `gate` NaN or `-inf` assigns nothing; `gate
    /// = +inf` allows every finite pair and yields a maximum-cardinality
    /// matching of minimum cost (the padding then uses a finite stand-in
    /// larger than the sum of all |costs|, which must itself be finite).
    ///
    /// Allocation-free; ties are broken arbitrarily but deterministically.
    ///
    /// # Panics
    ///
    /// Only if `rows > capacity`, `cols > capacity` or
    /// `cost.len() != rows * cols`.
    pub fn solve(&mut self, cost: &[f64], rows: usize, cols: usize, gate: f64) -> &[Option<usize>] {
        assert!(
            rows <= self.capacity && cols <= self.capacity,
            "Assigner::solve: {rows}x{cols} exceeds capacity {}",
            self.capacity
        );
        assert_eq!(
            cost.len(),
            rows * cols,
            "Assigner::solve: cost.len() != rows * cols"
        );
        self.last_rows = rows;
        self.last_cols = cols;
        self.row_out[..rows].fill(None);
        self.col_out[..cols].fill(None);
        // NaN or -inf gate: no finite cost is <= gate, nothing can be assigned.
        if rows == 0 || cols == 0 || gate.is_nan() || gate == f64::NEG_INFINITY {
            return &self.row_out[..rows];
        }
        let pad = if gate.is_finite() {
            UNASSIGNED_GATES * gate
        } else {
            // +inf: any pad > sum|c| makes one more match always worth it.
            let abs_sum = cost.iter().filter(|c| c.is_finite()).map(|c| c.abs());
            2.0 * abs_sum.sum::<f64>() + 1.0
        };
        if self.run(cost, rows, cols, gate, pad) {
            for j in 1..=cols {
                let i = self.p[j];
                if (1..=rows).contains(&i) {
                    self.row_out[i - 1] = Some(j - 1);
                    self.col_out[j - 1] = Some(i - 1);
                }
            }
        }
        &self.row_out[..rows]
    }

    /// Per column, the assigned row, from the last [`Assigner::solve`].
    pub fn col_assignment(&self) -> &[Option<usize>] {
        &self.col_out[..self.last_cols]
    }

    /// Per row, the assigned column, from the last [`Assigner::solve`].
    pub fn row_assignment(&self) -> &[Option<usize>] {
        &self.row_out[..self.last_rows]
    }

    /// Shortest augmenting path Hungarian on the padded square matrix.
    /// Returns false (leaving nothing assigned) only if no finite augmenting
    /// path is found, which cannot happen for a finite `pad`; it guards
    /// termination against pathological input (e.g. overflowing costs).
    fn run(&mut self, cost: &[f64], rows: usize, cols: usize, gate: f64, pad: f64) -> bool {
        let n = rows + cols;
        let entry = |i: usize, j: usize| -> f64 {
            match (i < rows, j < cols) {
                (true, true) => match cost[i * cols + j] {
                    c if c.is_finite() && c <= gate => c,
                    _ => f64::INFINITY,
                },
                (true, false) | (false, true) => pad,
                (false, false) => 0.0,
            }
        };
        self.u[..=n].fill(0.0);
        self.v[..=n].fill(0.0);
        self.p[..=n].fill(0);
        self.way[..=n].fill(0);
        for i in 1..=n {
            self.p[0] = i;
            let mut j0 = 0usize;
            self.minv[..=n].fill(f64::INFINITY);
            self.used[..=n].fill(false);
            loop {
                self.used[j0] = true;
                let i0 = self.p[j0];
                let mut delta = f64::INFINITY;
                let mut j1 = 0usize;
                for j in 1..=n {
                    if self.used[j] {
                        continue;
                    }
                    let cur = entry(i0 - 1, j - 1) - self.u[i0] - self.v[j];
                    if cur < self.minv[j] {
                        self.minv[j] = cur;
                        self.way[j] = j0;
                    }
                    if self.minv[j] < delta {
                        delta = self.minv[j];
                        j1 = j;
                    }
                }
                if j1 == 0 || !delta.is_finite() {
                    return false;
                }
                for j in 0..=n {
                    if self.used[j] {
                        self.u[self.p[j]] += delta;
                        self.v[j] -= delta;
                    } else {
                        self.minv[j] -= delta;
                    }
                }
                j0 = j1;
                if self.p[j0] == 0 {
                    break;
                }
            }
            // Augment along the alternating path back to the root.
            while j0 != 0 {
                let j1 = self.way[j0];
                self.p[j0] = self.p[j1];
                j0 = j1;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pathfinding::kuhn_munkres::kuhn_munkres_min;
    use pathfinding::matrix::Matrix;

    const SCALE: f64 = 1e6;
    const BIG: i64 = 1_000_000_000_000;

    fn allowed(c: f64, gate: f64) -> bool {
        c.is_finite() && c <= gate
    }

    /// A side left unassigned at `gate`, scaled to i64.
    fn unassigned(gate: f64) -> i64 {
        (UNASSIGNED_GATES * gate * SCALE).round() as i64
    }

    /// Checks one-to-one, gating, and row/column views agreeing; returns the
    /// total cost scaled to i64 (assigned costs + gate / 2 per unassigned side).
    fn check(a: &Assigner, cost: &[f64], rows: usize, cols: usize, gate: f64) -> i64 {
        let ra = a.row_assignment();
        let ca = a.col_assignment();
        assert_eq!((ra.len(), ca.len()), (rows, cols));
        let g = unassigned(gate);
        let mut total = 0i64;
        let mut matched = 0i64;
        for (i, r) in ra.iter().enumerate() {
            if let Some(j) = *r {
                assert_eq!(ca[j], Some(i), "row/col views disagree");
                assert!(allowed(cost[i * cols + j], gate), "gated pair assigned");
                total += (cost[i * cols + j] * SCALE).round() as i64;
                matched += 1;
            }
        }
        assert_eq!(ca.iter().filter(|c| c.is_some()).count() as i64, matched);
        total + g * (rows as i64 + cols as i64 - 2 * matched)
    }

    fn oracle(cost: &[f64], rows: usize, cols: usize, gate: f64) -> i64 {
        let n = rows + cols;
        let g = unassigned(gate);
        let mut m = Matrix::new(n, n, 0i64);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = match (i < rows, j < cols) {
                    (true, true) => match cost[i * cols + j] {
                        c if allowed(c, gate) => (c * SCALE).round() as i64,
                        _ => BIG,
                    },
                    (false, false) => 0,
                    _ => g,
                };
            }
        }
        let (total, _) = kuhn_munkres_min(&m);
        assert!(total < BIG, "oracle used a forbidden pair");
        total
    }

    #[test]
    fn one_to_one_beats_greedy() {
        // Per-row argmin picks column 0 for both rows; optimum is the cross.
        let cost = [1.0, 2.0, 1.1, 10.0];
        let mut a = Assigner::new(4);
        assert_eq!(a.solve(&cost, 2, 2, 20.0), &[Some(1), Some(0)]);
        assert_eq!(a.col_assignment(), &[Some(1), Some(0)]);
        // Greedy (row 0 takes its argmin, col 0) would cost 1.0 + 10.0.
        assert_eq!(check(&a, &cost, 2, 2, 20.0), 3_100_000);
        // Gate 5: the 10.0 pair is forbidden, the cross is still best.
        assert_eq!(a.solve(&cost, 2, 2, 5.0), &[Some(1), Some(0)]);
        // Gate 1.5: only (0,0) and (1,0) allowed; a single match.
        assert_eq!(a.solve(&cost, 2, 2, 1.5), &[Some(0), None]);
        assert_eq!(a.col_assignment(), &[Some(0), None]);
    }

    #[test]
    fn two_dear_pairs_crosswise_do_not_beat_one_cheap_pair() {
        // Street-held seed 105, frame 96 (exact keypoints): the standing
        // player's track (row 0) and the runner's (row 1), lagging as the
        // runner passes behind; the player's detection (col 0), the
        // runner's half-hidden one (col 1, just over the gate from row 1).
        let cost = [0.094, 0.857, 0.591, 1.032];
        let mut a = Assigner::new(2);
        // At a gate per unassigned side the cross (1.448) beat 0.094 + 2.
        assert_eq!(a.solve(&cost, 2, 2, 1.0), &[Some(0), None]);
        assert_eq!(check(&a, &cost, 2, 2, 1.0), 1_094_000);
        // With the runner's pair under the gate both are matched; a cross
        // that costs less than the direct pairs is still taken.
        let seen = [0.094, 0.857, 0.591, 0.4];
        assert_eq!(a.solve(&seen, 2, 2, 1.0), &[Some(0), Some(1)]);
        let cross = [0.5, 0.2, 0.3, 0.9];
        assert_eq!(a.solve(&cross, 2, 2, 1.0), &[Some(1), Some(0)]);
    }

    #[test]
    fn all_forbidden() {
        let cost = [5.0, f64::NAN, f64::INFINITY, 7.0, f64::NEG_INFINITY, 3.0];
        let mut a = Assigner::new(3);
        assert_eq!(a.solve(&cost, 2, 3, 1.0), &[None, None]);
        assert_eq!(a.col_assignment(), &[None, None, None]);
        assert_eq!(a.solve(&cost, 2, 3, f64::NAN), &[None, None]);
        assert_eq!(a.solve(&cost, 2, 3, f64::NEG_INFINITY), &[None, None]);
    }

    #[test]
    fn rectangular() {
        let wide = [
            0.9, 0.2, 0.8, 0.7, 0.6, //
            0.3, 0.1, 0.9, 0.9, 0.9,
        ];
        let mut a = Assigner::new(5);
        assert_eq!(a.solve(&wide, 2, 5, 1.0), &[Some(1), Some(0)]);
        assert_eq!(a.col_assignment(), &[Some(1), Some(0), None, None, None]);
        // Transposed: 5 rows x 2 cols.
        let mut tall = [0.0; 10];
        for i in 0..2 {
            for j in 0..5 {
                tall[j * 2 + i] = wide[i * 5 + j];
            }
        }
        assert_eq!(
            a.solve(&tall, 5, 2, 1.0),
            &[Some(1), Some(0), None, None, None]
        );
        assert_eq!(a.col_assignment(), &[Some(1), Some(0)]);
    }

    #[test]
    fn empty_sides() {
        let mut a = Assigner::new(3);
        assert!(a.solve(&[], 0, 3, 1.0).is_empty());
        assert_eq!(a.col_assignment(), &[None, None, None]);
        assert_eq!(a.solve(&[], 3, 0, 1.0), &[None, None, None]);
        assert!(a.col_assignment().is_empty());
        assert!(a.solve(&[], 0, 0, 1.0).is_empty());
        assert!(Assigner::new(0).solve(&[], 0, 0, 1.0).is_empty());
    }

    #[test]
    fn infinite_gate_maximises_cardinality() {
        // With gate +inf a 100.0 pair is still better than leaving it out.
        let cost = [1.0, 100.0, 2.0, f64::NAN];
        let mut a = Assigner::new(2);
        assert_eq!(a.solve(&cost, 2, 2, f64::INFINITY), &[Some(1), Some(0)]);
    }

    #[test]
    #[should_panic(expected = "capacity")]
    fn over_capacity_panics() {
        Assigner::new(2).solve(&[0.0; 3], 3, 1, 1.0);
    }

    #[test]
    #[should_panic(expected = "cost.len()")]
    fn wrong_len_panics() {
        Assigner::new(4).solve(&[0.0; 3], 2, 2, 1.0);
    }

    #[test]
    fn random_against_kuhn_munkres() {
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut a = Assigner::new(8);
        let mut cost = [0.0f64; 64];
        for _ in 0..600 {
            let rows = (next() % 9) as usize;
            let cols = (next() % 9) as usize;
            // Millesimal values keep the i64 scaling exact.
            let gate = (200 + next() % 1000) as f64 / 1000.0;
            for c in cost[..rows * cols].iter_mut() {
                *c = match next() % 20 {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    2 => -((next() % 500) as f64) / 1000.0,
                    _ => (next() % 1500) as f64 / 1000.0,
                };
            }
            let cm = &cost[..rows * cols];
            a.solve(cm, rows, cols, gate);
            let got = check(&a, cm, rows, cols, gate);
            if rows + cols > 0 {
                assert_eq!(
                    got,
                    oracle(cm, rows, cols, gate),
                    "{rows}x{cols} gate {gate}: {cm:?}"
                );
            }
        }
    }
}
