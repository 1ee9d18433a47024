//! The potential contact surface (Sect. 2): contact nodes, their unit frames
//! (n, t, o), initial gaps `g_i` from the punch profile, and trapezoidal weights `I_i`.
use crate::error::{invalid, Error, Result};
use crate::mesh::{BoxMesh, Face};

/// Initial gap `g(s, t)` (m) between the undeformed surface and the rigid foundation.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    Flat,
    /// `c (s^2 + t^2)`: a sphere of radius `R = 1 / (2c)` (the paper's Hertz punch, c = 5e-3).
    Paraboloid {
        c: f64,
    },
    /// `c (s^2 + t^2)^2` (the paper's second punch, c = 0.75).
    RadialQuartic {
        c: f64,
    },
    /// `c (s^4 + t^4)` (the paper's third punch, c = 0.75).
    SquareQuartic {
        c: f64,
    },
    /// A flat-ended circular punch of `radius`: `max(0, r - radius)` (a 45° chamfer
    /// beyond the face, so for indentations far below the node spacing only the flat
    /// face touches).
    FlatPunch {
        radius: f64,
    },
    /// A cylinder of `radius` R and `length` L, its axis along t: `s^2 / (2R)` for
    /// `|t| <= L/2`, plus a 45° chamfer `|t| - L/2` beyond its ends (Hertz's line
    /// contact along its length, the flat punch's sharp edge at its ends).
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// A smooth profile plus a rough surface's gap `max h - h(s, t)` (`roughness`).
    Rough {
        base: Box<Profile>,
        map: std::sync::Arc<crate::roughness::HeightMap>,
    },
}

/// A lower bound on the memory of one contact node: its surface data (about 150
/// bytes) and the solver's state and laws on it.
pub const NODE_BYTES: usize = 1024;

/// Refuses a patch of `ns x nt` nodes that cannot fit in memory at `NODE_BYTES` each,
/// before any per-node array (a grid of 1e10 nodes aborted the program allocating it).
fn fits(ns: usize, nt: usize) -> Result<()> {
    let bytes =
        crate::sizes::product("region", crate::sizes::product("region", ns, nt)?, NODE_BYTES)?;
    crate::sizes::require("region", &format!("a contact patch of {ns} x {nt} nodes"), bytes as u64)
}

impl Profile {
    pub fn gap(&self, s: f64, t: f64) -> f64 {
        match self {
            Profile::Flat => 0.0,
            Profile::Paraboloid { c } => c * (s * s + t * t),
            Profile::RadialQuartic { c } => c * (s * s + t * t).powi(2),
            Profile::SquareQuartic { c } => c * (s.powi(4) + t.powi(4)),
            Profile::FlatPunch { radius } => (s.hypot(t) - radius).max(0.0),
            Profile::Cylinder { radius, length } => {
                0.5 * s * s / radius + (t.abs() - 0.5 * length).max(0.0)
            }
            Profile::Rough { base, map } => base.gap(s, t) + map.gap(s, t),
        }
    }
    /// Whether the profile is even about s = 0 and t = 0 (every smooth one is).
    pub fn is_even(&self) -> bool {
        !matches!(self, Profile::Rough { .. })
    }
    /// The paper's punch number 1, 2 or 3 (Sect. 5.1).
    pub fn paper_punch(number: usize) -> Result<Profile> {
        match number {
            1 => Ok(Profile::Paraboloid { c: 5e-3 }),
            2 => Ok(Profile::RadialQuartic { c: 0.75 }),
            3 => Ok(Profile::SquareQuartic { c: 0.75 }),
            _ => invalid!("punch", "the paper has punches 1, 2 and 3, not {number}"),
        }
    }
}

/// Contact nodes with the data of eqs (2)-(4).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSurface {
    /// Mesh node of each contact node.
    pub nodes: Vec<usize>,
    /// In-plane coordinates (s, t) of each node (m).
    pub st: Vec<[f64; 2]>,
    /// Unit directions of each node, rows n (towards the foundation), t, o.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// Initial gaps `g_i` (m).
    pub gaps: Vec<f64>,
    /// Trapezoidal weights `I_i` (m^2).
    pub weights: Vec<f64>,
    /// Nodes per row along s and t: node `a + ns b` sits at (s_a, t_b).
    pub grid: [usize; 2],
    /// Undeformed position of each node (m).
    pub xyz: Vec<[f64; 3]>,
    /// Nodes on a side of the patch beyond which the body's surface goes on (not a
    /// symmetry plane, not the edge of the body's face): contact reaching them may be
    /// cut off by the patch (`Solver::set_patch_edge`).
    pub edge: Vec<bool>,
    /// The rough part of each node's gap (`max h - h` of a height map; 0 for smooth
    /// profiles): the roughness whose wear the outputs follow.
    pub roughness: Vec<f64>,
}

impl ContactSurface {
    /// The nodes of `face` inside the rectangle `region = [[s0, s1], [t0, t1]]` of the
    /// face's in-plane axes (for z faces s = x, t = y). The region's edges must lie on
    /// node lines. Frames: n is the outward normal of the face, t the s axis, o = n x t.
    pub fn on_face(
        mesh: &BoxMesh,
        face: Face,
        region: [[f64; 2]; 2],
        profile: Profile,
    ) -> Result<Self> {
        let [sa, ta] = face.plane_axes();
        let mut idx = [vec![], vec![]];
        // Per axis, whether the patch's low and high sides lie inside the face.
        let mut inner = [[false; 2]; 2];
        for (d, (&axis, r)) in [sa, ta].iter().zip(region.iter()).enumerate() {
            let coords = &mesh.axes[axis];
            let (lo, hi) = (coords[0], *coords.last().unwrap());
            let tol = 1e-9 * (hi - lo);
            if !(r[0] < r[1]) {
                return invalid!("region", "contact region [{}, {}] along axis {} is empty or inverted: the lower bound must be below the upper", r[0], r[1], ["x", "y", "z"][axis]);
            }
            if r[0] < lo - tol || r[1] > hi + tol {
                return invalid!("region", "contact region [{}, {}] along axis {} lies outside face {face:?}, which spans [{lo}, {hi}]",
                    r[0], r[1], ["x", "y", "z"][axis]
                );
            }
            for end in r {
                if !coords.iter().any(|c| (c - end).abs() <= tol) {
                    return invalid!(
                        "region",
                        "contact region edge {end} along axis {} is not on a node line of the mesh",
                        ["x", "y", "z"][axis]
                    );
                }
            }
            idx[d] = (0..coords.len())
                .filter(|&i| coords[i] >= r[0] - tol && coords[i] <= r[1] + tol)
                .collect();
            inner[d] = [r[0] > lo + tol, r[1] < hi - tol];
        }
        fits(idx[0].len(), idx[1].len())?;
        let mut n = [0.0; 3];
        n[face.axis()] = face.sign();
        let mut t = [0.0; 3];
        t[sa] = 1.0;
        let o = [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]];
        let trapezoid = |axis: usize, ids: &[usize]| -> Vec<f64> {
            let c = &mesh.axes[axis];
            (0..ids.len())
                .map(|k| {
                    let left = if k > 0 { c[ids[k]] - c[ids[k - 1]] } else { 0.0 };
                    let right = if k + 1 < ids.len() { c[ids[k + 1]] - c[ids[k]] } else { 0.0 };
                    0.5 * (left + right)
                })
                .collect()
        };
        // Trapezoidal rule, integration points at the nodes (Sect. 5). A node on the
        // patch edge gets half its interior tributary length; where that edge is a
        // symmetry plane this is exactly right, because the node of the full model is
        // split by the plane and the modelled half carries half its area (and force).
        if let Profile::Rough { map, .. } = &profile {
            let lo = [mesh.axes[sa][idx[0][0]], mesh.axes[ta][idx[1][0]]];
            let hi =
                [mesh.axes[sa][*idx[0].last().unwrap()], mesh.axes[ta][*idx[1].last().unwrap()]];
            if !map.covers(lo[0], lo[1]) || !map.covers(hi[0], hi[1]) {
                return invalid!("height-map", "the height map spans {:?} (s, t), the contact patch {:?} to {:?}: it must cover the patch", map.extent(), lo, hi);
            }
        }
        let (ws, wt) = (trapezoid(sa, &idx[0]), trapezoid(ta, &idx[1]));
        let mut surf = ContactSurface {
            nodes: vec![],
            st: vec![],
            frames: vec![],
            gaps: vec![],
            weights: vec![],
            grid: [idx[0].len(), idx[1].len()],
            xyz: vec![],
            edge: vec![],
            roughness: vec![],
        };
        let side =
            |k: usize, n: usize, inner: [bool; 2]| (k == 0 && inner[0]) || (k + 1 == n && inner[1]);
        for (b, &j) in idx[1].iter().enumerate() {
            for (a, &i) in idx[0].iter().enumerate() {
                let mut ijk = [0; 3];
                ijk[face.axis()] = mesh.face_layer(face);
                ijk[sa] = i;
                ijk[ta] = j;
                let (s, tt) = (mesh.axes[sa][i], mesh.axes[ta][j]);
                surf.nodes.push(mesh.node(ijk));
                surf.xyz.push(mesh.coords(mesh.node(ijk)));
                surf.st.push([s, tt]);
                surf.frames.push([n, t, o]);
                surf.gaps.push(profile.gap(s, tt));
                surf.roughness.push(match &profile {
                    Profile::Rough { map, .. } => map.gap(s, tt),
                    _ => 0.0,
                });
                surf.weights.push(ws[a] * wt[b]);
                surf.edge.push(side(a, idx[0].len(), inner[0]) || side(b, idx[1].len(), inner[1]));
            }
        }
        Ok(surf)
    }

    /// The surface z = 0 of a half-space: a uniform grid of `elements` intervals over
    /// `region` (x, y), frames and weights as for the top face of an FE body; `nodes`
    /// numbers the grid. Every side of the patch is its edge but the low sides on the
    /// symmetry planes x = 0, y = 0 flagged in `symmetry`.
    pub fn half_space(
        region: [[f64; 2]; 2],
        elements: [usize; 2],
        profile: Profile,
        symmetry: [bool; 2],
    ) -> Result<Self> {
        if elements.contains(&0)
            || region.iter().any(|r| !(r[0] < r[1]) || !r[0].is_finite() || !r[1].is_finite())
        {
            return invalid!("region", "half-space patch: region = {region:?} needs increasing finite bounds and elements = {elements:?} at least 1 per axis");
        }
        fits(elements[0].saturating_add(1), elements[1].saturating_add(1))?;
        let mesh = BoxMesh::new(
            crate::mesh::uniform(region[0][0], region[0][1], elements[0]),
            crate::mesh::uniform(region[1][0], region[1][1], elements[1]),
            vec![-1.0, 0.0],
        )?;
        let mut surf = ContactSurface::on_face(&mesh, Face::ZMax, region, profile)?;
        surf.nodes = (0..surf.len()).collect();
        let [ns, nt] = surf.grid;
        for (k, e) in surf.edge.iter_mut().enumerate() {
            let (a, b) = (k % ns, k / ns);
            *e = (a == 0 && !symmetry[0]) || a + 1 == ns || (b == 0 && !symmetry[1]) || b + 1 == nt;
        }
        Ok(surf)
    }

    /// One period of a periodic surface: `elements` nodes per axis at `x0 + k h` (the
    /// node at the far end is the first one's image, so it is not repeated), each with
    /// the full cell `h_x h_y`; no patch edge.
    pub fn periodic(region: [[f64; 2]; 2], elements: [usize; 2], profile: Profile) -> Result<Self> {
        if elements.iter().any(|&e| e < 2)
            || region.iter().any(|r| !(r[0] < r[1]) || !r[0].is_finite() || !r[1].is_finite())
        {
            return invalid!("region", "a periodic patch needs increasing finite bounds and >= 2 nodes per axis, got {region:?}, {elements:?}");
        }
        let h = [0, 1].map(|a| (region[a][1] - region[a][0]) / elements[a] as f64);
        let inner = [0, 1].map(|a| [region[a][0], region[a][0] + (elements[a] - 1) as f64 * h[a]]);
        let mut surf =
            ContactSurface::half_space(inner, elements.map(|e| e - 1), profile, [false, false])?;
        surf.weights.iter_mut().for_each(|w| *w = h[0] * h[1]);
        surf.edge.iter_mut().for_each(|e| *e = false);
        Ok(surf)
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
    pub fn area(&self) -> f64 {
        self.weights.iter().sum()
    }
}

/// A facet of a general contact surface: indices of 3 or 4 contact nodes, counter-
/// clockwise seen from the foundation (so the right-hand normal points towards it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Facet {
    Triangle([usize; 3]),
    Quad([usize; 4]),
}

impl Facet {
    /// Facets from a host's rows `raw[nf][4]` (the argument `facets`) of indices, with
    /// index base `base`, into `n` contact nodes; a fourth index below `base` makes a
    /// triangle.
    pub fn from_rows(raw: &[i64], n: usize, base: i64) -> Result<Vec<Facet>> {
        let facet = |(f, q): (usize, &[i64])| {
            let index = |k: usize| -> Result<usize> {
                let v = q[k].saturating_sub(base);
                if v < 0 || v >= n as i64 {
                    return Err(Error::invalid(
                        format!("facets[{f}][{k}]"),
                        format!("facets[{f}][{k}] = {} is out of range for {n} contact nodes with index_base {base}", q[k]),
                    ));
                }
                Ok(v as usize)
            };
            Ok(if q[3] < base {
                Facet::Triangle([index(0)?, index(1)?, index(2)?])
            } else {
                Facet::Quad([index(0)?, index(1)?, index(2)?, index(3)?])
            })
        };
        raw.chunks_exact(4).enumerate().map(facet).collect()
    }

    /// Its node indices in order.
    pub fn nodes(&self) -> &[usize] {
        match self {
            Facet::Triangle(n) => n,
            Facet::Quad(n) => n,
        }
    }
}

/// A symmetry plane `normal . x = offset` of the model: a node on it has its normal in
/// the plane (the full model's surface is mirrored there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub normal: [f64; 3],
    pub offset: f64,
}

impl Plane {
    /// Planes from a host's rows `raw[np][4]`: a, b, c, d of `a x + b y + c z = d`.
    pub fn from_rows(raw: &[f64]) -> Vec<Plane> {
        raw.chunks_exact(4).map(|c| Plane { normal: [c[0], c[1], c[2]], offset: c[3] }).collect()
    }
}

/// Weights `I_i` and frames of a contact surface given as facets: what eqs (2)-(4) need
/// of a curved or unstructured surface.
#[derive(Debug, Clone, PartialEq)]
pub struct FacetGeometry {
    /// Lumped facet areas `I_i = sum_f int_f N_i dA` (m^2): a quarter of a rectangle, a
    /// third of a triangle; a node on a symmetry plane gets only its modelled side.
    pub weights: Vec<f64>,
    /// Rows n (the area-weighted normal `sum_f int_f N_i n dA`, unit, in every symmetry
    /// plane through the node), t (one tangent direction for the whole surface, projected
    /// onto each node's tangent plane: `FacetGeometry::new`), o = n x t.
    pub frames: Vec<[[f64; 3]; 3]>,
    /// That direction (unit): the one given, or the global axis least aligned with the
    /// surface's total area vector.
    pub tangent: [f64; 3],
}

/// A node's t is refused when the surface's tangent direction is within this sine of
/// its normal (about 5.7 degrees): near there the projected t turns by large angles
/// between neighbouring nodes, and at the normal it is undefined.
const TANGENT_ACROSS_NORMAL: f64 = 0.1;

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let l = dot(a, a).sqrt();
    (l > 0.0 && l.is_finite()).then(|| a.map(|c| c / l))
}

impl FacetGeometry {
    /// The weights and frames of the nodes `xyz` (m) of the facets, with the model's
    /// symmetry `planes`. Bilinear quads are integrated by 2 x 2 Gauss points (exact for
    /// plane quads), triangles exactly. The frames are one field: every node's t is the
    /// `tangent` direction (default: the global axis least aligned with the surface's
    /// total area vector) projected onto its tangent plane, so a foundation motion `d_t`
    /// slides the whole surface the same way; a node whose normal is within about 6
    /// degrees of that direction is refused (give a direction across the surface).
    pub fn new(
        xyz: &[[f64; 3]],
        facets: &[Facet],
        planes: &[Plane],
        tangent: Option<[f64; 3]>,
    ) -> Result<FacetGeometry> {
        let n = xyz.len();
        if n == 0 || facets.is_empty() {
            return invalid!(
                "facets",
                "a facet surface needs nodes and facets, got {n} nodes and {} facets",
                facets.len()
            );
        }
        for (i, x) in xyz.iter().enumerate() {
            if x.iter().any(|c| !c.is_finite()) {
                return Err(Error::NonFinite {
                    key: format!("nodes[{i}]"),
                    value: x.iter().copied().find(|c| !c.is_finite()).unwrap_or(f64::NAN),
                });
            }
        }
        let mut weights = vec![0.0; n];
        let mut normals = vec![[0.0; 3]; n];
        for (f, facet) in facets.iter().enumerate() {
            let ids = facet.nodes();
            if let Some(&bad) = ids.iter().find(|&&i| i >= n) {
                return invalid!(
                    format!("facets[{f}]"),
                    "facet {f}: node index {bad} out of range for {n} surface nodes"
                );
            }
            if (1..ids.len()).any(|a| ids[..a].contains(&ids[a])) {
                return invalid!(format!("facets[{f}]"), "facet {f} names a node twice: {ids:?}");
            }
            let area = integrate(xyz, facet, |i, w, v| {
                weights[i] += w;
                (0..3).for_each(|c| normals[i][c] += v[c]);
            });
            if !(dot(area, area) > 0.0) {
                return invalid!(
                    format!("facets[{f}]"),
                    "facet {f} ({ids:?}) has no area: its nodes are collinear or coincide"
                );
            }
        }
        // A node "on" a plane: within 1e-9 of the surface's extent.
        let extent = (0..3)
            .map(|k| {
                xyz.iter().map(|x| x[k]).fold(f64::MIN, f64::max)
                    - xyz.iter().map(|x| x[k]).fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max);
        let mut plane_normals = Vec::with_capacity(planes.len());
        for (p, plane) in planes.iter().enumerate() {
            match unit(plane.normal) {
                Some(u) if plane.offset.is_finite() => plane_normals.push((u, plane.offset / dot(plane.normal, plane.normal).sqrt())),
                _ => return invalid!(format!("symmetry[{p}]"), "symmetry plane {p}: normal {:?} and offset {} must be finite with a non-zero normal", plane.normal, plane.offset),
            }
        }
        let tangent = surface_tangent(tangent, &normals)?;
        let frames = (0..n)
            .map(|i| {
                if weights[i] == 0.0 {
                    return invalid!(
                        format!("nodes[{i}]"),
                        "surface node {i} belongs to no facet: it would carry no area"
                    );
                }
                let on = plane_normals.iter().filter(|(u, d)| (dot(*u, xyz[i]) - d).abs() <= 1e-9 * extent);
                let nrm = node_normal(normals[i], weights[i], on.map(|(u, _)| *u)).ok_or_else(|| Error::invalid(format!("nodes[{i}]"), format!("surface node {i}: its facets' normals cancel (or lie across its symmetry planes), so it has no normal; are the facets oriented alike?")))?;
                let s = dot(tangent, nrm);
                match unit([0, 1, 2].map(|c| tangent[c] - s * nrm[c])) {
                    Some(t) if 1.0 - s * s >= TANGENT_ACROSS_NORMAL.powi(2) => Ok([nrm, t, cross(nrm, t)]),
                    _ => invalid!(format!("nodes[{i}]"), "surface node {i}: its normal {nrm:?} is within {:.1} degrees of the tangent direction {tangent:?}, which cannot be projected onto its tangent plane consistently; give a tangent direction across the surface", TANGENT_ACROSS_NORMAL.asin().to_degrees()),
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(FacetGeometry { weights, frames, tangent })
    }
}

/// The surface's one tangent direction (unit): `given`, or the global axis least
/// aligned with the sum of the nodes' area vectors `normals`.
fn surface_tangent(given: Option<[f64; 3]>, normals: &[[f64; 3]]) -> Result<[f64; 3]> {
    if let Some(d) = given {
        return match unit(d) {
            Some(u) => Ok(u),
            None => invalid!("tangent", "the tangent direction {d:?} must be finite and non-zero"),
        };
    }
    let total = normals.iter().fold([0.0; 3], |a, v| [a[0] + v[0], a[1] + v[1], a[2] + v[2]]);
    let k = (0..3).min_by(|&a, &b| total[a].abs().total_cmp(&total[b].abs())).unwrap_or(0);
    let mut t = [0.0; 3];
    t[k] = 1.0;
    Ok(t)
}

/// Integrates the area vector `n dA` of `facet` over its nodes: `add(node, |n dA|
/// share, n dA share)` for each; returns the facet's area vector. Bilinear quads by 2 x 2
/// Gauss points (exact for plane quads), triangles exactly (a third to each node).
fn integrate(
    xyz: &[[f64; 3]],
    facet: &Facet,
    mut add: impl FnMut(usize, f64, [f64; 3]),
) -> [f64; 3] {
    match *facet {
        Facet::Triangle([a, b, c]) => {
            let e1 = [0, 1, 2].map(|k| xyz[b][k] - xyz[a][k]);
            let e2 = [0, 1, 2].map(|k| xyz[c][k] - xyz[a][k]);
            let area = cross(e1, e2).map(|v| 0.5 * v);
            let len = dot(area, area).sqrt();
            for i in [a, b, c] {
                add(i, len / 3.0, area.map(|v| v / 3.0));
            }
            area
        }
        Facet::Quad(q) => {
            const CORNER: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
            let g = 1.0 / 3f64.sqrt();
            let mut area = [0.0; 3];
            for [xi, eta] in [[-g, -g], [g, -g], [g, g], [-g, g]] {
                let (mut dxi, mut deta) = ([0.0; 3], [0.0; 3]);
                for (a, c) in CORNER.iter().enumerate() {
                    for k in 0..3 {
                        dxi[k] += 0.25 * c[0] * (1.0 + eta * c[1]) * xyz[q[a]][k];
                        deta[k] += 0.25 * c[1] * (1.0 + xi * c[0]) * xyz[q[a]][k];
                    }
                }
                let da = cross(dxi, deta);
                let len = dot(da, da).sqrt();
                (0..3).for_each(|k| area[k] += da[k]);
                for (a, c) in CORNER.iter().enumerate() {
                    let shape = 0.25 * (1.0 + xi * c[0]) * (1.0 + eta * c[1]);
                    add(q[a], shape * len, da.map(|v| shape * v));
                }
            }
            area
        }
    }
}

/// The unit normal of a node with the summed area vector `normal` and `weight` (its
/// |n dA| summed), kept within every symmetry plane through it (unit normals `planes`:
/// Gram–Schmidt on them, then their complement); `None` when the normal has cancelled
/// (much shorter than the weight).
fn node_normal(
    normal: [f64; 3],
    weight: f64,
    planes: impl Iterator<Item = [f64; 3]>,
) -> Option<[f64; 3]> {
    let mut basis: Vec<[f64; 3]> = vec![];
    for u in planes {
        let mut v = u;
        for b in &basis {
            let s = dot(v, *b);
            (0..3).for_each(|k| v[k] -= s * b[k]);
        }
        // A plane parallel to one already taken adds nothing.
        if dot(v, v) > 1e-18 {
            basis.extend(unit(v));
        }
    }
    let mut m = normal;
    for b in &basis {
        let s = dot(m, *b);
        (0..3).for_each(|k| m[k] -= s * b[k]);
    }
    unit(m).filter(|_| dot(m, m).sqrt() > 1e-6 * weight)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::PunchMesh;

    #[test]
    fn paper_patch_weights_frames_and_gaps() {
        let mesh = PunchMesh::PAPER.build().unwrap();
        for number in 1..=3 {
            let profile = Profile::paper_punch(number).unwrap();
            let s = ContactSurface::on_face(
                &mesh,
                Face::ZMax,
                [[0.0, 0.1], [0.0, 0.1]],
                profile.clone(),
            )
            .unwrap();
            assert_eq!(s.len(), 121);
            assert!((s.area() - 0.01).abs() < 1e-15, "weights sum to the patch area");
            // Corner node at the symmetry axis: a quarter of an interior node's weight.
            assert!(
                (s.weights[0] - 0.25e-4).abs() < 1e-18
                    && (s.weights[1] - 0.5e-4).abs() < 1e-18
                    && (s.weights[12] - 1e-4).abs() < 1e-18
            );
            for i in 0..s.len() {
                let f = s.frames[i];
                for a in 0..3 {
                    for b in 0..3 {
                        let dot: f64 = (0..3).map(|c| f[a][c] * f[b][c]).sum();
                        assert!((dot - (a == b) as u8 as f64).abs() < 1e-15, "frame orthonormal");
                    }
                }
                let x = mesh.coords(s.nodes[i]);
                assert_eq!(x[2], 0.0);
                assert_eq!([x[0], x[1]], s.st[i]);
                assert_eq!(s.gaps[i], profile.gap(x[0], x[1]));
            }
        }
        let p = Profile::paper_punch(1).unwrap();
        assert!((p.gap(0.1, 0.0) - 5e-5).abs() < 1e-18);
        assert!((Profile::paper_punch(3).unwrap().gap(0.1, 0.1) - 1.5e-4).abs() < 1e-15);
        assert!(Profile::paper_punch(4).is_err());
    }

    #[test]
    fn rejects_patch_outside_face_or_off_node_lines() {
        let mesh = PunchMesh::PAPER.build().unwrap();
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 1.5], [0.0, 0.1]], Profile::Flat)
            .unwrap_err();
        assert!(e.to_string().contains("outside face"), "{e}");
        let e =
            ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.105], [0.0, 0.1]], Profile::Flat)
                .unwrap_err();
        assert!(e.to_string().contains("not on a node line"), "{e}");
        let e = ContactSurface::on_face(&mesh, Face::ZMax, [[0.1, 0.0], [0.0, 0.1]], Profile::Flat)
            .unwrap_err();
        assert!(e.to_string().contains("empty or inverted"), "{e}");
        let e =
            ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.05, 0.05]], Profile::Flat)
                .unwrap_err();
        assert!(e.to_string().contains("empty or inverted"), "{e}");
    }

    #[test]
    fn patch_edge_is_where_the_surface_goes_on() {
        // The paper's patch: the sides x = 0 and y = 0 lie on the face's edges (symmetry
        // planes), x = 0.1 and y = 0.1 inside the 1 m face.
        let mesh = PunchMesh::PAPER.build().unwrap();
        let s = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat)
            .unwrap();
        for (i, st) in s.st.iter().enumerate() {
            assert_eq!(
                s.edge[i],
                (st[0] - 0.1).abs() < 1e-12 || (st[1] - 0.1).abs() < 1e-12,
                "node {i} at {st:?}"
            );
        }
        assert_eq!(s.edge.iter().filter(|e| **e).count(), 21);
        // A patch covering the whole face (the paper's block) has no edge.
        let block = crate::mesh::paper_block_mesh(2).unwrap();
        let s =
            ContactSurface::on_face(&block, Face::ZMin, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat)
                .unwrap();
        assert!(s.edge.iter().all(|e| !e));
        // A half-space: every side but the symmetry planes.
        let h = ContactSurface::half_space(
            [[0.0, 1.0], [-1.0, 1.0]],
            [4, 4],
            Profile::Flat,
            [true, false],
        )
        .unwrap();
        let expect: Vec<bool> = h.st.iter().map(|st| st[0] == 1.0 || st[1].abs() == 1.0).collect();
        assert_eq!(h.edge, expect);
        let all = ContactSurface::half_space(
            [[0.0, 1.0], [0.0, 1.0]],
            [4, 4],
            Profile::Flat,
            [false, false],
        )
        .unwrap();
        assert_eq!(all.edge.iter().filter(|e| **e).count(), 16);
    }

    #[test]
    fn bottom_face_frame_points_down() {
        let mesh = crate::mesh::paper_block_mesh(2).unwrap();
        let s = ContactSurface::on_face(&mesh, Face::ZMin, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat)
            .unwrap();
        assert_eq!(s.frames[0], [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]);
    }

    fn quad_grid(
        nx: usize,
        ny: usize,
        at: impl Fn(usize, usize) -> [f64; 3],
    ) -> (Vec<[f64; 3]>, Vec<Facet>) {
        let xyz =
            (0..ny).flat_map(|j| (0..nx).map(move |i| (i, j))).map(|(i, j)| at(i, j)).collect();
        let facets = (0..ny - 1)
            .flat_map(|j| {
                (0..nx - 1).map(move |i| {
                    Facet::Quad([
                        i + nx * j,
                        i + 1 + nx * j,
                        i + 1 + nx * (j + 1),
                        i + nx * (j + 1),
                    ])
                })
            })
            .collect();
        (xyz, facets)
    }

    #[test]
    fn facets_of_the_paper_patch_give_its_weights_and_frames() {
        // The facet surface of the graded punch patch equals the structured one exactly.
        let mesh = PunchMesh { size: 1.0, patch: 10, outer: 6, depth: 12 }.build().unwrap();
        let s = ContactSurface::on_face(&mesh, Face::ZMax, [[0.0, 0.1], [0.0, 0.1]], Profile::Flat)
            .unwrap();
        let [ns, nt] = s.grid;
        let (_, facets) = quad_grid(ns, nt, |_, _| [0.0; 3]);
        let planes = [
            Plane { normal: [1.0, 0.0, 0.0], offset: 0.0 },
            Plane { normal: [0.0, 1.0, 0.0], offset: 0.0 },
        ];
        let g = FacetGeometry::new(&s.xyz, &facets, &planes, None).unwrap();
        for i in 0..s.len() {
            assert!(
                (g.weights[i] - s.weights[i]).abs() <= 1e-14 * s.weights[i],
                "node {i}: {} vs {}",
                g.weights[i],
                s.weights[i]
            );
            assert_eq!(g.frames[i], s.frames[i], "node {i}");
        }
    }

    #[test]
    fn cylinder_patch_area_and_normals() {
        // A quarter cylinder of radius R and length L, nodes on it, facets its chords:
        // the weights sum to the polygonal area exactly, and interior normals are radial
        // (by symmetry of the two neighbouring chords); the exact area R (pi/2) L is
        // approached as 1 - (pi/(4m))^2/6 for m elements around.
        let (r, l) = (0.2, 0.5);
        for m in [8usize, 32] {
            let dth = std::f64::consts::FRAC_PI_2 / m as f64;
            let (xyz, facets) = quad_grid(m + 1, 5, |i, j| {
                let th = i as f64 * dth;
                [r * th.cos(), r * th.sin(), l * j as f64 / 4.0]
            });
            let planes = [
                Plane { normal: [0.0, 1.0, 0.0], offset: 0.0 },
                Plane { normal: [1.0, 0.0, 0.0], offset: 0.0 },
            ];
            let g = FacetGeometry::new(&xyz, &facets, &planes, None).unwrap();
            let area: f64 = g.weights.iter().sum();
            let polygon = m as f64 * 2.0 * r * (0.5 * dth).sin() * l;
            assert!(
                (area - polygon).abs() < 1e-14 * polygon,
                "m = {m}: {area} vs the polygon's {polygon}"
            );
            let exact = r * std::f64::consts::FRAC_PI_2 * l;
            assert!(
                (area / exact - 1.0).abs() < 1.01 * (dth * dth / 24.0),
                "m = {m}: {area} vs {exact}"
            );
            for (i, x) in xyz.iter().enumerate() {
                let radial = [x[0] / r, x[1] / r, 0.0];
                let nrm = g.frames[i][0];
                assert!(
                    (dot(nrm, radial) - 1.0).abs() < 1e-13,
                    "node {i}: normal {nrm:?} vs radial {radial:?}"
                );
                let f = g.frames[i];
                for a in 0..3 {
                    for b in 0..3 {
                        assert!((dot(f[a], f[b]) - (a == b) as u8 as f64).abs() < 1e-14);
                    }
                }
            }
        }
    }

    #[test]
    fn sphere_cap_triangles_with_symmetry_planes() {
        // An octant of a sphere's cap (radius R, z up to the pole), triangulated on a
        // polar grid: normals are radial to O(h^2), in the planes x = 0 and y = 0 exactly
        // at their nodes, and the area approaches 2 pi R^2 (1 - cos th0) / 4.
        let r = 0.3;
        let th0 = 0.6f64;
        let mut errs = vec![];
        for m in [6usize, 12, 24] {
            let mut xyz = vec![[0.0, 0.0, r]];
            for a in 1..=m {
                let th = th0 * a as f64 / m as f64;
                for b in 0..=a {
                    let ph = std::f64::consts::FRAC_PI_2 * b as f64 / a as f64;
                    xyz.push([r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()]);
                }
            }
            // Ring a starts at 1 + (a-1)(a+2)/2 and has a + 1 nodes.
            let start = |a: usize| if a == 0 { 0 } else { 1 + (a - 1) * (a + 2) / 2 };
            let mut facets = vec![];
            for a in 0..m {
                let (lo, hi) = (start(a), start(a + 1));
                // Ring a has a + 1 nodes (1 at the pole), ring a + 1 has a + 2.
                for b in 0..=a {
                    facets.push(Facet::Triangle([lo + b.min(a), hi + b, hi + b + 1]));
                    if b < a {
                        facets.push(Facet::Triangle([lo + b, hi + b + 1, lo + b + 1]));
                    }
                }
            }
            let planes = [
                Plane { normal: [1.0, 0.0, 0.0], offset: 0.0 },
                Plane { normal: [0.0, -2.0, 0.0], offset: 0.0 },
            ];
            let g = FacetGeometry::new(&xyz, &facets, &planes, None).unwrap();
            let mut worst: f64 = 0.0;
            for (i, x) in xyz.iter().enumerate() {
                let nrm = g.frames[i][0];
                worst = worst.max(1.0 - dot(nrm, x.map(|c| c / r)));
                if x[0].abs() < 1e-15 {
                    assert!(nrm[0].abs() < 1e-15, "node {i} on x = 0 has n {nrm:?}");
                }
                if x[1].abs() < 1e-15 {
                    assert!(nrm[1].abs() < 1e-15, "node {i} on y = 0 has n {nrm:?}");
                }
            }
            let area: f64 = g.weights.iter().sum();
            let exact = 2.0 * std::f64::consts::PI * r * r * (1.0 - th0.cos()) / 4.0;
            errs.push((worst, (area / exact - 1.0).abs()));
        }
        // Second order: halving h divides both errors by about 4 (at least 3).
        for w in errs.windows(2) {
            assert!(w[1].0 < w[0].0 / 3.0 && w[1].1 < w[0].1 / 3.0, "not second order: {errs:?}");
        }
        assert!(errs[2].0 < 1e-3 && errs[2].1 < 1e-3, "{errs:?}");
    }

    #[test]
    fn frames_on_a_dome_are_one_field() {
        // An elliptic dome over an off-centre grid (no symmetry): every node's t lies in
        // the plane of its normal and the surface's one direction (x by default, the axis
        // least aligned with the total area vector z), pointing along it; o = n x t is
        // then normal to it. The former rule (each node's least aligned axis) gave y at the
        // nodes where |n_x| > |n_y|.
        let (xyz, facets) = quad_grid(13, 11, |i, j| {
            let (x, y) = (0.01 * i as f64 - 0.047, 0.012 * j as f64 - 0.051);
            [x, y, -x * x / 0.4 - y * y / 0.25]
        });
        for (given, d) in [(None, [1.0, 0.0, 0.0]), (Some([0.0, 2.0, 0.0]), [0.0, 1.0, 0.0])] {
            let g = FacetGeometry::new(&xyz, &facets, &[], given).unwrap();
            assert_eq!(g.tangent, d);
            for (i, f) in g.frames.iter().enumerate() {
                assert!(dot(f[2], d).abs() < 1e-15, "node {i}: o {:?} not normal to {d:?}", f[2]);
                assert!(dot(f[1], d) > 0.85, "node {i}: t {:?} against {d:?}", f[1]);
                assert!(f[0][2] > 0.85, "node {i}: n {:?}", f[0]);
                for a in 0..3 {
                    for b in 0..3 {
                        assert!((dot(f[a], f[b]) - (a == b) as u8 as f64).abs() < 1e-14);
                    }
                }
                let o = cross(f[0], f[1]);
                assert!((0..3).all(|c| (o[c] - f[2][c]).abs() < 1e-15), "node {i}: left-handed");
            }
        }
    }

    #[test]
    fn facet_surfaces_refuse_bad_input() {
        let (xyz, facets) = quad_grid(3, 3, |i, j| [i as f64, j as f64, 0.0]);
        let key = |xyz: &[[f64; 3]], f: &[Facet], p: &[Plane]| {
            let e = FacetGeometry::new(xyz, f, p, None).unwrap_err();
            e.key().map(str::to_owned).unwrap_or_else(|| panic!("no key: {e}"))
        };
        assert_eq!(key(&xyz, &[Facet::Quad([0, 1, 4, 9])], &[]), "facets[0]");
        assert_eq!(key(&xyz, &[Facet::Triangle([0, 1, 1])], &[]), "facets[0]");
        assert_eq!(key(&xyz, &[Facet::Triangle([0, 1, 2])], &[]), "facets[0]");
        assert_eq!(key(&xyz, &facets[..1], &[]), "nodes[2]");
        let mut flipped = facets.clone();
        flipped[1] = Facet::Quad([2, 1, 4, 5]);
        assert!(key(&xyz, &flipped, &[]).starts_with("nodes["));
        let mut nan = xyz.clone();
        nan[3][1] = f64::NAN;
        assert_eq!(key(&nan, &facets, &[]), "nodes[3]");
        assert_eq!(key(&xyz, &facets, &[Plane { normal: [0.0; 3], offset: 0.0 }]), "symmetry[0]");
        // A flat patch with its normal across a symmetry plane through it has no normal.
        let across = [Plane { normal: [0.0, 0.0, 1.0], offset: 0.0 }];
        assert!(key(&xyz, &facets, &across).starts_with("nodes["));
        let tangent = |d: [f64; 3]| {
            let e = FacetGeometry::new(&xyz, &facets, &[], Some(d)).unwrap_err();
            (e.key().unwrap().to_owned(), e.to_string())
        };
        assert_eq!(tangent([0.0; 3]).0, "tangent");
        assert_eq!(tangent([f64::NAN, 0.0, 0.0]).0, "tangent");
        // A tangent direction along the normal cannot be projected: the first node is named.
        let (k, message) = tangent([0.05, 0.0, 1.0]);
        assert_eq!(k, "nodes[0]", "{message}");
        assert!(message.contains("5.7 degrees"), "{message}");
        assert!(FacetGeometry::new(&xyz, &facets, &[], Some([0.2, 0.0, 1.0])).is_ok());
    }
}
