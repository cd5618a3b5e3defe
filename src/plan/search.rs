//! A best-first (A*) search core that knows nothing of tracks or maps.
//!
//! The problem supplies states, a discretisation key (states with one key are one node: the
//! hybrid-A* closed set), successors with their step costs, a heuristic, an optional
//! "finish" (analytic expansion: a collision-free tail straight to the goal) and a stop test
//! for budgets and cancellation. Ties break on the lower heuristic, then on insertion order,
//! so the same problem always gives the same answer.

use std::cmp::Ordering;
use std::collections::hash_map::Entry;
use std::collections::{BinaryHeap, HashMap};

/// The most nodes a search stores: indices are `u32`, and `u32::MAX` marks "no parent".
pub(crate) const MAX_NODES: usize = u32::MAX as usize - 1;

/// Why the search stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stop {
    /// Time or expansion budget spent.
    Budget,
    /// The caller cancelled.
    Cancelled,
}

/// What the problem must provide.
pub(crate) trait SearchProblem {
    /// A continuous search state.
    type State: Copy;
    /// How a state was reached from its parent.
    type Action: Copy;

    /// The discretisation cell of `state`.
    fn key(&self, state: &Self::State) -> u64;
    /// Estimated cost to go; `f64::INFINITY` prunes the state.
    fn heuristic(&mut self, state: &Self::State) -> f64;
    /// Appends `(next state, action, step cost)` for every feasible move from `state`. A move
    /// may be left out, before any feasibility check, when `useless(key, lower)` says a state
    /// with that key reached at a step cost of at least `lower` cannot enter the open list
    /// (its node is closed or already as cheap): the search would drop it anyway.
    fn successors(
        &mut self,
        state: &Self::State,
        useless: &dyn Fn(u64, f64) -> bool,
        out: &mut Vec<(Self::State, Self::Action, f64)>,
    );
    /// True when `state` satisfies the goal on its own.
    fn is_goal(&self, state: &Self::State) -> bool;
    /// Tries to finish from `state` (heuristic `h`) with a tail the problem remembers;
    /// returns true on success. `expansion` counts expansions so far.
    fn try_finish(&mut self, state: &Self::State, h: f64, expansion: usize) -> bool;
    /// Asked once per expansion; `Some` stops the search.
    fn should_stop(&mut self, expansions: usize) -> Option<Stop>;
}

/// The result of a search.
#[derive(Debug, Clone)]
pub(crate) enum Outcome<S, A> {
    /// A path from the start: each state with the action that reached it (`None` for the
    /// start). `finished` is true when the last state was finished by `try_finish`.
    Found {
        /// The states in order.
        path: Vec<(S, Option<A>)>,
        /// Whether the problem's remembered tail completes the path.
        finished: bool,
        /// Expansions made.
        expansions: usize,
    },
    /// The reachable space is exhausted.
    Exhausted {
        /// Expansions made.
        expansions: usize,
        /// The expanded state with the lowest heuristic (`None` when the start was pruned).
        closest: Option<S>,
    },
    /// Stopped by `should_stop`.
    Stopped {
        /// Why.
        reason: Stop,
        /// Expansions made.
        expansions: usize,
        /// The expanded state with the lowest heuristic so far.
        closest: Option<S>,
    },
}

struct Node<S, A> {
    state: S,
    action: Option<A>,
    parent: u32,
    g: f64,
    closed: bool,
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    h: f64,
    node: u32,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse so the smallest f (then h, then oldest) pops first.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.h.total_cmp(&self.h))
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Runs weighted A* (`f = g + weight * h`) from `start`.
pub(crate) fn search<P: SearchProblem>(
    problem: &mut P,
    start: P::State,
    weight: f64,
) -> Outcome<P::State, P::Action> {
    let mut nodes: Vec<Node<P::State, P::Action>> = Vec::new();
    // Lookups only, never iterated: the hasher cannot change an outcome.
    let mut index: HashMap<u64, u32, foldhash::fast::RandomState> = HashMap::default();
    let mut open = BinaryHeap::new();
    let mut succ = Vec::new();

    let h0 = problem.heuristic(&start);
    if !h0.is_finite() {
        return Outcome::Exhausted {
            expansions: 0,
            closest: None,
        };
    }
    nodes.push(Node {
        state: start,
        action: None,
        parent: u32::MAX,
        g: 0.0,
        closed: false,
    });
    index.insert(problem.key(&start), 0);
    open.push(Open {
        f: weight * h0,
        h: h0,
        node: 0,
    });

    let mut expansions = 0usize;
    // The closed node with the lowest heuristic: the closest approach to the goal.
    let mut closest = (f64::INFINITY, 0usize);
    while let Some(Open { h, node, .. }) = open.pop() {
        let n = node as usize;
        if nodes[n].closed {
            continue;
        }
        nodes[n].closed = true;
        if let Some(reason) = problem.should_stop(expansions) {
            return Outcome::Stopped {
                reason,
                expansions,
                closest: Some(nodes[closest.1].state),
            };
        }
        if h < closest.0 {
            closest = (h, n);
        }
        let state = nodes[n].state;
        let g = nodes[n].g;
        if problem.is_goal(&state) {
            return found(&nodes, n, false, expansions);
        }
        if problem.try_finish(&state, h, expansions) {
            return found(&nodes, n, true, expansions);
        }
        expansions += 1;
        succ.clear();
        // A successor whose node is closed or already reached at most `g + lower` is dropped
        // below whatever it costs: the problem may skip its checks and pricing.
        let useless = |key: u64, lower: f64| {
            index.get(&key).is_some_and(|&m| {
                let m = &nodes[m as usize];
                m.closed || m.g <= g + lower
            })
        };
        problem.successors(&state, &useless, &mut succ);
        for &(next, action, cost) in &succ {
            let g2 = g + cost;
            let key = problem.key(&next);
            let slot = match index.entry(key) {
                Entry::Occupied(e) => {
                    let m = *e.get() as usize;
                    if nodes[m].closed || nodes[m].g <= g2 {
                        continue;
                    }
                    Some(m)
                }
                Entry::Vacant(_) => None,
            };
            let h2 = problem.heuristic(&next);
            if !h2.is_finite() {
                continue;
            }
            let m = match slot {
                Some(m) => {
                    nodes[m] = Node {
                        state: next,
                        action: Some(action),
                        parent: node,
                        g: g2,
                        closed: false,
                    };
                    m
                }
                None => {
                    // Node indices are u32 to keep the open list small; a search that would
                    // outgrow them stops as if its budget ran out instead of wrapping.
                    if nodes.len() >= MAX_NODES {
                        return Outcome::Stopped {
                            reason: Stop::Budget,
                            expansions,
                            closest: Some(nodes[closest.1].state),
                        };
                    }
                    nodes.push(Node {
                        state: next,
                        action: Some(action),
                        parent: node,
                        g: g2,
                        closed: false,
                    });
                    let m = nodes.len() - 1;
                    index.insert(key, m as u32);
                    m
                }
            };
            open.push(Open {
                f: g2 + weight * h2,
                h: h2,
                node: m as u32,
            });
        }
    }
    Outcome::Exhausted {
        expansions,
        closest: Some(nodes[closest.1].state),
    }
}

fn found<S: Copy, A: Copy>(
    nodes: &[Node<S, A>],
    last: usize,
    finished: bool,
    expansions: usize,
) -> Outcome<S, A> {
    let mut path = Vec::new();
    let mut i = last as u32;
    while i != u32::MAX {
        let n = &nodes[i as usize];
        path.push((n.state, n.action));
        i = n.parent;
    }
    path.reverse();
    Outcome::Found {
        path,
        finished,
        expansions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shortest path on a 1D line of integers with a wall: the answer is known.
    struct Line {
        goal: i64,
        wall: i64,
        /// Skip the moves the search calls useless.
        prune: bool,
        /// Moves skipped so.
        skipped: usize,
        /// Multiplies the exact distance heuristic (0: Dijkstra).
        informed: f64,
    }

    impl Line {
        fn new(goal: i64, wall: i64) -> Self {
            Self {
                goal,
                wall,
                prune: true,
                skipped: 0,
                informed: 1.0,
            }
        }
    }

    impl SearchProblem for Line {
        type State = i64;
        type Action = i64;
        fn key(&self, s: &i64) -> u64 {
            *s as u64
        }
        fn heuristic(&mut self, s: &i64) -> f64 {
            self.informed * (self.goal - s).abs() as f64
        }
        fn successors(
            &mut self,
            s: &i64,
            useless: &dyn Fn(u64, f64) -> bool,
            out: &mut Vec<(i64, i64, f64)>,
        ) {
            for d in [-1, 1, 3] {
                let n = s + d;
                let cost = d.abs() as f64;
                if self.prune && useless(self.key(&n), cost) {
                    self.skipped += 1;
                    continue;
                }
                if n != self.wall && n.abs() < 100 {
                    out.push((n, d, d.abs() as f64));
                }
            }
        }
        fn is_goal(&self, s: &i64) -> bool {
            *s == self.goal
        }
        fn try_finish(&mut self, _: &i64, _: f64, _: usize) -> bool {
            false
        }
        fn should_stop(&mut self, e: usize) -> Option<Stop> {
            (e > 10_000).then_some(Stop::Budget)
        }
    }

    #[test]
    fn finds_the_cheapest_path_around_a_wall() {
        // From 0 to 7 with 3 blocked: 0 -> 1 -> 2 then a jump of 3 to 5, then 6, 7 (cost 7).
        let mut p = Line::new(7, 3);
        match search(&mut p, 0, 1.0) {
            Outcome::Found { path, .. } => {
                assert_eq!(path.first().unwrap().0, 0);
                assert_eq!(path.last().unwrap().0, 7);
                let cost: i64 = path.iter().filter_map(|(_, a)| *a).map(i64::abs).sum();
                assert_eq!(cost, 7);
                assert!(path.iter().all(|(s, _)| *s != 3));
            }
            o => panic!("{o:?}"),
        }
    }

    #[test]
    fn skipping_useless_moves_changes_nothing_but_the_work() {
        // Backward steps land on closed nodes and the +3 jumps on nodes already as cheap:
        // skipping them must give the same path and expansions as checking them.
        let run = |prune: bool| {
            let mut p = Line {
                prune,
                informed: 0.0,
                ..Line::new(40, 3)
            };
            let outcome = format!("{:?}", search(&mut p, 0, 1.0));
            (outcome, p.skipped)
        };
        let (pruned, skipped) = run(true);
        let (checked, none) = run(false);
        assert_eq!(pruned, checked);
        assert_eq!(none, 0);
        assert!(skipped > 10, "{skipped}");
    }

    #[test]
    fn unreachable_goals_exhaust() {
        let mut p = Line::new(500, 3);
        assert!(matches!(search(&mut p, 0, 1.0), Outcome::Exhausted { .. }));
    }

    #[test]
    fn a_failed_search_reports_its_closest_approach() {
        // The line ends at 99 (|n| < 100): the closest reachable state to 500 is 99.
        let mut p = Line::new(500, 3);
        match search(&mut p, 0, 1.0) {
            Outcome::Exhausted { closest, .. } => assert_eq!(closest, Some(99)),
            o => panic!("{o:?}"),
        }
        // Stopped by the budget on the way, the closest is the best state expanded so far:
        // beyond the wall, short of the goal.
        let mut p = Line::new(50, 3);
        let mut budget = Budget {
            inner: &mut p,
            left: 5,
        };
        match search(&mut budget, 0, 1.0) {
            Outcome::Stopped { closest, .. } => {
                let c = closest.unwrap();
                assert!(c > 3 && c < 50, "{c}");
            }
            o => panic!("{o:?}"),
        }
    }

    /// `Line` with an expansion budget of `left`.
    struct Budget<'a> {
        inner: &'a mut Line,
        left: usize,
    }

    impl SearchProblem for Budget<'_> {
        type State = i64;
        type Action = i64;
        fn key(&self, s: &i64) -> u64 {
            self.inner.key(s)
        }
        fn heuristic(&mut self, s: &i64) -> f64 {
            self.inner.heuristic(s)
        }
        fn successors(
            &mut self,
            s: &i64,
            useless: &dyn Fn(u64, f64) -> bool,
            out: &mut Vec<(i64, i64, f64)>,
        ) {
            self.inner.successors(s, useless, out)
        }
        fn is_goal(&self, s: &i64) -> bool {
            self.inner.is_goal(s)
        }
        fn try_finish(&mut self, _: &i64, _: f64, _: usize) -> bool {
            false
        }
        fn should_stop(&mut self, e: usize) -> Option<Stop> {
            (e >= self.left).then_some(Stop::Budget)
        }
    }
}
