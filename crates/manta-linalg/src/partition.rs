//! A nested split of a mesh's elements into node-disjoint parts, for parallel assembly.
//!
//! A [`Part`] is either a leaf (a list of elements, assembled in order on one thread) or a
//! split `(left, right, separator)`: `left` and `right` share no node, so they are assembled
//! at the same time without writing the same entry twice; the `separator` holds the elements
//! that touch both, assembled after them. The split is made once per mesh and does not depend
//! on the number of threads, so every entry of an assembled vector or matrix is the sum of its
//! element contributions in one fixed order.
//!
//! How a part is split: its elements are ordered by the breadth-first level of their nodes
//! within the part (from a pseudo-peripheral node of the part), cut into `left` and a
//! remainder, and the remainder's elements that touch a node of `left` form the separator.
//! The cut is placed so that `left` and the rest of the remainder are about equal. On a sheet
//! the levels are bands across it, so the separator is a band as wide as one element's
//! stencil; the separator is split in turn, and its own levels run along the band. Why not a
//! colouring: a stencil of three rings needs about forty colours, each too small to be worth
//! a fork-join at the mesh sizes of a dome cell.

/// Elements in a part smaller than twice this are not split further: below it a fork-join
/// costs more than the work it shares.
pub(crate) const MIN_PART: usize = 128;

/// A node-disjoint nested split of elements (see the module doc).
#[derive(Debug)]
pub(crate) enum Part {
    /// Elements assembled in this order on one thread.
    Leaf(Vec<u32>),
    /// Two node-disjoint parts, then the elements that touch both.
    Split {
        left: Box<Part>,
        right: Box<Part>,
        separator: Box<Part>,
    },
}

impl Part {
    /// The nested split of `element_nodes` (node indices `< num_nodes`).
    pub(crate) fn build(num_nodes: usize, element_nodes: &[Vec<usize>]) -> Part {
        let mut scratch = Scratch {
            mark: vec![false; num_nodes],
            level: vec![u32::MAX; num_nodes],
        };
        split(
            (0..element_nodes.len() as u32).collect(),
            element_nodes,
            &mut scratch,
        )
    }

    /// Every element of the part, each once (leaves and separators).
    #[cfg(test)]
    pub(crate) fn elements(&self) -> Vec<u32> {
        match self {
            Part::Leaf(list) => list.clone(),
            Part::Split {
                left,
                right,
                separator,
            } => {
                let mut all = left.elements();
                all.extend(right.elements());
                all.extend(separator.elements());
                all
            }
        }
    }
}

/// Per-node work arrays of the split, all `false` / `u32::MAX` between uses.
struct Scratch {
    mark: Vec<bool>,
    level: Vec<u32>,
}

/// Splits `list` into node-disjoint halves and their separator, recursively.
fn split(list: Vec<u32>, element_nodes: &[Vec<usize>], scratch: &mut Scratch) -> Part {
    if list.len() < 2 * MIN_PART {
        return leaf(list);
    }
    let order = by_level(list, element_nodes, &mut scratch.level);
    let at_median = cut(&order, order.len() / 2, element_nodes, &mut scratch.mark);
    // move the cut so that the halves come out even once the separator is taken out
    let balanced = (order.len() - at_median.separator.len()) / 2;
    let rebalanced = cut(&order, balanced.max(1), element_nodes, &mut scratch.mark);
    let best = if rebalanced.span() < at_median.span() {
        rebalanced
    } else {
        at_median
    };
    // a part too small or too connected to cut: one thread does it all
    if best.right.is_empty() || 2 * best.separator.len() > order.len() {
        return leaf(order);
    }
    Part::Split {
        left: Box::new(split(best.left, element_nodes, scratch)),
        right: Box::new(split(best.right, element_nodes, scratch)),
        separator: Box::new(split(best.separator, element_nodes, scratch)),
    }
}

/// The three lists of a cut.
struct Cut {
    left: Vec<u32>,
    right: Vec<u32>,
    separator: Vec<u32>,
}

impl Cut {
    /// The elements that follow one another when each list runs on one thread.
    fn span(&self) -> usize {
        self.left.len().max(self.right.len()) + self.separator.len()
    }
}

/// `order[..at]` as the left half; of the rest, the elements touching a left node form the
/// separator.
fn cut(order: &[u32], at: usize, element_nodes: &[Vec<usize>], mark: &mut [bool]) -> Cut {
    let (left, rest) = order.split_at(at.min(order.len()));
    let set = |mark: &mut [bool], value: bool| {
        for &e in left {
            for &a in &element_nodes[e as usize] {
                mark[a] = value;
            }
        }
    };
    set(mark, true);
    let (separator, right): (Vec<u32>, Vec<u32>) = rest
        .iter()
        .partition(|&&e| element_nodes[e as usize].iter().any(|&a| mark[a]));
    set(mark, false);
    Cut {
        left: left.to_vec(),
        right,
        separator,
    }
}

/// A leaf, its elements in index order (neighbours in memory stay together).
fn leaf(mut list: Vec<u32>) -> Part {
    list.sort_unstable();
    Part::Leaf(list)
}

/// `list` sorted by the lowest breadth-first level of each element's nodes (ties by index),
/// the levels taken within the part: from a pseudo-peripheral node, the last node that a
/// sweep from the part's first node reaches. Nodes are adjacent where an element of the part
/// holds both; each further connected component continues the numbering.
fn by_level(mut list: Vec<u32>, element_nodes: &[Vec<usize>], level: &mut [u32]) -> Vec<u32> {
    let incidence = Incidence::new(&list, element_nodes);
    let Some(&start) = incidence.nodes.first() else {
        return list; // elements without nodes: nothing to order by
    };
    let far = incidence.sweep(element_nodes, start, level);
    incidence.sweep(element_nodes, far, level);
    let key = |e: u32| element_nodes[e as usize].iter().map(|&a| level[a]).min();
    list.sort_by_key(|&e| (key(e), e));
    for &a in &incidence.nodes {
        level[a] = u32::MAX;
    }
    list
}

/// The elements of each node of a part, compressed over the part's nodes.
struct Incidence {
    /// The part's nodes, ascending.
    nodes: Vec<usize>,
    ptr: Vec<usize>,
    elements: Vec<u32>,
}

impl Incidence {
    fn new(list: &[u32], element_nodes: &[Vec<usize>]) -> Self {
        let mut pairs: Vec<(usize, u32)> = list
            .iter()
            .flat_map(|&e| element_nodes[e as usize].iter().map(move |&a| (a, e)))
            .collect();
        pairs.sort_unstable();
        let mut nodes = Vec::new();
        let mut ptr = Vec::new();
        for (k, &(a, _)) in pairs.iter().enumerate() {
            if nodes.last() != Some(&a) {
                nodes.push(a);
                ptr.push(k);
            }
        }
        ptr.push(pairs.len());
        let elements = pairs.into_iter().map(|(_, e)| e).collect();
        Incidence {
            nodes,
            ptr,
            elements,
        }
    }

    /// The elements holding node `a` (a node of the part).
    fn of(&self, a: usize) -> &[u32] {
        let k = self.nodes.binary_search(&a).expect("a node of the part");
        &self.elements[self.ptr[k]..self.ptr[k + 1]]
    }

    /// Writes breadth-first levels into `level` (all `u32::MAX` on the part's nodes before)
    /// from `start`, then from the lowest unvisited node of each further component; returns
    /// the last node reached from `start`.
    fn sweep(&self, element_nodes: &[Vec<usize>], start: usize, level: &mut [u32]) -> usize {
        for &a in &self.nodes {
            level[a] = u32::MAX;
        }
        let mut queue = std::collections::VecDeque::new();
        let (mut next_level, mut last) = (0u32, start);
        for s in std::iter::once(start).chain(self.nodes.iter().copied()) {
            if level[s] != u32::MAX {
                continue;
            }
            level[s] = next_level;
            queue.push_back(s);
            while let Some(a) = queue.pop_front() {
                next_level = next_level.max(level[a] + 1);
                if s == start {
                    last = a;
                }
                for &e in self.of(a) {
                    for &b in &element_nodes[e as usize] {
                        if level[b] == u32::MAX {
                            level[b] = level[a] + 1;
                            queue.push_back(b);
                        }
                    }
                }
            }
        }
        last
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::tri_grid as grid;

    fn nodes(part: &Part, els: &[Vec<usize>]) -> std::collections::HashSet<usize> {
        part.elements()
            .iter()
            .flat_map(|&e| els[e as usize].iter().copied())
            .collect()
    }

    /// Checks every split of `part` for node-disjoint halves; returns the number of splits
    /// and the span: the elements on the longest chain of work that must follow one another
    /// (a split's halves run at the same time, then its separator).
    fn check(part: &Part, els: &[Vec<usize>]) -> (usize, usize) {
        match part {
            Part::Leaf(list) => (0, list.len()),
            Part::Split {
                left,
                right,
                separator,
            } => {
                let (l, r) = (nodes(left, els), nodes(right, els));
                assert!(l.is_disjoint(&r), "the halves of a split share a node");
                let (sl, spl) = check(left, els);
                let (sr, spr) = check(right, els);
                let (ss, sps) = check(separator, els);
                (1 + sl + sr + ss, spl.max(spr) + sps)
            }
        }
    }

    #[test]
    fn splits_are_node_disjoint_and_cover_every_element_once() {
        let els = grid(61, 41);
        let part = Part::build(61 * 41, &els);
        let mut all = part.elements();
        all.sort_unstable();
        assert_eq!(all, (0..els.len() as u32).collect::<Vec<_>>());
        let (splits, span) = check(&part, &els);
        let parallelism = els.len() as f64 / span as f64;
        println!("{} elements: {splits} splits, span {span}", els.len());
        assert!(splits >= 3, "a 4800-element grid is split more than once");
        // eight leaves of about 600 elements: two threads are kept busy
        assert!(parallelism > 4.0, "work / span = {parallelism:.2}");
    }

    #[test]
    fn small_or_fully_coupled_meshes_stay_one_leaf() {
        let small = grid(5, 5);
        assert!(matches!(Part::build(25, &small), Part::Leaf(_)));
        // every element holds node 0: no two parts can be node-disjoint
        let star: Vec<Vec<usize>> = (1..3000).map(|k| vec![0, k, k + 1]).collect();
        let part = Part::build(3001, &star);
        assert!(matches!(part, Part::Leaf(ref l) if l.len() == star.len()));
    }

    #[test]
    fn elements_without_nodes_are_kept() {
        let mut els = grid(40, 30);
        els.insert(0, Vec::new());
        els.extend((0..300).map(|_| Vec::new()));
        let mut all = Part::build(40 * 30, &els).elements();
        all.sort_unstable();
        assert_eq!(all, (0..els.len() as u32).collect::<Vec<_>>());
        let empty: Vec<Vec<usize>> = (0..600).map(|_| Vec::new()).collect();
        assert_eq!(Part::build(0, &empty).elements().len(), 600);
    }

    #[test]
    fn separate_components_and_unused_nodes_are_handled() {
        let mut els = grid(40, 30);
        let offset = 40 * 30 + 7; // seven nodes in no element
        els.extend(
            grid(40, 30)
                .into_iter()
                .map(|e| e.into_iter().map(|a| a + offset).collect()),
        );
        let part = Part::build(2 * offset, &els);
        let mut all = part.elements();
        all.sort_unstable();
        assert_eq!(all.len(), els.len());
        assert!(check(&part, &els).0 >= 1);
    }
}
