//! Placing the polls of one cycle (§4.4.3, digest rates-gnss.md §1.7): L = Σ l_i equal slots,
//! sensor i polled l_i times. Its required spacing is q_i = L/l_i slots; if its largest circular
//! gap is g_i, the slot rate must rise by g_i/q_i for it to keep its rate, so a placement costs
//! K_D2 = max_i g_i·l_i/L. The text calls the exact search impractical (L4210) and places greedily;
//! an exact search is cheap at these sizes, so it is done here: the possible values of K_D2 are
//! tried in increasing order, each as a constraint (sensor i's gaps ≤ ⌊K_D2·L/l_i⌋) checked by a
//! depth-first search that fills the slots in order, earliest deadline first.

/// A cycle's program: the sensor (index) polled in each slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    pub slots: Vec<usize>,
    /// max_i (largest gap of i)·l_i/L.
    pub k_d2: f64,
    /// Whether the search proved this optimal (false only when it hit its node limit).
    pub exact: bool,
}

/// Search nodes allowed per tested value of K_D2 before it is given up as unproven.
pub const NODE_LIMIT: u64 = 2_000_000;

/// The largest circular gap (in slots) between consecutive polls of each sensor.
pub fn largest_gaps(slots: &[usize], sensors: usize) -> Vec<usize> {
    let n = slots.len();
    (0..sensors)
        .map(|s| {
            let at: Vec<usize> = (0..n).filter(|&t| slots[t] == s).collect();
            match at.len() {
                0 => 0,
                1 => n,
                k => (0..k)
                    .map(|i| (at[(i + 1) % k] + n - at[i] - 1) % n + 1)
                    .max()
                    .unwrap_or(n),
            }
        })
        .collect()
}

/// K_D2 of a program.
pub fn cost(slots: &[usize], polls: &[u32]) -> f64 {
    let n = slots.len() as f64;
    largest_gaps(slots, polls.len())
        .iter()
        .zip(polls)
        .map(|(g, l)| *g as f64 * f64::from(*l) / n)
        .fold(0.0, f64::max)
}

/// The placement of least K_D2 (every l_i ≥ 1).
pub fn place(polls: &[u32], node_limit: u64) -> Placement {
    let total: u32 = polls.iter().sum();
    let l = total as usize;
    let mut candidates: Vec<f64> = Vec::new();
    for &p in polls {
        let lower = l.div_ceil(p as usize);
        for gap in lower..=l {
            candidates.push(gap as f64 * f64::from(p) / total as f64);
        }
    }
    candidates.sort_by(f64::total_cmp);
    candidates.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    let mut exact = true;
    for k in candidates {
        let limits: Vec<usize> = polls
            .iter()
            .map(|&p| ((k * total as f64 / f64::from(p)) + 1e-9).floor() as usize)
            .collect();
        match Search::new(polls, &limits, node_limit).run() {
            Outcome::Found(slots) => {
                return Placement {
                    k_d2: cost(&slots, polls),
                    slots,
                    exact,
                }
            }
            Outcome::Infeasible => {}
            Outcome::GaveUp => exact = false,
        }
    }
    let slots = greedy(polls);
    Placement {
        k_d2: cost(&slots, polls),
        slots,
        exact: false,
    }
}

/// Ideal positions k·q_i, fastest sensor first, each taken to the nearest free slot: the
/// fallback when the exact search gives up.
pub fn greedy(polls: &[u32]) -> Vec<usize> {
    let l: usize = polls.iter().map(|p| *p as usize).sum();
    let mut slots: Vec<Option<usize>> = vec![None; l];
    let mut order: Vec<usize> = (0..polls.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(polls[i]));
    for i in order {
        for k in 0..polls[i] as usize {
            let ideal = (k * l) / polls[i] as usize;
            let free = (0..l)
                .map(|d| [(ideal + d) % l, (ideal + l - d % l) % l])
                .flat_map(|pair| pair.into_iter())
                .find(|&t| slots[t].is_none());
            if let Some(t) = free {
                slots[t] = Some(i);
            }
        }
    }
    slots.into_iter().map(|s| s.unwrap_or(0)).collect()
}

enum Outcome {
    Found(Vec<usize>),
    Infeasible,
    GaveUp,
}

struct Search<'a> {
    polls: &'a [u32],
    limits: &'a [usize],
    length: usize,
    remaining: Vec<u32>,
    first: Vec<Option<usize>>,
    last: Vec<Option<usize>>,
    /// Sensors with the same poll count are interchangeable: they take their first poll in
    /// index order (`twin_before[i]` is the previous such sensor).
    twin_before: Vec<Option<usize>>,
    slots: Vec<usize>,
    nodes: u64,
    node_limit: u64,
}

impl<'a> Search<'a> {
    fn new(polls: &'a [u32], limits: &'a [usize], node_limit: u64) -> Self {
        let n = polls.len();
        let twin_before = (0..n)
            .map(|i| (0..i).rev().find(|&j| polls[j] == polls[i]))
            .collect();
        Self {
            polls,
            limits,
            length: polls.iter().map(|p| *p as usize).sum(),
            remaining: polls.to_vec(),
            first: vec![None; n],
            last: vec![None; n],
            twin_before,
            slots: Vec::new(),
            nodes: 0,
            node_limit,
        }
    }

    fn run(mut self) -> Outcome {
        // Rotation symmetry: a slowest sensor (least polls) takes slot 0.
        let start = (0..self.polls.len())
            .min_by_key(|&i| (self.polls[i], i))
            .unwrap_or(0);
        if self.polls.is_empty() {
            return Outcome::Found(Vec::new());
        }
        self.take(start, 0);
        match self.fill(1) {
            Some(true) => Outcome::Found(self.slots),
            Some(false) => Outcome::Infeasible,
            None => Outcome::GaveUp,
        }
    }

    /// The last slot at which sensor i's next poll may come.
    fn deadline(&self, i: usize) -> usize {
        match self.last[i] {
            Some(t) => t + self.limits[i],
            None => self.limits[i].saturating_sub(1),
        }
    }

    fn take(&mut self, i: usize, t: usize) {
        self.remaining[i] -= 1;
        if self.first[i].is_none() {
            self.first[i] = Some(t);
        }
        self.last[i] = Some(t);
        self.slots.push(i);
    }

    /// Some(found) or None when the node limit was reached.
    fn fill(&mut self, t: usize) -> Option<bool> {
        if t == self.length {
            return Some(true);
        }
        self.nodes += 1;
        if self.nodes > self.node_limit {
            return None;
        }
        // Pigeonhole on deadlines: the k-th earliest must be at least t + k.
        let mut deadlines: Vec<(usize, usize)> = (0..self.polls.len())
            .filter(|&i| self.remaining[i] > 0)
            .map(|i| (self.deadline(i), i))
            .collect();
        deadlines.sort_unstable();
        if deadlines.iter().enumerate().any(|(k, (d, _))| *d < t + k) {
            return Some(false);
        }
        for &(_, i) in &deadlines {
            if self.first[i].is_none() {
                if let Some(j) = self.twin_before[i] {
                    if self.first[j].is_none() {
                        continue;
                    }
                }
            }
            if !self.closes(i, t) {
                continue;
            }
            let saved = (self.first[i], self.last[i]);
            self.take(i, t);
            let result = self.fill(t + 1);
            if result != Some(false) {
                return result;
            }
            self.slots.pop();
            self.remaining[i] += 1;
            (self.first[i], self.last[i]) = saved;
        }
        Some(false)
    }

    /// Whether a poll of i at t keeps its wrap-around gap possible: its last poll closes the
    /// cycle back to its first, and before that its remaining polls must still reach far enough.
    fn closes(&self, i: usize, t: usize) -> bool {
        let first = self.first[i].unwrap_or(t);
        let left = self.remaining[i] as usize - 1;
        let reach = t + left * self.limits[i];
        reach + self.limits[i] >= self.length + first
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_wrap_around() {
        assert_eq!(largest_gaps(&[0, 1, 0, 1, 1], 2), vec![3, 2]);
        assert_eq!(largest_gaps(&[0, 1, 1], 2), vec![3, 2]);
    }

    #[test]
    fn digest_optima_of_the_author_variants() {
        // Digest §1.7: exact optima 1.1667 / 1.1765 / 1.125 / 1.1429 / 12/11 / 1.
        for (polls, optimum) in [
            (vec![1, 2, 2, 3, 3, 3, 4], 7.0 / 6.0),
            (vec![1, 2, 2, 2, 3, 3, 4], 20.0 / 17.0),
            (vec![1, 2, 2, 2, 2, 3, 4], 1.125),
            (vec![1, 2, 2, 2, 2, 2, 3], 8.0 / 7.0),
            (vec![1, 1, 1, 2, 2, 2, 2], 12.0 / 11.0),
            (vec![1, 1, 1, 1, 1, 1, 1], 1.0),
            (vec![1, 1, 1, 1, 2, 2, 2], 1.0),
        ] {
            let placement = place(&polls, NODE_LIMIT);
            assert!(placement.exact);
            assert!(
                (placement.k_d2 - optimum).abs() < 1e-12,
                "{polls:?}: {placement:?}"
            );
            let counts: Vec<u32> = (0..polls.len())
                .map(|s| placement.slots.iter().filter(|&&x| x == s).count() as u32)
                .collect();
            assert_eq!(counts, polls);
        }
    }

    #[test]
    fn greedy_is_a_valid_program() {
        let polls = [1, 2, 2, 3, 3, 3, 4];
        let slots = greedy(&polls);
        assert_eq!(slots.len(), 18);
        let counts: Vec<u32> = (0..7)
            .map(|s| slots.iter().filter(|&&x| x == s).count() as u32)
            .collect();
        assert_eq!(counts, polls);
        assert!(cost(&slots, &polls) >= 7.0 / 6.0);
    }
}
