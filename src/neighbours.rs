//! Cell-linked list neighbour search (cell side = half the kernel support), O(N) per step.
//!
//! Particles are counting-sorted by cell (and the particle arrays periodically reordered the
//! same way, so neighbours sit close in memory); every particle visits its neighbours in the
//! same fixed order whatever the thread count, so sums are deterministic.

/// Cells per kernel support. With cells of half the support, the 5×5 block searched covers
/// 6.25 support² against 9 for support-sized cells and a 3×3 block: a third fewer candidate
/// pairs to reject for the same neighbours (3 % fewer instructions per step on the quickstart,
/// by callgrind: the pair terms, not the rejections, dominate).
pub const REACH: usize = 2;

/// How the cells are numbered, and so the order the particles are packed in: a line of cells
/// (a row, or a column) is contiguous, and so are its particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellOrder {
    /// Row by row, bottom to top, each row left to right.
    Rows,
    /// Column by column, left to right, each column bottom to top. A flume is far longer than
    /// deep, so it has many more columns than rows: the work the pair loop splits by lines
    /// ([`CellGrid::line_start`]) then splits into many even parts.
    Columns,
}

/// A uniform grid of cells over a fixed box, with the particles of each cell contiguous.
#[derive(Debug, Clone)]
pub struct CellGrid {
    pub x_min: f64,
    pub y_min: f64,
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    order: CellOrder,
    /// `items[start[c]..start[c + 1]]` are the particles of cell c.
    start: Vec<u32>,
    items: Vec<u32>,
    counts: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid covering [x_min, x_max] × [y_min, y_max] for a kernel of the given support radius: cells of side
    /// support/[`REACH`], searched [`REACH`] cells each way, numbered by rows.
    pub fn new(x_min: f64, x_max: f64, y_min: f64, y_max: f64, support: f64) -> Self {
        let cell = support / REACH as f64;
        let nx = (((x_max - x_min) / cell).ceil() as usize).max(1);
        let ny = (((y_max - y_min) / cell).ceil() as usize).max(1);
        Self {
            x_min,
            y_min,
            cell,
            nx,
            ny,
            order: CellOrder::Rows,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
            counts: vec![0; nx * ny],
            cell_of: Vec::new(),
        }
    }

    /// The same grid with its cells numbered in `order`.
    pub fn with_order(self, order: CellOrder) -> Self {
        Self { order, ..self }
    }

    /// Cell coordinates of a point, clamped into the grid. The float-to-integer cast truncates
    /// toward zero and saturates (negative and NaN give 0), which is `floor().max(0.0)` for
    /// every input without a call to `floor` (not an instruction on baseline x86-64).
    #[inline]
    pub fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.x_min) / self.cell) as usize;
        let cy = ((y - self.y_min) / self.cell) as usize;
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }

    /// The number of lines (rows or columns, as numbered) and of cells in each.
    #[inline]
    pub fn lines(&self) -> (usize, usize) {
        match self.order {
            CellOrder::Rows => (self.ny, self.nx),
            CellOrder::Columns => (self.nx, self.ny),
        }
    }

    /// Cell coordinates (cx, cy) as (line, place along the line).
    #[inline]
    fn line_coords(&self, (cx, cy): (usize, usize)) -> (usize, usize) {
        match self.order {
            CellOrder::Rows => (cy, cx),
            CellOrder::Columns => (cx, cy),
        }
    }

    /// The cell-order position where line `l` begins (`l` = the number of lines gives the end).
    #[inline]
    pub fn line_start(&self, l: usize) -> usize {
        self.start[l * self.lines().1] as usize
    }

    /// Bin the points by cell: afterwards `items[start[c]..start[c + 1]]` are the particles
    /// of cell c in increasing index order (a stable counting sort, so the order is fixed).
    pub fn bin(&mut self, x: &[f64], y: &[f64]) {
        let n = x.len();
        self.cell_of.clear();
        self.counts.iter_mut().for_each(|c| *c = 0);
        let per_line = self.lines().1;
        for i in 0..n {
            let (line, along) = self.line_coords(self.coords(x[i], y[i]));
            let c = (line * per_line + along) as u32;
            self.cell_of.push(c);
            self.counts[c as usize] += 1;
        }
        self.start[0] = 0;
        for c in 0..self.counts.len() {
            self.start[c + 1] = self.start[c] + self.counts[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        // Reuse `counts` as the running insert position of each cell.
        for c in 0..self.counts.len() {
            self.counts[c] = self.start[c];
        }
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.counts[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// The particles in cell order, as left by the last [`bin`](Self::bin): reordering the
    /// particle arrays by it puts neighbours next to each other in memory.
    pub fn cell_order(&self) -> &[u32] {
        &self.items
    }

    /// Call `f(j)` for every particle j in the cell columns within a support of x, a column at a
    /// time, each bottom to top.
    pub fn for_each_in_columns(&self, x: f64, mut f: impl FnMut(usize)) {
        let (cx, _) = self.coords(x, self.y_min);
        let x0 = cx.saturating_sub(REACH);
        let x1 = (cx + REACH).min(self.nx - 1);
        let mut visit =
            |(a, b): (usize, usize)| self.items[a..b].iter().for_each(|&j| f(j as usize));
        match self.order {
            CellOrder::Rows => (0..self.ny).for_each(|gy| visit(self.span(gy, x0, x1))),
            CellOrder::Columns => visit((self.line_start(x0), self.line_start(x1 + 1))),
        }
    }

    /// The cell-order positions of the cells `from..=to` along line `l`.
    #[inline]
    fn span(&self, l: usize, from: usize, to: usize) -> (usize, usize) {
        let c = l * self.lines().1;
        (
            self.start[c + from] as usize,
            self.start[c + to + 1] as usize,
        )
    }

    /// The lines and the places along them of the cells within a support of (x, y):
    /// (line, first line, last line, first place, last place).
    #[inline]
    fn block(&self, x: f64, y: f64) -> (usize, usize, usize, usize, usize) {
        let (line, along) = self.line_coords(self.coords(x, y));
        let (lines, per_line) = self.lines();
        (
            line,
            line.saturating_sub(REACH),
            (line + REACH).min(lines - 1),
            along.saturating_sub(REACH),
            (along + REACH).min(per_line - 1),
        )
    }

    /// Call `f(a, b)` for the ranges of cell-order positions (indexes into
    /// [`cell_order`](Self::cell_order)) of the cells within a support of (x, y): one contiguous range
    /// per line of cells. Data packed in cell order is then read without indirection.
    #[inline]
    pub fn for_each_range_near(&self, x: f64, y: f64, mut f: impl FnMut(usize, usize)) {
        let (_, l0, l1, a0, a1) = self.block(x, y);
        for l in l0..=l1 {
            let (a, b) = self.span(l, a0, a1);
            f(a, b);
        }
    }

    /// [`for_each_range_near`](Self::for_each_range_near) for the particle at cell-order
    /// position `q`, at (x, y), limited to the positions after `q`: each pair of particles
    /// within a support of each other is then met once, from the one that comes first. The
    /// ranges reach at most [`REACH`] lines past q's own.
    #[inline]
    pub fn for_each_range_after(&self, q: usize, x: f64, y: f64, mut f: impl FnMut(usize, usize)) {
        let (line, _, l1, a0, a1) = self.block(x, y);
        f(q + 1, self.span(line, a0, a1).1);
        for l in line + 1..=l1 {
            let (a, b) = self.span(l, a0, a1);
            f(a, b);
        }
    }

    /// Call `f(j)` for every particle j in the cells within a support of (x, y), in a fixed order.
    #[inline]
    pub fn for_each_near(&self, x: f64, y: f64, mut f: impl FnMut(usize)) {
        self.for_each_range_near(x, y, |a, b| {
            for &j in &self.items[a..b] {
                f(j as usize);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A jittered lattice of 40 × 25 points, 0.01 apart, and a support of 0.026.
    fn jittered_lattice() -> (Vec<f64>, Vec<f64>, f64) {
        let mut x = Vec::new();
        let mut y = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..40 {
            for j in 0..25 {
                x.push(0.01 * i as f64 + 0.004 * rnd());
                y.push(0.01 * j as f64 + 0.004 * rnd());
            }
        }
        (x, y, 0.026)
    }

    fn binned(order: CellOrder, x: &[f64], y: &[f64], support: f64) -> CellGrid {
        let mut grid = CellGrid::new(-0.01, 0.42, -0.01, 0.27, support).with_order(order);
        grid.bin(x, y);
        grid
    }

    #[test]
    fn finds_exactly_the_pairs_brute_force_finds() {
        let (xs, ys, support) = jittered_lattice();
        for order in [CellOrder::Rows, CellOrder::Columns] {
            let grid = binned(order, &xs, &ys, support);
            for i in 0..xs.len() {
                let mut found = Vec::new();
                grid.for_each_near(xs[i], ys[i], |j| {
                    if (xs[i] - xs[j]).hypot(ys[i] - ys[j]) < support {
                        found.push(j)
                    }
                });
                let brute: Vec<usize> = (0..xs.len())
                    .filter(|&j| (xs[i] - xs[j]).hypot(ys[i] - ys[j]) < support)
                    .collect();
                found.sort();
                assert_eq!(found, brute, "{order:?}");
            }
        }
    }

    /// Each pair within a support is met exactly once from the ranges after its first particle,
    /// and none of those ranges reaches past the lines [`REACH`] beyond that particle's.
    #[test]
    fn ranges_after_a_particle_meet_each_pair_once() {
        let (xs, ys, support) = jittered_lattice();
        for order in [CellOrder::Rows, CellOrder::Columns] {
            let grid = binned(order, &xs, &ys, support);
            let items = grid.cell_order();
            let mut met = Vec::new();
            for (q, &i) in items.iter().enumerate() {
                let i = i as usize;
                let (line, _) = grid.line_coords(grid.coords(xs[i], ys[i]));
                let end = grid.line_start((line + REACH + 1).min(grid.lines().0));
                grid.for_each_range_after(q, xs[i], ys[i], |a, b| {
                    assert!(a > q && b <= end, "{order:?}: range {a}..{b} from {q}");
                    for &j in &items[a..b] {
                        let j = j as usize;
                        if (xs[i] - xs[j]).hypot(ys[i] - ys[j]) < support {
                            met.push((i.min(j), i.max(j)));
                        }
                    }
                });
            }
            let mut brute = Vec::new();
            for i in 0..xs.len() {
                for j in i + 1..xs.len() {
                    if (xs[i] - xs[j]).hypot(ys[i] - ys[j]) < support {
                        brute.push((i, j));
                    }
                }
            }
            let count = met.len();
            met.sort();
            met.dedup();
            assert_eq!(met.len(), count, "{order:?}: a pair met twice");
            assert_eq!(met, brute, "{order:?}");
        }
    }
}
