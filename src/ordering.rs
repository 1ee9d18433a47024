//! Fill-reducing elimination orders of `K` for the condensation (Sect. 4.2), by nested
//! dissection: the vertices (nodes, each with its DOFs) are split in two, the split's boundary on one side
//! is the separator, both halves are ordered recursively and the separator comes last.
//! On FE graphs this gives far less fill than minimum degree (the paper's punch mesh:
//! 16.2 M non-zeros of the factor against 30 M by AMD, `examples/bench_ordering.rs`).
use crate::error::{invalid, Result};
use faer::sparse::SymbolicSparseColMatRef;

/// Sets of at most this many vertices (nodes) are not split further (16 gave the
/// least fill on the paper's punch mesh, 16.17 M non-zeros against 16.54 M with 48).
const LEAF: usize = 16;

/// The graph of `K` (both triangles or the upper one stored) on groups of its DOFs:
/// neighbours of each group.
struct Graph {
    start: Vec<usize>,
    adj: Vec<usize>,
}

impl Graph {
    /// The graph whose vertices are the groups `group[v]` (of `n_groups`) of `k`'s
    /// vertices: two groups are neighbours when any of their vertices are.
    fn of(k: SymbolicSparseColMatRef<'_, usize>, group: &[usize], n_groups: usize) -> Graph {
        // Each pair once per run of columns of one group (a node's DOFs: nine times fewer
        // visits; the first visits, and so the neighbours' order, are the same).
        let edges = |visit: &mut dyn FnMut(usize, usize)| {
            let mut seen = vec![usize::MAX; n_groups];
            for j in 0..k.ncols() {
                let g = group[j];
                for i in k.row_idx_of_col(j) {
                    let h = group[i];
                    if h != g && std::mem::replace(&mut seen[h], g) != g {
                        visit(h, g);
                    }
                }
            }
        };
        let mut deg = vec![0usize; n_groups + 1];
        edges(&mut |a, b| {
            deg[a] += 1;
            deg[b] += 1;
        });
        let mut start = vec![0usize; n_groups + 1];
        for v in 0..n_groups {
            start[v + 1] = start[v] + deg[v];
        }
        let mut next = start.clone();
        let mut adj = vec![0usize; start[n_groups]];
        edges(&mut |a, b| {
            adj[next[a]] = b;
            next[a] += 1;
            adj[next[b]] = a;
            next[b] += 1;
        });
        // A full K (and groups of several vertices) list each pair more than once: keep every neighbour once.
        let mut out = Graph { start: vec![0; n_groups + 1], adj: Vec::with_capacity(adj.len()) };
        let mut seen = vec![usize::MAX; n_groups];
        for v in 0..n_groups {
            for &w in &adj[start[v]..start[v + 1]] {
                if std::mem::replace(&mut seen[w], v) != v {
                    out.adj.push(w);
                }
            }
            out.start[v + 1] = out.adj.len();
        }
        out
    }
    fn neighbours(&self, v: usize) -> &[usize] {
        &self.adj[self.start[v]..self.start[v + 1]]
    }
}

/// A nested-dissection order of the vertices of `k`'s graph, `order[new] = old`: each
/// set is split at the median of the coordinate whose plane cuts the fewest edges
/// (`xyz[v]`: the position of the node whose component DOF `v` is, m), which gives
/// planar separators on any mesh, graded or not.
pub fn nested_dissection(
    k: SymbolicSparseColMatRef<'_, usize>,
    xyz: &[[f64; 3]],
) -> Result<Vec<usize>> {
    let n = k.ncols();
    if xyz.len() != n {
        return invalid!("dof_positions", "{} DOF positions for {n} DOFs", xyz.len());
    }
    if let Some(v) = xyz.iter().position(|x| x.iter().any(|c| !c.is_finite())) {
        return Err(crate::error::Error::NonFinite {
            key: format!("dof_positions[{v}]"),
            value: xyz[v].iter().copied().find(|c| !c.is_finite()).unwrap_or(f64::NAN),
        });
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    // Consecutive DOFs at one position (a node's components) are split as one vertex:
    // the graph is nine times smaller and the separators keep a node's DOFs together.
    let mut group = vec![0usize; n];
    let mut first = vec![0usize];
    for v in 1..n {
        if xyz[v] != xyz[v - 1] {
            first.push(v);
        }
        group[v] = first.len() - 1;
    }
    let graph = Graph::of(k, &group, first.len());
    let positions: Vec<[f64; 3]> = first.iter().map(|&v| xyz[v]).collect();
    let mut d = Dissection {
        graph: &graph,
        xyz: &positions,
        set: vec![0; first.len()],
        sets: 0,
        order: Vec::with_capacity(first.len()),
    };
    d.dissect((0..first.len()).collect());
    first.push(n);
    Ok(d.order.iter().flat_map(|&g| first[g]..first[g + 1]).collect())
}

struct Dissection<'a> {
    graph: &'a Graph,
    xyz: &'a [[f64; 3]],
    /// Which set (of the recursion) each vertex is in now, and its side in that set's split.
    set: Vec<usize>,
    sets: usize,
    order: Vec<usize>,
}

impl Dissection<'_> {
    fn dissect(&mut self, verts: Vec<usize>) {
        if verts.len() <= LEAF {
            self.order.extend(verts);
            return;
        }
        // Label the set: side A (`id`) or B (`id + 1`) of its split.
        self.sets += 1;
        let id = 2 * self.sets;
        self.label_sides(&verts, id);
        let (mut a, mut b): (Vec<usize>, Vec<usize>) =
            verts.iter().partition(|&&v| self.set[v] == id);
        if a.is_empty() || b.is_empty() {
            self.order.extend(verts);
            return;
        }
        // The separator: the side's vertices with a neighbour across (the smaller side's
        // boundary), removed from it.
        let boundary = |d: &Self, part: &[usize], other: usize| -> Vec<bool> {
            part.iter().map(|&v| d.graph.neighbours(v).iter().any(|&w| d.set[w] == other)).collect()
        };
        let in_a = boundary(self, &a, id + 1);
        let in_b = boundary(self, &b, id);
        let (na, nb) = (in_a.iter().filter(|x| **x).count(), in_b.iter().filter(|x| **x).count());
        let (part, flags) = if na <= nb { (&mut a, in_a) } else { (&mut b, in_b) };
        let mut sep = Vec::with_capacity(na.min(nb));
        let mut keep = Vec::with_capacity(part.len());
        for (v, s) in part.iter().zip(flags) {
            if s {
                sep.push(*v)
            } else {
                keep.push(*v)
            }
        }
        *part = keep;
        // Mark the separator out of both halves before recursing.
        sep.iter().for_each(|&v| self.set[v] = usize::MAX);
        self.dissect(a);
        self.dissect(b);
        self.order.extend(sep);
    }

    /// Labels `verts` with `id` (side A) or `id + 1` (side B).
    fn label_sides(&mut self, verts: &[usize], id: usize) {
        verts.iter().for_each(|&v| self.set[v] = id);
        let xyz = self.xyz;
        // The axis whose median plane cuts the fewest edges.
        let mut best = (usize::MAX, 0, 0.0);
        for axis in 0..3 {
            let mut vals: Vec<f64> = verts.iter().map(|&v| xyz[v][axis]).collect();
            let mid = vals.len() / 2;
            let m = *vals.select_nth_unstable_by(mid, f64::total_cmp).1;
            let cut = verts
                .iter()
                .filter(|&&v| {
                    xyz[v][axis] < m
                        && self
                            .graph
                            .neighbours(v)
                            .iter()
                            .any(|&w| self.set[w] == id && xyz[w][axis] >= m)
                })
                .count();
            let below = verts.iter().filter(|&&v| xyz[v][axis] < m).count();
            if below > 0 && cut < best.0 {
                best = (cut, axis, m);
            }
        }
        let (_, axis, m) = best;
        verts.iter().filter(|&&v| xyz[v][axis] >= m).for_each(|&v| self.set[v] = id + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condense::Condensation;
    use crate::mesh::PunchMesh;
    use crate::model::Model;
    use crate::surface::Profile;

    #[test]
    fn an_order_of_every_dof_with_less_fill_than_amd() {
        let model =
            Model::punch(Profile::Flat, PunchMesh { size: 1.0, patch: 8, outer: 4, depth: 12 })
                .unwrap();
        let body = model.body.fe().unwrap();
        let k = body.stiffness().unwrap();
        let mut order = nested_dissection(k.symbolic(), &body.dof_positions()).unwrap();
        let dofs: Vec<_> = model.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let nd = Condensation::new(
            k.as_ref(),
            dofs.clone(),
            model.surface.frames.clone(),
            Some(&order),
            vec![],
        )
        .unwrap();
        let amd = Condensation::new(k.as_ref(), dofs, model.surface.frames.clone(), None, vec![])
            .unwrap();
        assert!(
            nd.stats.nnz_l < amd.stats.nnz_l,
            "nested dissection {} vs AMD {}",
            nd.stats.nnz_l,
            amd.stats.nnz_l
        );
        order.sort();
        assert!(order.iter().enumerate().all(|(i, &v)| i == v), "a permutation");
    }

    #[test]
    fn refuses_positions_of_the_wrong_size_or_not_finite() {
        let model =
            Model::punch(Profile::Flat, PunchMesh { size: 1.0, patch: 4, outer: 3, depth: 4 })
                .unwrap();
        let body = model.body.fe().unwrap();
        let k = body.stiffness().unwrap();
        let mut xyz = body.dof_positions();
        let e = nested_dissection(k.symbolic(), &xyz[1..]).unwrap_err();
        assert_eq!(e.key(), Some("dof_positions"), "{e}");
        xyz[3][1] = f64::NAN;
        let e = nested_dissection(k.symbolic(), &xyz).unwrap_err();
        assert_eq!(e.key(), Some("dof_positions[3]"), "{e}");
    }
}
