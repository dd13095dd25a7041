//! A bounding volume hierarchy over triangles, built with the surface area heuristic over 12
//! bins per axis, and ray–triangle intersection.
//!
//! Subtrees of 4096 triangles or more build their two halves on two threads (rayon).
//! The binary tree the build makes is collapsed into a 4-wide one for traversal: each node
//! holds its four children's boxes side by side (structure of arrays), so that one slab test
//! of four boxes compiles to a few vector instructions and a ray visits half as many nodes.
//! The collapse opens, at each node, the child with the largest surface area until there are
//! four. Eight lanes (`WIDTH`) made the bench's 50,000-triangle drape 5–10 % slower: a node's
//! leaf lanes are tested as soon as they are entered, nearest or not, and eight lanes hold
//! more of them.
//!
//! Traversal is compiled twice, for the baseline and for AVX2 (with its three-operand
//! encodings and wider moves), and the processor picks at run time: 9 % fewer instructions
//! per drape ray.
//!
//! A leaf's triangles lie side by side in packets of four (structure of arrays), so a ray
//! tests a leaf of up to four at once in a few vector instructions, with the very arithmetic
//! of the one-triangle test (the same hits, bit for bit). Leaves are packed in tree order, a
//! leaf of four or fewer never straddling two packets; the padding costs about a fifth of the
//! lanes.
//!
//! Rays that leave one point in nearly one direction (a pixel's camera rays) can be traced as a
//! bundle of up to [`BUNDLE`] (`Bvh::intersect_bundle`): the bundle visits a node when any of
//! its rays enters it, each box and each triangle is tested against all its rays at once
//! (lane by lane, eight to an AVX2 register), and what depends on the triangle and the origin
//! alone (`o − a` and `(o − a) × e1`) is worked out once for the bundle. Each ray's hit is the
//! one it finds alone, bit for bit (the same operations on the same numbers; only between
//! two triangles at exactly the same distance may the other be kept). Camera rays in bundles
//! of a pixel's eight take 439 instructions a ray on the bench's 50,000-triangle drape,
//! against 900 alone (where each visits 6.4 nodes and 1.1 leaf packets), and 153 against 340
//! on the close-up (callgrind, 180 × 144 at 8 spp); they took the drape to 0.89 of its time
//! (alternating runs at 16 spp). `cargo bench -p drawloom-render --bench bvh` times bundles
//! against the same rays one by one. Without AVX2 a bundle is traced ray by ray.
//!
//! Intersection is Möller–Trumbore in `f32`, with the hit point recomputed from the
//! barycentrics and the next ray started from it offset along the geometric normal by an
//! amount that scales with the point's magnitude, so a surface never hits itself ("acne").

use glam::{Vec3, Vec3A, Vec4};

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

/// Four triangles side by side, `[axis][lane]`: what a leaf's rays test at once. An empty
/// lane has zero edges, which no ray meets.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct TriPacket {
    a: [[f32; 4]; 3],
    e1: [[f32; 4]; 3],
    e2: [[f32; 4]; 3],
    object: [u32; 4],
    index: [u32; 4],
}

/// The hits of one ray on a packet: a bit mask of the lanes hit, and per lane the distance
/// and the barycentrics.
struct PacketHits {
    mask: u32,
    t: [f32; 4],
    b1: [f32; 4],
    b2: [f32; 4],
}

impl TriPacket {
    const EMPTY: TriPacket = TriPacket {
        a: [[0.0; 4]; 3],
        e1: [[0.0; 4]; 3],
        e2: [[0.0; 4]; 3],
        object: [0; 4],
        index: [0; 4],
    };

    fn set(&mut self, lane: usize, t: &Tri) {
        for axis in 0..3 {
            self.a[axis][lane] = t.a[axis];
            self.e1[axis][lane] = t.e1[axis];
            self.e2[axis][lane] = t.e2[axis];
        }
        self.object[lane] = t.object;
        self.index[lane] = t.index;
    }

    /// [`intersect_tri`] in the lanes of `lanes`, all four at once: the same operations in
    /// the same order (a dot product adds `x` and `y` first, as glam's does), so the same
    /// hits.
    #[inline(always)]
    fn intersect(&self, o: &[f32; 3], d: &[f32; 3], t_max: f32, lanes: u32) -> PacketHits {
        let v = |x: &[f32; 4]| Vec4::from_array(*x);
        let (ax, ay, az) = (v(&self.a[0]), v(&self.a[1]), v(&self.a[2]));
        let (e1x, e1y, e1z) = (v(&self.e1[0]), v(&self.e1[1]), v(&self.e1[2]));
        let (e2x, e2y, e2z) = (v(&self.e2[0]), v(&self.e2[1]), v(&self.e2[2]));
        let [dx, dy, dz] = d.map(Vec4::splat);
        let [ox, oy, oz] = o.map(Vec4::splat);
        let (px, py, pz) = (
            dy * e2z - dz * e2y,
            dz * e2x - dx * e2z,
            dx * e2y - dy * e2x,
        );
        let det = e1x * px + e1y * py + e1z * pz;
        let inv = Vec4::ONE / det;
        let (sx, sy, sz) = (ox - ax, oy - ay, oz - az);
        let b1 = (sx * px + sy * py + sz * pz) * inv;
        let (qx, qy, qz) = (
            sy * e1z - sz * e1y,
            sz * e1x - sx * e1z,
            sx * e1y - sy * e1x,
        );
        let b2 = (dx * qx + dy * qy + dz * qz) * inv;
        let t = (e2x * qx + e2y * qy + e2z * qz) * inv;
        // What `intersect_tri` rejects, NaNs included: a comparison with a NaN is false, so
        // each test is written the way round that rejects it where the single test does.
        let flat = det.abs().cmplt(Vec4::splat(1e-12));
        let b1_in = b1.cmpge(Vec4::ZERO) & b1.cmple(Vec4::ONE);
        let b2_out = b2.cmplt(Vec4::ZERO) | (b1 + b2).cmpgt(Vec4::ONE);
        let t_in = t.cmpgt(Vec4::splat(1e-7)) & t.cmplt(Vec4::splat(t_max));
        let mask = b1_in.bitmask() & t_in.bitmask() & !flat.bitmask() & !b2_out.bitmask();
        PacketHits {
            mask: mask & lanes,
            t: t.to_array(),
            b1: b1.to_array(),
            b2: b2.to_array(),
        }
    }

    fn hit(&self, lane: usize, hits: &PacketHits) -> TriHit {
        TriHit {
            t: hits.t[lane],
            object: self.object[lane],
            index: self.index[lane],
            b1: hits.b1[lane],
            b2: hits.b2[lane],
        }
    }
}

/// The indices of the set bits of `mask`, lowest first: the lanes a mask selects.
#[inline(always)]
fn set_bits(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let lane = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            lane
        })
    })
}

/// The packets and lane masks that hold the `count` triangles from global lane `first` on.
#[inline(always)]
fn leaf_packets(first: usize, count: usize) -> impl Iterator<Item = (usize, u32)> {
    let end = first + count;
    (first / 4..end.div_ceil(4)).map(move |p| {
        let lo = first.max(4 * p) - 4 * p;
        let hi = end.min(4 * p + 4) - 4 * p;
        (p, (0b1111 >> (4 - (hi - lo))) << lo)
    })
}

/// Push onto `stack` (its top at `sp`; the new top is returned) the children of `node` in the
/// lanes `inner`, two or more, each with the distance `t[lane]` at which the ray (or the
/// bundle's nearest ray) enters it, those entered before `reach`: farthest first, so that
/// the nearest is visited next.
#[inline(always)]
fn push_ordered(
    stack: &mut [(u32, f32)],
    mut sp: usize,
    node: &WideNode,
    inner: u32,
    t: &[f32; WIDTH],
    reach: f32,
) -> usize {
    let mut order: [(f32, u32); WIDTH] = [(f32::INFINITY, 0); WIDTH];
    let mut n = 0;
    for lane in set_bits(inner) {
        order[n] = (t[lane], node.child[lane]);
        n += 1;
    }
    // Farthest first: an insertion sort of at most WIDTH.
    for i in 1..n {
        let mut j = i;
        while j > 0 && order[j - 1].0 < order[j].0 {
            order.swap(j - 1, j);
            j -= 1;
        }
    }
    for &(t_in, child) in &order[..n] {
        if t_in <= reach && sp < stack.len() {
            stack[sp] = (child, t_in);
            sp += 1;
        }
    }
    sp
}

/// Children per node of the traversal tree.
const WIDTH: usize = 4;

/// A node of the wide tree: its children's boxes, lane by lane (empty lanes hold an empty
/// box, which no ray meets), and which lanes are leaves and which inner nodes, as bit masks,
/// so that a visit picks its leaves and its children out of the lanes the ray meets without a
/// branch per lane.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct WideNode {
    /// `[corner][axis][lane]`: the lower corners, then the upper.
    planes: [[[f32; WIDTH]; 3]; 2],
    /// Per lane: the child node (inner) or the leaf's first lane among the packets (leaf).
    child: [u32; WIDTH],
    /// Per lane: triangles in a leaf (at most [`MAX_LEAF`]), 0 for an inner child or an empty
    /// lane.
    count: [u8; WIDTH],
    /// Bit `lane`: the lane is a leaf.
    leaves: u8,
    /// Bit `lane`: the lane is an inner node.
    inner: u8,
}

const _: () = assert!(WIDTH <= u8::BITS as usize);

impl WideNode {
    const EMPTY: WideNode = WideNode {
        planes: [[[f32::INFINITY; WIDTH]; 3], [[f32::NEG_INFINITY; WIDTH]; 3]],
        child: [u32::MAX; WIDTH],
        count: [0; WIDTH],
        leaves: 0,
        inner: 0,
    };

    /// The planes a ray meets first and last on `axis`, lane by lane: the lower corners then
    /// the upper where it runs up the axis (`negative` false), the other way round where it
    /// runs down. The sign indexes the two, where choosing them took a comparison and two
    /// selects an axis at every node.
    #[inline(always)]
    fn slabs(&self, axis: usize, negative: bool) -> (&[f32; WIDTH], &[f32; WIDTH]) {
        let first = usize::from(negative);
        (&self.planes[first][axis], &self.planes[first ^ 1][axis])
    }

    /// The entry distance of the ray into each lane's box, and a bit mask of the lanes it
    /// enters before `t_max`. Written lane by lane without branches, for the compiler to
    /// vectorise; the ray's signs pick each axis's near and far planes, so no lane needs the
    /// two ordered.
    #[inline(always)]
    fn hit(&self, ray: &BoxRay, t_max: f32) -> ([f32; WIDTH], u32) {
        let mut near = [0.0f32; WIDTH];
        let mut far = [t_max; WIDTH];
        for axis in 0..3 {
            let (first, second) = self.slabs(axis, ray.negative[axis]);
            let (o, inv_d) = (ray.o[axis], ray.inv_d[axis]);
            for lane in 0..WIDTH {
                let t0 = (first[lane] - o) * inv_d;
                let t1 = (second[lane] - o) * inv_d;
                near[lane] = if t0 > near[lane] { t0 } else { near[lane] };
                far[lane] = if t1 < far[lane] { t1 } else { far[lane] };
            }
        }
        let mut mask = 0;
        for lane in 0..WIDTH {
            mask |= u32::from(near[lane] <= far[lane]) << lane;
        }
        (near, mask)
    }
}

/// A ray as the box tests take it: its origin, its inverse direction and the signs of its
/// direction.
struct BoxRay {
    o: [f32; 3],
    d: [f32; 3],
    inv_d: [f32; 3],
    negative: [bool; 3],
}

impl BoxRay {
    fn new(o: Vec3, d: Vec3) -> BoxRay {
        let inv_d = safe_inverse(d.into());
        BoxRay {
            o: o.to_array(),
            d: d.to_array(),
            inv_d,
            negative: negative(inv_d),
        }
    }
}

/// The most rays [`Bvh::intersect_bundle`] traces together: eight lanes of an AVX2 register.
pub const BUNDLE: usize = 8;

/// Rays whose directions share their signs, lane by lane: what a bundle's box and triangle
/// tests take. The camera bundle's rays share lane 0's origin.
#[cfg(target_arch = "x86_64")]
struct BundleRays {
    o: [[f32; BUNDLE]; 3],
    d: [[f32; BUNDLE]; 3],
    inv_d: [[f32; BUNDLE]; 3],
    negative: [bool; 3],
    /// Where each ray's search ends: −∞ for a lane past the bundle's rays, which so never
    /// meets anything.
    t_max: [f32; BUNDLE],
}

#[cfg(target_arch = "x86_64")]
impl BundleRays {
    /// No rays: every lane's search ends before it starts.
    const EMPTY: BundleRays = BundleRays {
        o: [[0.0; BUNDLE]; 3],
        d: [[0.0; BUNDLE]; 3],
        inv_d: [[0.0; BUNDLE]; 3],
        negative: [false; 3],
        t_max: [f32::NEG_INFINITY; BUNDLE],
    };

    /// Set the lanes to rays `ray(0..n)`, `(o, d, t_max)` each, up to [`BUNDLE`]; whether
    /// their directions share their signs on every axis (the box tests take each axis's
    /// planes in one order), which a bundle needs. Filled in place, where the bundle made
    /// and handed back in an `Option` was two copies of its 324 bytes a bundle.
    #[inline(always)]
    fn fill(&mut self, n: usize, ray: impl Fn(usize) -> (Vec3, Vec3, f32)) -> bool {
        let mut shared = true;
        for r in 0..n.min(BUNDLE) {
            let (o, d, t_max) = ray(r);
            let inv_d = safe_inverse(d.into());
            let negative = negative(inv_d);
            if r == 0 {
                self.negative = negative;
            }
            shared &= negative == self.negative;
            for axis in 0..3 {
                self.o[axis][r] = o[axis];
                self.d[axis][r] = d[axis];
                self.inv_d[axis][r] = inv_d[axis];
            }
            self.t_max[r] = t_max;
        }
        shared
    }
}

/// `1/d`, kept finite: a zero component becomes a huge one of the same sign, so the slab
/// test never meets `0 · ∞`. The three components at once (a division and a select), the
/// same bits as each alone: what three divisions behind three branches took 38 instructions
/// a close-up sample for.
#[inline]
fn safe_inverse(d: Vec3A) -> [f32; 3] {
    let tiny = d.abs().cmplt(Vec3A::splat(1e-30));
    Vec3A::select(tiny, Vec3A::splat(1e30).copysign(d), Vec3A::ONE / d).to_array()
}

/// Whether each component of `inv_d` is below zero.
#[inline]
fn negative(inv_d: [f32; 3]) -> [bool; 3] {
    let m = Vec3A::from_array(inv_d).cmplt(Vec3A::ZERO).bitmask();
    [m & 1 != 0, m & 2 != 0, m & 4 != 0]
}

/// `body` with `stack` a traversal stack of at least `need` entries, filled with `zero`: on
/// the machine stack, sized to the tree (clearing a big one costs a small scene more than
/// its traversal), and on the heap only for a very deep tree. A macro, not a function taking
/// a closure: through the closure a sample of the close-up bench took 3 % more instructions.
macro_rules! on_stack {
    ($need:expr, $zero:expr, |$stack:ident| $body:expr) => {{
        let need = $need;
        if need <= 16 {
            let $stack = &mut [$zero; 16];
            $body
        } else if need <= 32 {
            let $stack = &mut [$zero; 32];
            $body
        } else if need <= 64 {
            let $stack = &mut [$zero; 64];
            $body
        } else if need <= 160 {
            let $stack = &mut [$zero; 160];
            $body
        } else {
            let $stack = &mut vec![$zero; need][..];
            $body
        }
    }};
}

/// The hierarchy.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// Traversal stack entries a ray can need: `(WIDTH − 1) × depth + 1` (each node visited
    /// takes one entry and gives back at most `WIDTH`).
    stack_need: usize,
    nodes: Vec<WideNode>,
    packets: Vec<TriPacket>,
    triangles: usize,
}

/// Put `items` in the order `order` gives (`items[i]` becomes the old `items[order[i]]`),
/// without a second copy; `order` is used up.
fn permute_in_place<T: Copy>(items: &mut [T], order: &mut [u32]) {
    const DONE: u32 = u32::MAX;
    for start in 0..items.len() {
        if order[start] == DONE {
            continue;
        }
        let first = items[start];
        let mut j = start;
        loop {
            let k = order[j] as usize;
            order[j] = DONE;
            if k == start {
                items[j] = first;
                break;
            }
            items[j] = items[k];
            j = k;
        }
    }
}

const BINS: usize = 12;
const LEAF: usize = 4;
/// The most triangles a leaf holds: a node that no split improves stays a leaf up to this
/// size (a node's lane counts them in a byte).
const MAX_LEAF: usize = 16;
const _: () = assert!(MAX_LEAF <= u8::MAX as usize);

impl Bvh {
    /// Build over `tris`.
    pub fn new(mut tris: Vec<Tri>) -> Bvh {
        let mut nodes = Vec::with_capacity(2 * tris.len().max(1));
        if tris.is_empty() {
            return Bvh {
                stack_need: 1,
                nodes: vec![WideNode::EMPTY],
                packets: Vec::new(),
                triangles: 0,
            };
        }
        let bounds: Vec<Aabb> = tris.iter().map(tri_bounds).collect();
        let centroids: Vec<Vec3A> = bounds.iter().map(|b| 0.5 * (b.min + b.max)).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        build(&mut nodes, &mut order, 0, &bounds, &centroids);
        // Memory matters at the triangle cap: the build's arrays go before the triangles are
        // put in leaf order, in place, one permutation cycle at a time (no second copy).
        drop(bounds);
        drop(centroids);
        permute_in_place(&mut tris, &mut order);
        let mut wide = Vec::with_capacity(nodes.len() / 2 + 1);
        let (_, depth) = collapse(&nodes, 0, &mut wide);
        drop(nodes);
        let packets = pack(&mut wide, &tris);
        Bvh {
            stack_need: (WIDTH - 1) * depth + 1,
            nodes: wide,
            packets,
            triangles: tris.len(),
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.triangles
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.triangles == 0
    }

    /// The bytes its nodes and triangle packets take.
    pub fn bytes(&self) -> usize {
        self.nodes.len() * size_of::<WideNode>() + self.packets.len() * size_of::<TriPacket>()
    }

    /// The packets, each with the lanes it holds, of the leaf in lane `lane` of `node`.
    #[inline(always)]
    fn leaf(&self, node: &WideNode, lane: usize) -> impl Iterator<Item = (&TriPacket, u32)> {
        let count = usize::from(node.count[lane]);
        leaf_packets(node.child[lane] as usize, count).map(|(k, lanes)| (&self.packets[k], lanes))
    }

    /// The closest hit along `o + t d`, `t ∈ (0, t_max)`.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { self.intersect_avx2(o, d, t_max) };
        }
        self.intersect_any_stack(o, d, t_max)
    }

    /// [`Bvh::intersect`] compiled for AVX2 (its three-operand encodings and wider moves).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn intersect_avx2(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        self.intersect_any_stack(o, d, t_max)
    }

    #[inline(always)]
    fn intersect_any_stack(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<TriHit> {
        on_stack!(self.stack_need, (0, 0.0), |stack| self
            .intersect_in(stack, o, d, t_max))
    }

    /// [`Bvh::intersect`] with `stack` (at least `stack_need` entries) to work in.
    #[inline(always)]
    fn intersect_in(
        &self,
        stack: &mut [(u32, f32)],
        o: Vec3,
        d: Vec3,
        t_max: f32,
    ) -> Option<TriHit> {
        let ray = BoxRay::new(o, d);
        let mut best: Option<TriHit> = None;
        let mut t_best = t_max;
        // Each entry: a node and the distance at which the ray enters its box, so a node
        // whose box starts beyond the best hit so far is skipped without another test.
        stack[0] = (0, 0.0);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (here, t_enter) = stack[sp];
            if t_enter > t_best {
                continue;
            }
            let node = &self.nodes[here as usize];
            let (t, mask) = node.hit(&ray, t_best);
            // Leaves first (they may shorten the ray), then the inner children, pushed
            // farthest first so that the nearest is visited next.
            for lane in set_bits(mask & u32::from(node.leaves)) {
                for (packet, lanes) in self.leaf(node, lane) {
                    let hits = packet.intersect(&ray.o, &ray.d, t_best, lanes);
                    // The nearest, the first of equals: what testing one by one finds.
                    for l in set_bits(hits.mask) {
                        if hits.t[l] < t_best {
                            t_best = hits.t[l];
                            best = Some(packet.hit(l, &hits));
                        }
                    }
                }
            }
            let inner = mask & u32::from(node.inner);
            if inner == 0 {
                continue;
            }
            if inner.is_power_of_two() {
                // One child, the common case: no order to find.
                let lane = inner.trailing_zeros() as usize;
                if t[lane] <= t_best && sp < stack.len() {
                    stack[sp] = (node.child[lane], t[lane]);
                    sp += 1;
                }
                continue;
            }
            sp = push_ordered(stack, sp, node, inner, &t, t_best);
        }
        best
    }

    /// The closest hit of each ray `o + t dirs[k]`, `t ∈ (0, t_max)`, for up to [`BUNDLE`]
    /// rays from one origin (more is a caller's error): each what [`Bvh::intersect`] finds
    /// for it, traced together with AVX2 where the processor has it and the directions share
    /// their signs on every axis, one by one otherwise.
    pub fn intersect_bundle(&self, o: Vec3, dirs: &[Vec3], t_max: f32) -> [Option<TriHit>; BUNDLE] {
        assert!(dirs.len() <= BUNDLE, "a bundle holds at most {BUNDLE} rays");
        #[cfg(target_arch = "x86_64")]
        if dirs.len() > 1 && std::arch::is_x86_feature_detected!("avx2") {
            let mut rays = BundleRays::EMPTY;
            if rays.fill(dirs.len(), |r| (o, dirs[r], t_max)) {
                // SAFETY: the processor has AVX2, checked just above.
                return unsafe { self.intersect_bundle_avx2(&rays) };
            }
        }
        let mut out = [None; BUNDLE];
        for (hit, &d) in out.iter_mut().zip(dirs) {
            *hit = self.intersect(o, d, t_max);
        }
        out
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn intersect_bundle_avx2(&self, rays: &BundleRays) -> [Option<TriHit>; BUNDLE] {
        on_stack!(self.stack_need, (0, 0.0), |stack| bundle::walk(
            self, stack, rays
        ))
    }

    /// [`Bvh::for_each_hit`] for up to [`BUNDLE`] segments `(o, d, t_max)` at once (a
    /// pixel's shadow rays to one lamp): `visit(k, hit)` is given every hit of segment `k`, in
    /// no particular order, until it returns false for that segment. Traced together with
    /// AVX2 where the processor has it and the directions share their signs on every axis,
    /// one by one otherwise; each segment's hits are those it finds alone, bit for bit.
    pub fn for_each_hit_bundle(
        &self,
        segments: &[(Vec3, Vec3, f32)],
        visit: &mut dyn FnMut(usize, &TriHit) -> bool,
    ) {
        assert!(
            segments.len() <= BUNDLE,
            "a bundle holds at most {BUNDLE} rays"
        );
        #[cfg(target_arch = "x86_64")]
        if segments.len() > 1 && std::arch::is_x86_feature_detected!("avx2") {
            let mut rays = BundleRays::EMPTY;
            if rays.fill(segments.len(), |r| segments[r]) {
                // SAFETY: the processor has AVX2, checked just above.
                unsafe { self.for_each_hit_bundle_avx2(&rays, segments.len(), visit) };
                return;
            }
        }
        for (k, &(o, d, t_max)) in segments.iter().enumerate() {
            self.for_each_hit(o, d, t_max, &mut |h| visit(k, h));
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn for_each_hit_bundle_avx2(
        &self,
        rays: &BundleRays,
        n: usize,
        visit: &mut dyn FnMut(usize, &TriHit) -> bool,
    ) {
        on_stack!(self.stack_need, 0, |stack| bundle::each_hit(
            self, stack, rays, n, visit
        ))
    }

    /// Every hit along `o + t d`, `t ∈ (0, t_max)`, in no particular order, until `visit`
    /// returns false. Returns whether it was stopped.
    pub fn for_each_hit(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        visit: &mut dyn FnMut(&TriHit) -> bool,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked just above.
            return unsafe { self.for_each_hit_avx2(o, d, t_max, visit) };
        }
        self.for_each_hit_any_stack(o, d, t_max, visit)
    }

    /// [`Bvh::for_each_hit`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn for_each_hit_avx2(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        visit: &mut dyn FnMut(&TriHit) -> bool,
    ) -> bool {
        self.for_each_hit_any_stack(o, d, t_max, visit)
    }

    #[inline(always)]
    fn for_each_hit_any_stack(
        &self,
        o: Vec3,
        d: Vec3,
        t_max: f32,
        visit: &mut dyn FnMut(&TriHit) -> bool,
    ) -> bool {
        on_stack!(self.stack_need, 0, |stack| self
            .for_each_hit_in(stack, o, d, t_max, visit))
    }

    /// [`Bvh::for_each_hit`] with `stack` (at least `stack_need` entries) to work in.
    #[inline(always)]
    fn for_each_hit_in(
        &self,
        stack: &mut [u32],
        o: Vec3,
        d: Vec3,
        t_max: f32,
        visit: &mut dyn FnMut(&TriHit) -> bool,
    ) -> bool {
        let ray = BoxRay::new(o, d);
        stack[0] = 0;
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            let (_, mask) = node.hit(&ray, t_max);
            for lane in set_bits(mask & u32::from(node.leaves)) {
                for (packet, lanes) in self.leaf(node, lane) {
                    let hits = packet.intersect(&ray.o, &ray.d, t_max, lanes);
                    for l in set_bits(hits.mask) {
                        if !visit(&packet.hit(l, &hits)) {
                            return true;
                        }
                    }
                }
            }
            for lane in set_bits(mask & u32::from(node.inner)) {
                if sp < stack.len() {
                    stack[sp] = node.child[lane];
                    sp += 1;
                }
            }
        }
        false
    }
}

/// Collapse the binary subtree at `root` into wide nodes appended to `out`; returns the
/// index of its node and the depth of the wide subtree (1 for a node of leaves).
fn collapse(bin: &[Node], root: usize, out: &mut Vec<WideNode>) -> (u32, usize) {
    let children = |k: usize| [k + 1, bin[k].offset as usize];
    let mut kids: Vec<usize> = if bin[root].count > 0 {
        vec![root] // a tree of one leaf
    } else {
        children(root).to_vec()
    };
    while kids.len() < WIDTH {
        // Open the inner child with the largest box: it is the likeliest to be entered.
        let Some(pos) = (0..kids.len())
            .filter(|&i| bin[kids[i]].count == 0)
            .max_by(|&a, &b| {
                bin[kids[a]]
                    .bounds
                    .area()
                    .total_cmp(&bin[kids[b]].bounds.area())
            })
        else {
            break;
        };
        let k = kids.swap_remove(pos);
        kids.extend(children(k));
    }
    let here = out.len();
    out.push(WideNode::EMPTY);
    let mut depth = 1;
    for (lane, &k) in kids.iter().enumerate() {
        let b = bin[k].bounds;
        let (child, count) = if bin[k].count > 0 {
            (bin[k].offset, bin[k].count)
        } else {
            let (child, below) = collapse(bin, k, out);
            depth = depth.max(below + 1);
            (child, 0)
        };
        let node = &mut out[here];
        for axis in 0..3 {
            node.planes[0][axis][lane] = b.min[axis];
            node.planes[1][axis][lane] = b.max[axis];
        }
        node.child[lane] = child;
        // A leaf holds at most MAX_LEAF triangles (see `build`).
        node.count[lane] = count as u8;
        if count > 0 {
            node.leaves |= 1 << lane;
        } else {
            node.inner |= 1 << lane;
        }
    }
    (here as u32, depth)
}

/// Lay the leaves' triangles (`tris` in leaf order, as `collapse` left the lanes pointing
/// at them) into packets, in the nodes' order, and point each leaf lane at its first lane
/// among them. A leaf of four or fewer goes in one packet (the rest of the packet before it
/// is left empty when it would not fit); a longer one starts a packet of its own.
fn pack(nodes: &mut [WideNode], tris: &[Tri]) -> Vec<TriPacket> {
    let mut packets: Vec<TriPacket> = Vec::with_capacity(tris.len().div_ceil(3));
    let mut next = 0usize;
    for node in nodes.iter_mut() {
        for lane in set_bits(u32::from(node.leaves)) {
            let (first, count) = (node.child[lane] as usize, usize::from(node.count[lane]));
            let used = next % 4;
            if used != 0 && (count > 4 || used + count > 4) {
                next += 4 - used;
            }
            for (k, tri) in tris[first..first + count].iter().enumerate() {
                let g = next + k;
                if g / 4 == packets.len() {
                    packets.push(TriPacket::EMPTY);
                }
                packets[g / 4].set(g % 4, tri);
            }
            node.child[lane] = u32::try_from(next).expect("fewer than 2³² triangle lanes");
            next += count;
        }
    }
    packets
}

fn tri_bounds(t: &Tri) -> Aabb {
    let mut b = Aabb::EMPTY;
    b.grow(t.a);
    b.grow(t.a + t.e1);
    b.grow(t.a + t.e2);
    b
}

/// Build the subtree over `order` (the triangles from `base` on), appending its nodes;
/// returns the index of its root. Inner nodes point at their right child by index in
/// `nodes`; leaves at their first triangle.
fn build(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    base: usize,
    bounds: &[Aabb],
    centroids: &[Vec3A],
) -> usize {
    let here = nodes.len();
    let mut bb = Aabb::EMPTY;
    let mut cb = Aabb::EMPTY;
    for &k in order.iter() {
        bb = Aabb::union(bb, bounds[k as usize]);
        cb.grow(centroids[k as usize]);
    }
    nodes.push(Node {
        bounds: bb,
        offset: base as u32,
        count: order.len() as u32,
    });
    let n = order.len();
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
        for &k in order.iter() {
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
        if n <= MAX_LEAF {
            return here;
        }
        let right = finish(nodes, order, n / 2, base, bounds, centroids);
        nodes[here].offset = right;
        nodes[here].count = 0;
        return here;
    }
    if best.0 >= leaf_cost && n <= MAX_LEAF {
        return here;
    }
    let (axis, split) = (best.1, best.2);
    let scale = BINS as f32 / extent[axis];
    let mut i = 0;
    for j in 0..n {
        let c = centroids[order[j] as usize][axis];
        let b = (((c - cb.min[axis]) * scale) as usize).min(BINS - 1);
        if b < split {
            order.swap(i, j);
            i += 1;
        }
    }
    let right = finish(nodes, order, i.clamp(1, n - 1), base, bounds, centroids);
    nodes[here].offset = right;
    nodes[here].count = 0;
    here
}

/// Subtrees with at least this many triangles build their two halves on two threads.
const PARALLEL_BUILD: usize = 4096;

/// Build both children of a split of `order` at `mid`; returns the right child's index.
fn finish(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    mid: usize,
    base: usize,
    bounds: &[Aabb],
    centroids: &[Vec3A],
) -> u32 {
    let n = order.len();
    let (left, right) = order.split_at_mut(mid);
    if n < PARALLEL_BUILD {
        build(nodes, left, base, bounds, centroids);
        return build(nodes, right, base + mid, bounds, centroids) as u32;
    }
    // Each half into its own list, then moved behind this node with its links shifted.
    let half = |order: &mut [u32], base: usize| {
        let mut own = Vec::with_capacity(2 * order.len() / LEAF);
        build(&mut own, order, base, bounds, centroids);
        own
    };
    let (l, r) = rayon::join(|| half(left, base), || half(right, base + mid));
    let mut append = |list: Vec<Node>| {
        let at = nodes.len();
        nodes.extend(list.into_iter().map(|mut node| {
            if node.count == 0 {
                node.offset += at as u32;
            }
            node
        }));
        at
    };
    append(l);
    append(r) as u32
}

/// Möller–Trumbore; `(t, b1, b2)` for a hit in `(ε, t_max)`: one triangle at a time, what
/// [`TriPacket::intersect`] must find, and what the tests check the tree against.
#[cfg(test)]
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

/// The bundle traversal in AVX2: eight rays to a register.
///
/// Each ray's tests are the single ray's, operation for operation: a slab's entry and exit
/// are `max(t0, near)` and `min(t1, far)` (what `if t0 > near { t0 } else { near }` is, NaN
/// and all), and each triangle test's comparisons take the predicate that, like the packet
/// test, a NaN fails.
#[cfg(target_arch = "x86_64")]
mod bundle {
    use std::arch::x86_64::*;

    use super::{BUNDLE, BundleRays, Bvh, TriHit, WIDTH, push_ordered, set_bits};

    #[target_feature(enable = "avx2")]
    #[inline]
    fn load(a: &[f32; BUNDLE]) -> __m256 {
        // SAFETY: eight floats, read unaligned.
        unsafe { _mm256_loadu_ps(a.as_ptr()) }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    fn store(v: __m256) -> [f32; BUNDLE] {
        let mut a = [0.0; BUNDLE];
        // SAFETY: eight floats, written unaligned.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) };
        a
    }

    /// The lanes' bits, as integers.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn store_bits(v: __m256) -> [u32; BUNDLE] {
        let mut a = [0u32; BUNDLE];
        // SAFETY: eight 32-bit lanes, written unaligned.
        unsafe { _mm256_storeu_si256(a.as_mut_ptr().cast(), _mm256_castps_si256(v)) };
        a
    }

    /// The largest of eight lanes.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn max_lane(v: __m256) -> f32 {
        let m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
        let m = _mm_max_ps(m, _mm_movehl_ps(m, m));
        _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps::<0b01>(m, m)))
    }

    /// The smallest of eight lanes.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn min_lane(v: __m256) -> f32 {
        let m = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
        let m = _mm_min_ps(m, _mm_movehl_ps(m, m));
        _mm_cvtss_f32(_mm_min_ss(m, _mm_shuffle_ps::<0b01>(m, m)))
    }

    /// The lanes where a Möller–Trumbore test of determinant `det`, barycentrics `b1`, `b2`
    /// and distance `t` is a hit before `t_max`: the packet test's conditions, each with the
    /// predicate that a NaN fails as it does there.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn accepted(det: __m256, b1: __m256, b2: __m256, t: __m256, t_max: __m256) -> __m256 {
        let s = _mm256_set1_ps;
        let abs_det = _mm256_andnot_ps(s(-0.0), det);
        let and = _mm256_and_ps;
        and(
            and(
                and(
                    _mm256_cmp_ps::<_CMP_NLT_US>(abs_det, s(1e-12)),
                    _mm256_cmp_ps::<_CMP_GE_OQ>(b1, s(0.0)),
                ),
                and(
                    _mm256_cmp_ps::<_CMP_LE_OQ>(b1, s(1.0)),
                    _mm256_cmp_ps::<_CMP_NLT_US>(b2, s(0.0)),
                ),
            ),
            and(
                and(
                    _mm256_cmp_ps::<_CMP_NGT_US>(_mm256_add_ps(b1, b2), s(1.0)),
                    _mm256_cmp_ps::<_CMP_GT_OQ>(t, s(1e-7)),
                ),
                _mm256_cmp_ps::<_CMP_LT_OQ>(t, t_max),
            ),
        )
    }

    /// The nearest hit of each ray, kept lane by lane (object and index as the float lanes'
    /// bits).
    struct Best {
        t: __m256,
        b1: __m256,
        b2: __m256,
        object: __m256,
        index: __m256,
    }

    /// [`Bvh::intersect_bundle`]'s walk: the bundle visits a node when any ray enters it
    /// before its best hit, nearest (by the nearest ray's entry) first.
    #[target_feature(enable = "avx2")]
    pub(super) fn walk(
        bvh: &Bvh,
        stack: &mut [(u32, f32)],
        rays: &BundleRays,
    ) -> [Option<TriHit>; BUNDLE] {
        // The bundle's one origin, lane 0's.
        let origin = [rays.o[0][0], rays.o[1][0], rays.o[2][0]];
        let inv_d = rays.inv_d.map(|a| load(&a));
        let d = rays.d.map(|a| load(&a));
        let none = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        let mut best = Best {
            t: load(&rays.t_max),
            b1: _mm256_setzero_ps(),
            b2: _mm256_setzero_ps(),
            object: _mm256_setzero_ps(),
            index: none,
        };
        // The farthest any ray still looks: a node every ray enters beyond its best hit is
        // skipped.
        let mut reach = max_lane(best.t);
        stack[0] = (0, 0.0);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (here, t_enter) = stack[sp];
            if t_enter > reach {
                continue;
            }
            let node = &bvh.nodes[here as usize];
            let mut mask = 0u32;
            let mut t_near = [f32::INFINITY; WIDTH];
            for (lane, t_lane) in t_near.iter_mut().enumerate() {
                let mut near = _mm256_setzero_ps();
                let mut far = best.t;
                for (axis, &inv_d) in inv_d.iter().enumerate() {
                    let (first, second) = node.slabs(axis, rays.negative[axis]);
                    let (first, second) = (first[lane], second[lane]);
                    let o = origin[axis];
                    let t0 = _mm256_mul_ps(_mm256_set1_ps(first - o), inv_d);
                    let t1 = _mm256_mul_ps(_mm256_set1_ps(second - o), inv_d);
                    near = _mm256_max_ps(t0, near);
                    far = _mm256_min_ps(t1, far);
                }
                let enters = _mm256_cmp_ps::<_CMP_LE_OQ>(near, far);
                if _mm256_movemask_ps(enters) != 0 {
                    mask |= 1 << lane;
                    *t_lane = min_lane(_mm256_blendv_ps(
                        _mm256_set1_ps(f32::INFINITY),
                        near,
                        enters,
                    ));
                }
            }
            let leaves = mask & u32::from(node.leaves);
            for lane in set_bits(leaves) {
                for (packet, lanes) in bvh.leaf(node, lane) {
                    for l in set_bits(lanes) {
                        let (ax, ay, az) = (packet.a[0][l], packet.a[1][l], packet.a[2][l]);
                        let (e1x, e1y, e1z) = (packet.e1[0][l], packet.e1[1][l], packet.e1[2][l]);
                        let (e2x, e2y, e2z) = (packet.e2[0][l], packet.e2[1][l], packet.e2[2][l]);
                        // What the triangle and the shared origin give, once for all rays.
                        let [ox, oy, oz] = origin;
                        let (sx, sy, sz) = (ox - ax, oy - ay, oz - az);
                        let (qx, qy, qz) = (
                            sy * e1z - sz * e1y,
                            sz * e1x - sx * e1z,
                            sx * e1y - sy * e1x,
                        );
                        let e2q = e2x * qx + e2y * qy + e2z * qz;
                        let s = _mm256_set1_ps;
                        let (mul, add, sub) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps);
                        let px = sub(mul(d[1], s(e2z)), mul(d[2], s(e2y)));
                        let py = sub(mul(d[2], s(e2x)), mul(d[0], s(e2z)));
                        let pz = sub(mul(d[0], s(e2y)), mul(d[1], s(e2x)));
                        let det = add(add(mul(s(e1x), px), mul(s(e1y), py)), mul(s(e1z), pz));
                        let inv = _mm256_div_ps(s(1.0), det);
                        let b1 = mul(
                            add(add(mul(s(sx), px), mul(s(sy), py)), mul(s(sz), pz)),
                            inv,
                        );
                        let b2 = mul(
                            add(add(mul(d[0], s(qx)), mul(d[1], s(qy))), mul(d[2], s(qz))),
                            inv,
                        );
                        let t = mul(s(e2q), inv);
                        let hit = accepted(det, b1, b2, t, best.t);
                        if _mm256_movemask_ps(hit) == 0 {
                            continue;
                        }
                        let bits = |x: u32| _mm256_castsi256_ps(_mm256_set1_epi32(x as i32));
                        best.t = _mm256_blendv_ps(best.t, t, hit);
                        best.b1 = _mm256_blendv_ps(best.b1, b1, hit);
                        best.b2 = _mm256_blendv_ps(best.b2, b2, hit);
                        best.object = _mm256_blendv_ps(best.object, bits(packet.object[l]), hit);
                        best.index = _mm256_blendv_ps(best.index, bits(packet.index[l]), hit);
                    }
                }
            }
            if leaves != 0 {
                reach = max_lane(best.t);
            }
            let inner = mask & u32::from(node.inner);
            sp = push_ordered(stack, sp, node, inner, &t_near, reach);
        }
        let (t, b1, b2) = (store(best.t), store(best.b1), store(best.b2));
        let (object, index) = (store_bits(best.object), store_bits(best.index));
        let mut out = [None; BUNDLE];
        for (r, hit) in out.iter_mut().enumerate() {
            if index[r] != u32::MAX {
                *hit = Some(TriHit {
                    t: t[r],
                    object: object[r],
                    index: index[r],
                    b1: b1[r],
                    b2: b2[r],
                });
            }
        }
        out
    }

    /// The lanes of `mask` as a lane mask (all bits set where a bit of `mask` is).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn lanes(mask: u32) -> __m256 {
        let bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let m = _mm256_and_si256(_mm256_set1_epi32(mask as i32), bit);
        _mm256_castsi256_ps(_mm256_cmpeq_epi32(m, bit))
    }

    /// [`Bvh::for_each_hit_bundle`]'s walk over the first `n` lanes of `rays`: nodes in stack
    /// order, as [`Bvh::for_each_hit`] takes them, while any ray still searches.
    #[target_feature(enable = "avx2")]
    pub(super) fn each_hit(
        bvh: &Bvh,
        stack: &mut [u32],
        rays: &BundleRays,
        n: usize,
        visit: &mut dyn FnMut(usize, &TriHit) -> bool,
    ) {
        let o = rays.o.map(|a| load(&a));
        let d = rays.d.map(|a| load(&a));
        let inv_d = rays.inv_d.map(|a| load(&a));
        let mut searching = (1u32 << n) - 1;
        // A ray that is done searches up to −∞: it enters no box and meets nothing.
        let mut t_max = _mm256_blendv_ps(
            _mm256_set1_ps(f32::NEG_INFINITY),
            load(&rays.t_max),
            lanes(searching),
        );
        stack[0] = 0;
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let node = &bvh.nodes[stack[sp] as usize];
            let mut mask = 0u32;
            for lane in 0..WIDTH {
                let mut near = _mm256_setzero_ps();
                let mut far = t_max;
                for (axis, (&o, &inv_d)) in o.iter().zip(&inv_d).enumerate() {
                    let (first, second) = node.slabs(axis, rays.negative[axis]);
                    let (first, second) = (first[lane], second[lane]);
                    let t0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(first), o), inv_d);
                    let t1 = _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(second), o), inv_d);
                    near = _mm256_max_ps(t0, near);
                    far = _mm256_min_ps(t1, far);
                }
                let enters = _mm256_cmp_ps::<_CMP_LE_OQ>(near, far);
                mask |= u32::from(_mm256_movemask_ps(enters) != 0) << lane;
            }
            for lane in set_bits(mask & u32::from(node.leaves)) {
                for (packet, lanes_in) in bvh.leaf(node, lane) {
                    for l in set_bits(lanes_in) {
                        let s = _mm256_set1_ps;
                        let (mul, add, sub) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps);
                        let (e1x, e1y, e1z) =
                            (s(packet.e1[0][l]), s(packet.e1[1][l]), s(packet.e1[2][l]));
                        let (e2x, e2y, e2z) =
                            (s(packet.e2[0][l]), s(packet.e2[1][l]), s(packet.e2[2][l]));
                        let px = sub(mul(d[1], e2z), mul(d[2], e2y));
                        let py = sub(mul(d[2], e2x), mul(d[0], e2z));
                        let pz = sub(mul(d[0], e2y), mul(d[1], e2x));
                        let det = add(add(mul(e1x, px), mul(e1y, py)), mul(e1z, pz));
                        let inv = _mm256_div_ps(s(1.0), det);
                        let sx = sub(o[0], s(packet.a[0][l]));
                        let sy = sub(o[1], s(packet.a[1][l]));
                        let sz = sub(o[2], s(packet.a[2][l]));
                        let b1 = mul(add(add(mul(sx, px), mul(sy, py)), mul(sz, pz)), inv);
                        let qx = sub(mul(sy, e1z), mul(sz, e1y));
                        let qy = sub(mul(sz, e1x), mul(sx, e1z));
                        let qz = sub(mul(sx, e1y), mul(sy, e1x));
                        let b2 = mul(add(add(mul(d[0], qx), mul(d[1], qy)), mul(d[2], qz)), inv);
                        let t = mul(add(add(mul(e2x, qx), mul(e2y, qy)), mul(e2z, qz)), inv);
                        let hit = accepted(det, b1, b2, t, t_max);
                        let hits = _mm256_movemask_ps(hit) as u32 & searching;
                        if hits == 0 {
                            continue;
                        }
                        let (t, b1, b2) = (store(t), store(b1), store(b2));
                        for r in set_bits(hits) {
                            let h = TriHit {
                                t: t[r],
                                object: packet.object[l],
                                index: packet.index[l],
                                b1: b1[r],
                                b2: b2[r],
                            };
                            if !visit(r, &h) {
                                searching &= !(1 << r);
                            }
                        }
                        if searching == 0 {
                            return;
                        }
                        t_max = _mm256_blendv_ps(
                            _mm256_set1_ps(f32::NEG_INFINITY),
                            t_max,
                            lanes(searching),
                        );
                    }
                }
            }
            for lane in set_bits(mask & u32::from(node.inner)) {
                if sp < stack.len() {
                    stack[sp] = node.child[lane];
                    sp += 1;
                }
            }
        }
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

    /// A deterministic stream of numbers in `[0, 1)`.
    fn stream(seed: u64) -> impl FnMut() -> f32 {
        let mut rng = drawloom_cloth::testing::Pcg::new(seed);
        move || rng.unit()
    }

    /// `n` triangles of about `size` scattered over a cube of side `extent`.
    fn cloud(r: &mut impl FnMut() -> f32, n: u32, extent: f32, size: f32) -> Vec<Tri> {
        (0..n)
            .map(|k| {
                let c = [r() * extent, r() * extent, r() * extent];
                let mut j = |c: f32| c + (r() - 0.5) * size;
                tri(
                    [j(c[0]), j(c[1]), j(c[2])],
                    [j(c[0]), j(c[1]), j(c[2])],
                    [j(c[0]), j(c[1]), j(c[2])],
                    k,
                )
            })
            .collect()
    }

    /// The three-lane inverse and signs give, component by component, what the one-component
    /// rule gives: a huge value of the same sign for a zero (of either sign) or a subnormal,
    /// `1/c` otherwise, NaN included.
    #[test]
    fn the_safe_inverse_is_the_rule_component_by_component() {
        let rule = |c: f32| {
            if c.abs() < 1e-30 {
                1e30f32.copysign(c)
            } else {
                1.0 / c
            }
        };
        let values = [
            0.0,
            -0.0,
            1e-31,
            -1e-31,
            1e-30,
            -1e-30,
            f32::MIN_POSITIVE,
            1e-45,
            0.5,
            -0.75,
            1.0,
            -3e7,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
        ];
        for &x in &values {
            for &y in &values {
                for &z in &[0.0, -1.0, 1e-35, f32::NAN] {
                    let inv = safe_inverse(Vec3A::new(x, y, z));
                    let want = [x, y, z].map(rule);
                    assert_eq!(inv.map(f32::to_bits), want.map(f32::to_bits), "{x} {y} {z}");
                    assert_eq!(negative(inv), want.map(|c| c < 0.0));
                }
            }
        }
    }

    /// A packet finds what one triangle at a time finds, bit for bit, lane by lane, near
    /// the edges and the ends of the ray too.
    #[test]
    fn a_packet_is_four_single_tests() {
        let mut r = stream(5);
        let tris = cloud(&mut r, 400, 2.0, 0.8);
        let mut hits = 0;
        for (k, four) in tris.chunks_exact(4).enumerate() {
            let mut packet = TriPacket::EMPTY;
            for (l, t) in four.iter().enumerate() {
                packet.set(l, t);
            }
            for _ in 0..50 {
                // Towards a point of one of the four, near its edges as often as not.
                let t = &four[(r() * 4.0) as usize % 4];
                let (u, v) = (r() * 0.7, r() * 0.7);
                let target = Vec3::from(t.a + t.e1 * u + t.e2 * v);
                let o = Vec3::new(r() * 2.0, r() * 2.0, -1.0 - r());
                let d = (target - o).normalize();
                let t_max = if k % 2 == 0 {
                    f32::INFINITY
                } else {
                    1.0 + r() * 2.0
                };
                let lanes = if k % 3 == 0 { 0b1011 } else { 0b1111 };
                let got = packet.intersect(&o.to_array(), &d.to_array(), t_max, lanes);
                for (l, t) in four.iter().enumerate() {
                    let want =
                        intersect_tri(t, o.into(), d.into(), t_max).filter(|_| lanes >> l & 1 == 1);
                    let have = (got.mask >> l & 1 == 1).then(|| (got.t[l], got.b1[l], got.b2[l]));
                    assert_eq!(
                        have.map(|(a, b, c)| [a, b, c].map(f32::to_bits)),
                        want.map(|(a, b, c)| [a, b, c].map(f32::to_bits)),
                        "packet {k} lane {l}"
                    );
                    hits += usize::from(want.is_some());
                }
            }
        }
        assert!(hits > 2000, "{hits} hits: the rays must meet the triangles");
        // An empty lane is never hit.
        let got = TriPacket::EMPTY.intersect(&[0.0; 3], &[0.0, 0.0, 1.0], f32::INFINITY, 0b1111);
        assert_eq!(got.mask, 0);
    }

    /// Every leaf's lanes: the packets a range of lanes covers, each with its lanes.
    #[test]
    fn a_leaf_covers_its_lanes_and_no_others() {
        for first in 0..12 {
            for count in 1..=16 {
                let mut lanes = Vec::new();
                for (p, mask) in leaf_packets(first, count) {
                    lanes.extend(set_bits(mask).map(|l| 4 * p + l));
                }
                assert_eq!(lanes, (first..first + count).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn permuting_in_place_matches_a_copy() {
        let items: Vec<u32> = (0..1000).map(|k| k * 7 + 3).collect();
        let order: Vec<u32> = (0..1000u32).map(|k| (k * 389) % 1000).collect();
        let copy: Vec<u32> = order.iter().map(|&k| items[k as usize]).collect();
        let mut moved = items.clone();
        permute_in_place(&mut moved, &mut order.clone());
        assert_eq!(moved, copy);
    }

    #[test]
    fn finds_the_closest_of_many_against_brute_force() {
        let mut r = stream(1);
        let tris = cloud(&mut r, 3000, 10.0, 0.6);
        let bvh = Bvh::new(tris.clone());
        for _ in 0..500 {
            let o = Vec3::new(r() * 12.0 - 1.0, r() * 12.0 - 1.0, -2.0);
            let d = Vec3::new(r() - 0.5, r() - 0.5, 1.0).normalize();
            let fast = bvh.intersect(o, d, f32::INFINITY);
            // The twin the processor did not pick (where it has AVX2) gives the same hit.
            let portable = bvh.intersect_any_stack(o, d, f32::INFINITY);
            assert_eq!(
                fast.map(|h| (h.index, h.t.to_bits())),
                portable.map(|h| (h.index, h.t.to_bits()))
            );
            let slow = tris
                .iter()
                .filter_map(|t| {
                    intersect_tri(t, o.into(), d.into(), f32::INFINITY).map(|h| (h.0, t.index))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(fast.map(|h| h.index), slow.map(|h| h.1));
        }
    }

    /// A hit as its bits, for comparing hits exactly.
    fn hit_bits(h: &TriHit) -> (u32, u32, u32, u32, u32) {
        (
            h.object,
            h.index,
            h.t.to_bits(),
            h.b1.to_bits(),
            h.b2.to_bits(),
        )
    }

    /// A bundle's rays find, each, what the ray finds alone, bit for bit: bundles of every
    /// size, narrow ones (a pixel's rays) and wide ones whose signs differ (traced one by
    /// one), rays that miss, rays along an axis, and a search cut short by `t_max`.
    #[test]
    fn a_bundle_finds_what_each_ray_finds_alone() {
        let mut r = stream(11);
        let tris = cloud(&mut r, 3000, 10.0, 0.6);
        let bvh = Bvh::new(tris);
        let key = |h: Option<TriHit>| h.as_ref().map(hit_bits);
        let mut bundled = 0;
        for trial in 0..600 {
            let o = Vec3::new(r() * 12.0 - 1.0, r() * 12.0 - 1.0, -2.0);
            let centre = Vec3::new(r() - 0.5, r() - 0.5, 1.0);
            // Narrow bundles mostly; every tenth is wide enough to straddle an axis.
            let spread = if trial % 10 == 0 { 1.5 } else { 0.01 };
            let n = 1 + trial % BUNDLE;
            let dirs: Vec<Vec3> = (0..n)
                .map(|k| {
                    if trial % 37 == 0 && k == 0 {
                        return Vec3::Z; // along an axis
                    }
                    let jitter = Vec3::new(r() - 0.5, r() - 0.5, 0.0) * spread;
                    (centre + jitter).normalize()
                })
                .collect();
            let t_max = if trial % 5 == 0 { 4.0 } else { f32::INFINITY };
            let hits = bvh.intersect_bundle(o, &dirs, t_max);
            for (k, &d) in dirs.iter().enumerate() {
                assert_eq!(
                    key(hits[k]),
                    key(bvh.intersect(o, d, t_max)),
                    "trial {trial}, ray {k}"
                );
                bundled += usize::from(hits[k].is_some());
            }
            assert!(hits[n..].iter().all(Option::is_none));
        }
        assert!(bundled > 500, "most rays meet the cloud: {bundled}");
    }

    /// A bundle of segments finds, for each, every hit it finds alone, bit for bit: narrow
    /// bundles from nearby origins (a pixel's shadow rays to a lamp), wide ones (traced one by
    /// one), every bundle size; and a segment whose visit says stop is visited no more.
    #[test]
    fn a_bundle_of_segments_finds_every_hit_each_finds_alone() {
        let mut r = stream(13);
        let tris = cloud(&mut r, 3000, 10.0, 0.6);
        let bvh = Bvh::new(tris);
        let key = hit_bits;
        let mut total = 0;
        for trial in 0..400 {
            let lamp = Vec3::new(r() * 10.0, r() * 10.0, 14.0);
            let centre = Vec3::new(r() * 10.0, r() * 10.0, -1.0);
            let spread = if trial % 10 == 0 { 12.0 } else { 0.05 };
            let n = 1 + trial % BUNDLE;
            let segments: Vec<(Vec3, Vec3, f32)> = (0..n)
                .map(|_| {
                    let o = centre + Vec3::new(r() - 0.5, r() - 0.5, 0.0) * spread;
                    let to = lamp - o;
                    (o, to.normalize(), to.length() * 0.999)
                })
                .collect();
            let mut together: Vec<Vec<_>> = vec![Vec::new(); n];
            bvh.for_each_hit_bundle(&segments, &mut |k, h| {
                together[k].push(key(h));
                true
            });
            for (k, &(o, d, t_max)) in segments.iter().enumerate() {
                let mut alone = Vec::new();
                bvh.for_each_hit(o, d, t_max, &mut |h| {
                    alone.push(key(h));
                    true
                });
                alone.sort_unstable();
                together[k].sort_unstable();
                assert_eq!(together[k], alone, "trial {trial}, segment {k}");
                total += alone.len();
            }
            // Stopping a segment at its first hit: it is visited once, the others go on.
            let mut visits = vec![0usize; n];
            bvh.for_each_hit_bundle(&segments, &mut |k, _| {
                visits[k] += 1;
                k != 0
            });
            assert!(visits[0] <= 1);
            for k in 1..n {
                assert_eq!(visits[k], together[k].len());
            }
        }
        assert!(total > 1000, "the segments cross the cloud: {total} hits");
    }

    #[test]
    fn every_hit_and_axis_parallel_rays_agree_with_brute_force() {
        let mut r = stream(7);
        let tris = cloud(&mut r, 2000, 8.0, 1.2);
        let bvh = Bvh::new(tris.clone());
        for k in 0..600 {
            let o = Vec3::new(r() * 8.0, r() * 8.0, r() * 8.0);
            // A third of the rays along an axis, where 1/d is infinite.
            let d = match k % 3 {
                0 => [Vec3::X, Vec3::NEG_Y, Vec3::Z][k / 3 % 3],
                _ => Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize(),
            };
            let t_max = 1.0 + r() * 6.0;
            let mut slow: Vec<u32> = tris
                .iter()
                .filter(|t| intersect_tri(t, o.into(), d.into(), t_max).is_some())
                .map(|t| t.index)
                .collect();
            let mut fast = Vec::new();
            bvh.for_each_hit(o, d, t_max, &mut |h| {
                fast.push(h.index);
                true
            });
            slow.sort_unstable();
            fast.sort_unstable();
            assert_eq!(fast, slow, "ray {k}");
            let nearest = tris
                .iter()
                .filter_map(|t| intersect_tri(t, o.into(), d.into(), t_max).map(|h| (h.0, t.index)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(
                bvh.intersect(o, d, t_max).map(|h| h.index),
                nearest.map(|h| h.1),
                "ray {k}"
            );
        }
        // Stopping early stops.
        let o = Vec3::new(-1.0, 4.0, 4.0);
        let mut seen = 0;
        let stopped = bvh.for_each_hit(o, Vec3::X, f32::INFINITY, &mut |_| {
            seen += 1;
            false
        });
        assert!(!stopped || seen == 1);
    }

    #[test]
    fn a_deep_tree_keeps_every_hit_with_either_stack() {
        // Triangles at geometrically growing distances make a lopsided, deep tree.
        let tris: Vec<Tri> = (0..400)
            .map(|k| {
                let x = 1.07f32.powi(k);
                tri([x, -1.0, -1.0], [x, 1.0, -1.0], [x, 0.0, 1.0], k as u32)
            })
            .collect();
        let bvh = Bvh::new(tris);
        assert!(bvh.stack_need > 16, "{}", bvh.stack_need);
        let mut n = 0;
        bvh.for_each_hit(Vec3::ZERO, Vec3::X, f32::INFINITY, &mut |_| {
            n += 1;
            true
        });
        assert_eq!(n, 400);
        // The heap stack, which only a tree deeper than this uses, gives the same answers.
        let mut m = 0;
        bvh.for_each_hit_in(
            &mut vec![0; bvh.stack_need],
            Vec3::ZERO,
            Vec3::X,
            f32::INFINITY,
            &mut |_| {
                m += 1;
                true
            },
        );
        assert_eq!(m, 400);
        let far = Vec3::new(1.07f32.powi(399) * 2.0, 0.0, 0.0);
        for hit in [
            bvh.intersect(far, Vec3::NEG_X, f32::INFINITY),
            bvh.intersect_in(
                &mut vec![(0, 0.0); bvh.stack_need],
                far,
                Vec3::NEG_X,
                f32::INFINITY,
            ),
        ] {
            assert_eq!(hit.map(|h| h.index), Some(399));
        }
    }

    #[test]
    fn an_empty_tree_is_never_hit() {
        let bvh = Bvh::new(Vec::new());
        assert!(bvh.intersect(Vec3::ZERO, Vec3::Z, f32::INFINITY).is_none());
        assert!(!bvh.for_each_hit(Vec3::ZERO, Vec3::Z, f32::INFINITY, &mut |_| false));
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
