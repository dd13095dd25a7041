//! A bounding volume hierarchy over triangles, built with the surface area heuristic over 12
//! bins per axis, and ray–triangle intersection.
//!
//! Intersection is Möller–Trumbore in `f32`, with the hit point recomputed from the
//! barycentrics and the next ray started from it offset along the geometric normal by an
//! amount that scales with the point's magnitude, so a surface never hits itself ("acne").

use glam::{Vec3, Vec3A};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3A,
    /// Upper corner.
    pub max: Vec3A,
}

impl Aabb {
    /// The empty box.
    pub const EMPTY: Aabb = Aabb {
        min: Vec3A::splat(f32::INFINITY),
        max: Vec3A::splat(f32::NEG_INFINITY),
    };

    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    fn union(a: Aabb, b: Aabb) -> Aabb {
        Aabb {
            min: a.min.min(b.min),
            max: a.max.max(b.max),
        }
    }

    fn area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Slab test: the entry distance if the ray meets the box before `t_max`.
    #[inline]
    fn hit(&self, o: Vec3A, inv_d: Vec3A, t_max: f32) -> Option<f32> {
        let t0 = (self.min - o) * inv_d;
        let t1 = (self.max - o) * inv_d;
        let tmin = t0.min(t1).max_element().max(0.0);
        let tmax = t0.max(t1).min_element().min(t_max);
        (tmin <= tmax).then_some(tmin)
    }
}

/// A triangle as the BVH stores it.
#[derive(Clone, Copy, Debug)]
pub struct Tri {
    /// First vertex.
    pub a: Vec3A,
    /// `b − a`.
    pub e1: Vec3A,
    /// `c − a`.
    pub e2: Vec3A,
    /// The object it belongs to.
    pub object: u32,
    /// Its index in that object's mesh.
    pub index: u32,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// Leaf: first triangle; inner: right child (the left child follows the node).
    offset: u32,
    /// Triangles in a leaf; 0 for an inner node.
    count: u32,
}

/// A ray hit: distance, triangle and barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriHit {
    /// Distance along the ray.
    pub t: f32,
    /// The triangle's object.
    pub object: u32,
    /// The triangle in that object.
    pub index: u32,
    /// Barycentric weight of the second vertex.
    pub b1: f32,
    /// Barycentric weight of the third vertex.
    pub b2: f32,
}

/// The hierarchy.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    tris: Vec<Tri>,
}

const BINS: usize = 12;
const LEAF: usize = 4;

impl Bvh {
    /// Build over `tris`.
    pub fn new(mut tris: Vec<Tri>) -> Bvh {
        let mut nodes = Vec::with_capacity(2 * tris.len().max(1));
        if tris.is_empty() {
            nodes.push(Node {
                bounds: Aabb::EMPTY,
                offset: 0,
                count: 0,
            });
            return Bvh { nodes, tris };
        }
        let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
        let centroids: Vec<Vec3A> = bounds.iter().map(|b| 0.5 * (b.min + b.max)).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        build(&mut nodes, &mut order, &bounds, &centroids, 0, tris.len());
        let sorted: Vec<Tri> = order.iter().map(|&k| tris[k as usize]).collect();
        tris = sorted;
        Bvh { nodes, tris }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The closest hit along `o + t d`, `t ∈ (0, t_max)`.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        let (o, d) = (Vec3A::from(o), Vec3A::from(d));
        let inv_d = d.recip();
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        // Each entry: a node and the distance at which the ray enters its box, so a node
        // whose box starts beyond the best hit so far is skipped without another test.
        let mut stack = [(0u32, 0.0f32); 64];
        stack[0] = (0, self.nodes[0].bounds.hit(o, inv_d, t_best)?);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (here, t_enter) = stack[sp];
            if t_enter > t_best {
                continue;
            }
            let node = &self.nodes[here as usize];
            if node.count > 0 {
                let first = node.offset as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    if let Some((t, b1, b2)) = intersect_tri(tri, o, d, t_best) {
                        t_best = t;
                        best = Some(TriHit {
                            t,
                            object: tri.object,
                            index: tri.index,
                            b1,
                            b2,
                        });
                    }
                }
            } else if sp + 2 <= stack.len() {
                let (left, right) = (here + 1, node.offset);
                let tl = self.nodes[left as usize].bounds.hit(o, inv_d, t_best);
                let tr = self.nodes[right as usize].bounds.hit(o, inv_d, t_best);
                // Push the farther first, so the nearer is visited next.
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b {
                            ((left, a), (right, b))
                        } else {
                            ((right, b), (left, a))
                        };
                        stack[sp] = far;
                        stack[sp + 1] = near;
                        sp += 2;
                    }
                    (Some(a), None) => {
                        stack[sp] = (left, a);
                        sp += 1;
                    }
                    (None, Some(b)) => {
                        stack[sp] = (right, b);
                        sp += 1;
                    }
                    (None, None) => {}
                }
            }
        }
        best
    }
}

impl Bvh {
    /// Every hit along `o + t d`, `t ∈ (0, t_max)`, in no particular order, until `visit`
    /// returns false. Returns whether it was stopped.
    pub fn for_each_hit(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        visit: &mut dyn FnMut(&TriHit) -> bool,
    ) -> bool {
        let (o, d) = (Vec3A::from(o), Vec3A::from(d));
        let inv_d = d.recip();
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        if self.nodes[0].bounds.hit(o, inv_d, t_max).is_some() {
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let here = stack[sp];
            let node = &self.nodes[here as usize];
            if node.count > 0 {
                let first = node.offset as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    if let Some((t, b1, b2)) = intersect_tri(tri, o, d, t_max) {
                        let hit = TriHit {
                            t,
                            object: tri.object,
                            index: tri.index,
                            b1,
                            b2,
                        };
                        if !visit(&hit) {
                            return true;
                        }
                    }
                }
            } else if sp + 2 <= stack.len() {
                for child in [here + 1, node.offset] {
                    if self.nodes[child as usize]
                        .bounds
                        .hit(o, inv_d, t_max)
                        .is_some()
                    {
                        stack[sp] = child;
                        sp += 1;
                    }
                }
            }
        }
        false
    }
}

fn tri_bounds(t: &Tri) -> Aabb {
    let mut b = Aabb::EMPTY;
    b.grow(t.a);
    b.grow(t.a + t.e1);
    b.grow(t.a + t.e2);
    b
}

fn build(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    bounds: &[Aabb],
    centroids: &[Vec3A],
    start: usize,
    end: usize,
) -> usize {
    let here = nodes.len();
    let mut bb = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for &k in &order[start..end] {
        bb = Aabb::union(bb, bounds[k as usize]);
        cb.grow(centroids[k as usize]);
    }
    nodes.push(Node {
        bounds: bb,
        offset: start as u32,
        count: (end - start) as u32,
    });
    let n = end - start;
    if n <= LEAF {
        return here;
    }
    // Binned SAH over the axis of largest centroid extent, then the others if that fails.
    let extent = cb.max - cb.min;
    let mut best = (f32::INFINITY, 0usize, 0usize); // cost, axis, split bin
    // Large nodes try every axis; small ones only their widest, where the best split nearly
    // always is (a third of the build time for a few per cent of traversal at most).
    let widest = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    for axis in 0..3 {
        if extent[axis] <= 0.0 || (n < 256 && axis != widest) {
            continue;
        }
        let mut bins = [(Aabb::EMPTY, 0usize); BINS];
        let scale = BINS as f32 / extent[axis];
        for &k in &order[start..end] {
            let c = centroids[k as usize][axis];
            let b = (((c - cb.min[axis]) * scale) as usize).min(BINS - 1);
            bins[b].0 = Aabb::union(bins[b].0, bounds[k as usize]);
            bins[b].1 += 1;
        }
        let mut right_area = [0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = Aabb::union(acc, bins[b].0);
            cnt += bins[b].1;
            right_area[b] = acc.area();
            right_count[b] = cnt;
        }
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
            acc = Aabb::union(acc, bins[b].0);
            cnt += bins[b].1;
            if cnt == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = acc.area() * cnt as f32 + right_area[b + 1] * right_count[b + 1] as f32;
            if cost < best.0 {
                best = (cost, axis, b + 1);
            }
        }
    }
    let leaf_cost = bb.area() * n as f32;
    if !best.0.is_finite() {
        // All centroids coincide: no bin split exists. Small: a leaf; large: halves.
        if n <= 16 {
            return here;
        }
        let right = finish(nodes, order, bounds, centroids, start, start + n / 2, end);
        nodes[here].offset = right;
        nodes[here].count = 0;
        return here;
    }
    if best.0 >= leaf_cost && n <= 16 {
        return here;
    }
    let (axis, split) = (best.1, best.2);
    let scale = BINS as f32 / extent[axis];
    let slice = &mut order[start..end];
    let mut i = 0;
    for j in 0..slice.len() {
        let c = centroids[slice[j] as usize][axis];
        let b = (((c - cb.min[axis]) * scale) as usize).min(BINS - 1);
        if b < split {
            slice.swap(i, j);
            i += 1;
        }
    }
    let mid = start + i.clamp(1, n - 1);
    let right = finish(nodes, order, bounds, centroids, start, mid, end);
    nodes[here].offset = right;
    nodes[here].count = 0;
    here
}

/// Build both children of a split; returns the right child's index.
fn finish(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    bounds: &[Aabb],
    centroids: &[Vec3A],
    start: usize,
    mid: usize,
    end: usize,
) -> u32 {
    build(nodes, order, bounds, centroids, start, mid);
    build(nodes, order, bounds, centroids, mid, end) as u32
}

/// Möller–Trumbore; `(t, b1, b2)` for a hit in `(ε, t_max)`.
#[inline]
fn intersect_tri(t: &Tri, o: Vec3A, d: Vec3A, t_max: f32) -> Option<(f32, f32, f32)> {
    let p = d.cross(t.e2);
    let det = t.e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - t.a;
    let b1 = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let q = s.cross(t.e1);
    let b2 = d.dot(q) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let dist = t.e2.dot(q) * inv;
    (dist > 1e-7 && dist < t_max).then_some((dist, b1, b2))
}

/// Where a ray leaving `p` (on a surface of geometric normal `ng`) towards `d` should start,
/// so that it does not hit the surface it leaves.
#[inline]
pub fn offset_origin(p: Vec3, ng: Vec3, d: Vec3) -> Vec3 {
    let eps = 1e-4 * (1.0 + p.abs().max_element());
    if d.dot(ng) >= 0.0 {
        p + ng * eps
    } else {
        p - ng * eps
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(a: [f32; 3], b: [f32; 3], c: [f32; 3], index: u32) -> Tri {
        let (a, b, c) = (Vec3A::from(a), Vec3A::from(b), Vec3A::from(c));
        Tri {
            a,
            e1: b - a,
            e2: c - a,
            object: 0,
            index,
        }
    }

    #[test]
    fn finds_the_closest_of_many_against_brute_force() {
        // A deterministic cloud of small triangles.
        let mut state = 1u32;
        let mut r = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let tris: Vec<Tri> = (0..3000)
            .map(|k| {
                let c = [r() * 10.0, r() * 10.0, r() * 10.0];
                let j = |c: f32, r: f32| c + (r - 0.5) * 0.6;
                tri(
                    [j(c[0], r()), j(c[1], r()), j(c[2], r())],
                    [j(c[0], r()), j(c[1], r()), j(c[2], r())],
                    [j(c[0], r()), j(c[1], r()), j(c[2], r())],
                    k,
                )
            })
            .collect();
        let bvh = Bvh::new(tris.clone());
        for _ in 0..500 {
            let o = Vec3::new(r() * 12.0 - 1.0, r() * 12.0 - 1.0, -2.0);
            let d = Vec3::new(r() - 0.5, r() - 0.5, 1.0).normalize();
            let fast = bvh.intersect(o, d, f32::INFINITY);
            let slow = tris
                .iter()
                .filter_map(|t| {
                    intersect_tri(t, o.into(), d.into(), f32::INFINITY).map(|h| (h.0, t.index))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(fast.map(|h| h.index), slow.map(|h| h.1));
        }
    }

    #[test]
    fn no_self_intersection_after_offset() {
        let t = tri([0.0, 0.0, 100.0], [1.0, 0.0, 100.0], [0.0, 1.0, 100.0], 0);
        let bvh = Bvh::new(vec![t]);
        let hit = bvh
            .intersect(Vec3::new(0.2, 0.2, 99.0), Vec3::Z, f32::INFINITY)
            .unwrap();
        let p = Vec3::new(0.2, 0.2, 99.0) + Vec3::Z * hit.t;
        for d in [
            Vec3::new(0.3, 0.1, 1.0).normalize(),
            Vec3::new(0.0, 0.5, -1.0).normalize(),
        ] {
            let o = offset_origin(p, Vec3::Z, d);
            assert!(bvh.intersect(o, d, f32::INFINITY).is_none());
        }
    }
}
