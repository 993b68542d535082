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

/// A uniform grid of cells over a fixed box, with the particles of each cell contiguous.
#[derive(Debug, Clone)]
pub struct CellGrid {
    pub x_min: f64,
    pub y_min: f64,
    pub cell: f64,
    pub nx: usize,
    pub ny: usize,
    /// `items[start[c]..start[c + 1]]` are the particles of cell c.
    start: Vec<u32>,
    items: Vec<u32>,
    counts: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// A grid covering [x_min, x_max] × [y_min, y_max] for a kernel of the given support radius: cells of side
    /// support/[`REACH`], searched [`REACH`] cells each way.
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
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
            counts: vec![0; nx * ny],
            cell_of: Vec::new(),
        }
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

    /// Bin the points by cell: afterwards `items[start[c]..start[c + 1]]` are the particles
    /// of cell c in increasing index order (a stable counting sort, so the order is fixed).
    pub fn bin(&mut self, x: &[f64], y: &[f64]) {
        let n = x.len();
        self.cell_of.clear();
        self.counts.iter_mut().for_each(|c| *c = 0);
        for i in 0..n {
            let (cx, cy) = self.coords(x[i], y[i]);
            let c = (cy * self.nx + cx) as u32;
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

    /// Call `f(j)` for every particle j in the cell columns within a support of x, bottom to top.
    pub fn for_each_in_columns(&self, x: f64, mut f: impl FnMut(usize)) {
        let (cx, _) = self.coords(x, self.y_min);
        let x0 = cx.saturating_sub(REACH);
        let x1 = (cx + REACH).min(self.nx - 1);
        for gy in 0..self.ny {
            let a = self.start[gy * self.nx + x0] as usize;
            let b = self.start[gy * self.nx + x1 + 1] as usize;
            for &j in &self.items[a..b] {
                f(j as usize);
            }
        }
    }

    /// Call `f(a, b)` for the ranges of cell-order positions (indexes into
    /// [`cell_order`](Self::cell_order)) of the cells within a support of (x, y): one contiguous range
    /// per row of cells. Data packed in cell order is then read without indirection.
    #[inline]
    pub fn for_each_range_near(&self, x: f64, y: f64, mut f: impl FnMut(usize, usize)) {
        let (cx, cy) = self.coords(x, y);
        let y0 = cy.saturating_sub(REACH);
        let y1 = (cy + REACH).min(self.ny - 1);
        let x0 = cx.saturating_sub(REACH);
        let x1 = (cx + REACH).min(self.nx - 1);
        for gy in y0..=y1 {
            f(
                self.start[gy * self.nx + x0] as usize,
                self.start[gy * self.nx + x1 + 1] as usize,
            );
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

    #[test]
    fn finds_exactly_the_pairs_brute_force_finds() {
        // A jittered lattice; compare with all-pairs search.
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
        let support = 0.026;
        let mut grid = CellGrid::new(-0.01, 0.42, -0.01, 0.27, support);
        grid.bin(&x, &y);
        let (xs, ys) = (&x, &y);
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
            assert_eq!(found, brute);
        }
    }
}
