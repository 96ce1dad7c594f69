//! The honeycomb lattice of one planning problem: a rectangular window of cells (offset
//! coordinates, row-major), a range of flight levels, the blocked raster and, per cell and
//! level, the bit mask of legal Straights (target free and, for a diagonal, both flanking cells
//! free, so no corner is cut).
//!
//! Cells are indexed `idx = row · ncols + col` with `col = r − c0` and `row = q + ⌊r/2⌋ − w0`
//! (`c0` even, so a column's parity is the parity of `r`). A two-cell border is always blocked,
//! so neighbour indices never leave the arrays.

mod fastdiv;

use crate::planner::hex::{HEADINGS, Hex, SQRT3, STEP, circumradius_m};
use crate::planner::levels::LevelGrid;
use crate::planner::zones::ZoneNe;
use fastdiv::Divisor;

/// Border width in cells (blocked).
pub const BORDER: usize = 2;

/// A window of cells and flight levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Global column (axial r) of local column 0; even.
    pub c0: i32,
    /// Global row (q + ⌊r/2⌋) of local row 0.
    pub w0: i32,
    /// Columns, including the border.
    pub ncols: usize,
    /// Rows, including the border.
    pub nrows: usize,
    /// Lowest flight level index.
    pub lmin: i32,
    /// Number of flight levels.
    pub nlev: usize,
}

impl Window {
    /// The smallest window containing every point `(north_m, east_m)` grown by `margin_m`,
    /// plus the border, for cell spacing `cell_m` and levels `lmin..=lmax`.
    pub fn around(points: &[(f64, f64)], margin_m: f64, cell_m: f64, lmin: i32, lmax: i32) -> Self {
        let init = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let b =
            points.iter().fold(init, |b, &(n, e)| (b.0.min(n), b.1.min(e), b.2.max(n), b.3.max(e)));
        let (n0, e0, n1, e1) = (b.0 - margin_m, b.1 - margin_m, b.2 + margin_m, b.3 + margin_m);
        let col_m = cell_m * SQRT3 * 0.5;
        let pad = BORDER as i64 + 1;
        // Cell coordinates are clamped far beyond any plannable area, so the arithmetic below
        // cannot overflow; an absurd extent then fails the caller's size check.
        let cells = |v: f64| v.clamp(-1e8, 1e8) as i64;
        let mut c0 = cells((e0 / col_m).floor()) - pad;
        c0 -= c0.rem_euclid(2);
        let c1 = cells((e1 / col_m).ceil()) + pad;
        let w0 = cells((n0 / cell_m).floor()) - pad;
        let w1 = cells((n1 / cell_m).ceil()) + pad;
        Window {
            c0: c0 as i32,
            w0: w0 as i32,
            ncols: (c1 - c0 + 1).max(1) as usize,
            nrows: (w1 - w0 + 1).max(1) as usize,
            lmin,
            nlev: (i64::from(lmax) - i64::from(lmin) + 1).max(1) as usize,
        }
    }

    /// Number of cells.
    pub fn ncells(&self) -> usize {
        self.ncols * self.nrows
    }

    /// Number of search states (cells × levels × headings).
    pub fn nstates(&self) -> usize {
        self.ncells() * self.nlev * HEADINGS
    }
}

/// The lattice: window, geometry, blocked raster and legal-Straight masks.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// The window.
    pub win: Window,
    /// Cell centre spacing, m.
    pub cell_m: f64,
    /// Level height, m.
    pub level_m: f64,
    /// Altitude above home of global level 0, m (levels fly at `base + k · level_m`).
    pub base_m: f64,
    /// Blocked flag per `level · ncells + cell` (level-major).
    pub blocked: Vec<bool>,
    /// Legal-Straight bits (bit h = heading h) per `cell · nlev + level` (cell-major, so the
    /// masks of a cell and the levels above and below it share a cache line); see
    /// [`Lattice::mask`].
    pub masks: Vec<u16>,
    /// Neighbour index offset per column parity and heading.
    pub delta: [[isize; HEADINGS]; 2],
    /// The zones that were rasterised (for errors and drawing).
    pub zones: Vec<ZoneNe>,
    /// Division by the number of columns (cell index → row, column).
    pub cols: Divisor,
    /// Division by the number of levels (block index → anchor cell, level).
    pub levs: Divisor,
}

impl Lattice {
    /// Builds the lattice with levels at multiples of `level_m` and rasterises `zones` with
    /// clearance `margin_m`.
    pub fn new(win: Window, cell_m: f64, level_m: f64, margin_m: f64, zones: Vec<ZoneNe>) -> Self {
        let grid = LevelGrid { base_m: 0.0, step_m: level_m };
        Lattice::with_levels(win, cell_m, grid, margin_m, zones)
    }

    /// As [`Lattice::new`], with global level `k` at `grid.alt_m(k)`.
    pub fn with_levels(
        win: Window,
        cell_m: f64,
        grid: LevelGrid,
        margin_m: f64,
        zones: Vec<ZoneNe>,
    ) -> Self {
        let (level_m, base_m) = (grid.step_m, grid.base_m);
        let mut delta = [[0isize; HEADINGS]; 2];
        for (p, row) in delta.iter_mut().enumerate() {
            for (h, d) in row.iter_mut().enumerate() {
                let (dq, dr) = STEP[h];
                let dw = dq + ((p as i32 + dr) >> 1);
                *d = dw as isize * win.ncols as isize + dr as isize;
            }
        }
        let n = win.ncells() * win.nlev;
        let mut lat = Lattice {
            win,
            cell_m,
            level_m,
            base_m,
            blocked: vec![false; n],
            masks: vec![0; n],
            delta,
            zones,
            cols: Divisor::new(win.ncols as u32),
            levs: Divisor::new(win.nlev as u32),
        };
        lat.rasterise(margin_m);
        lat.build_masks();
        lat
    }

    /// The cell at local index `cell`.
    pub fn hex_of(&self, cell: usize) -> Hex {
        let (row, col) = self.cols.div_rem(cell as u32);
        let (row, col) = (row as i32 + self.win.w0, col as i32 + self.win.c0);
        Hex::new(row - (col >> 1), col)
    }

    /// The local index of `h`, or `None` outside the window or in its border.
    pub fn cell_of(&self, h: Hex) -> Option<usize> {
        let col = i64::from(h.r) - i64::from(self.win.c0);
        let row = i64::from(h.q) + i64::from(h.r >> 1) - i64::from(self.win.w0);
        let b = BORDER as i64;
        let inside = (b..self.win.ncols as i64 - b).contains(&col)
            && (b..self.win.nrows as i64 - b).contains(&row);
        inside.then(|| row as usize * self.win.ncols + col as usize)
    }

    /// Index of the neighbour of `cell` one Straight along `h` (no bounds check needed for
    /// cells off the border).
    #[inline]
    pub fn step(&self, cell: usize, h: usize) -> usize {
        self.step_par(cell, (cell % self.win.ncols) & 1, h)
    }

    /// [`Lattice::step`] when the caller knows the column parity of `cell` (`r & 1` of its
    /// hex, as `c0` is even); avoids a division in the search loop.
    #[inline]
    pub fn step_par(&self, cell: usize, parity: usize, h: usize) -> usize {
        (cell as isize + self.delta[parity & 1][h]) as usize
    }

    /// The legal-Straight bits of `(cell, lev)` (bit h: a Straight along heading h is legal).
    #[inline]
    pub fn mask(&self, cell: usize, lev: usize) -> u16 {
        self.masks[cell * self.win.nlev + lev]
    }

    /// Altitude above home of global level `level`, m.
    pub fn alt_of_level_m(&self, level: i32) -> f64 {
        self.base_m + f64::from(level) * self.level_m
    }

    /// Altitude above home of level index `lev` (0-based in the window), m.
    pub fn level_alt_m(&self, lev: usize) -> f64 {
        self.base_m + f64::from(self.win.lmin + lev as i32) * self.level_m
    }

    /// Whether `(cell, lev)` is blocked.
    #[inline]
    pub fn is_blocked(&self, cell: usize, lev: usize) -> bool {
        self.blocked[lev * self.win.ncells() + cell]
    }

    /// The zones that block `(cell, lev)` (labels), for readable errors.
    pub fn blocking_zones(&self, cell: usize, lev: usize, margin_m: f64) -> Vec<String> {
        let p = self.hex_of(cell).to_ne_m(self.cell_m);
        let rad = circumradius_m(self.cell_m);
        let alt = self.level_alt_m(lev);
        let mut out: Vec<String> = self
            .zones
            .iter()
            .filter(|z| !z.inclusion && z.applies_at(alt, self.level_m, margin_m))
            .filter(|z| z.blocks_cell(p, rad, margin_m))
            .map(|z| z.label.clone())
            .collect();
        let incl: Vec<&ZoneNe> = self.zones.iter().filter(|z| z.inclusion).collect();
        let inside_any = incl.iter().any(|z| {
            z.applies_at(alt, self.level_m, margin_m) && z.contains_cell(p, rad, margin_m)
        });
        if !incl.is_empty() && !inside_any {
            out.push(format!("outside the allowed area ({})", incl[0].label));
        }
        out
    }

    fn cell_range(&self, bbox: (f64, f64, f64, f64), grow: f64) -> (usize, usize, usize, usize) {
        let col_m = self.cell_m * SQRT3 * 0.5;
        let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n);
        let c_lo =
            clamp(((bbox.1 - grow) / col_m).floor() - 1.0 - f64::from(self.win.c0), self.win.ncols);
        let c_hi =
            clamp(((bbox.3 + grow) / col_m).ceil() + 2.0 - f64::from(self.win.c0), self.win.ncols);
        let w_lo = clamp(
            ((bbox.0 - grow) / self.cell_m).floor() - 1.0 - f64::from(self.win.w0),
            self.win.nrows,
        );
        let w_hi = clamp(
            ((bbox.2 + grow) / self.cell_m).ceil() + 2.0 - f64::from(self.win.w0),
            self.win.nrows,
        );
        (c_lo, c_hi, w_lo, w_hi)
    }

    fn rasterise(&mut self, margin_m: f64) {
        let (ncols, nrows, nlev) = (self.win.ncols, self.win.nrows, self.win.nlev);
        let ncells = ncols * nrows;
        let rad = circumradius_m(self.cell_m);
        let alts: Vec<f64> = (0..nlev).map(|l| self.level_alt_m(l)).collect();
        let zones = std::mem::take(&mut self.zones);
        if zones.iter().any(|z| z.inclusion) {
            self.blocked.fill(true);
            for z in zones.iter().filter(|z| z.inclusion) {
                let (c_lo, c_hi, w_lo, w_hi) = self.cell_range(z.bbox_m(), 0.0);
                for cell in (w_lo..w_hi).flat_map(|w| (c_lo..c_hi).map(move |c| w * ncols + c)) {
                    let p = self.hex_of(cell).to_ne_m(self.cell_m);
                    if z.contains_cell(p, rad, margin_m) {
                        for (l, &alt) in alts.iter().enumerate() {
                            if z.applies_at(alt, self.level_m, margin_m) {
                                self.blocked[l * ncells + cell] = false;
                            }
                        }
                    }
                }
            }
        }
        for z in zones.iter().filter(|z| !z.inclusion) {
            let (c_lo, c_hi, w_lo, w_hi) = self.cell_range(z.bbox_m(), rad + margin_m);
            let levels: Vec<usize> =
                (0..nlev).filter(|&l| z.applies_at(alts[l], self.level_m, margin_m)).collect();
            for cell in (w_lo..w_hi).flat_map(|w| (c_lo..c_hi).map(move |c| w * ncols + c)) {
                if z.blocks_cell(self.hex_of(cell).to_ne_m(self.cell_m), rad, margin_m) {
                    for &l in &levels {
                        self.blocked[l * ncells + cell] = true;
                    }
                }
            }
        }
        self.zones = zones;
        for w in 0..nrows {
            for c in 0..ncols {
                if w < BORDER || w >= nrows - BORDER || c < BORDER || c >= ncols - BORDER {
                    let cell = w * ncols + c;
                    for l in 0..nlev {
                        self.blocked[l * ncells + cell] = true;
                    }
                }
            }
        }
    }

    /// Builds the masks level by level (written cell-major, `cell · nlev + level`); a level
    /// whose blocked cells equal the level below copies that level's masks.
    fn build_masks(&mut self) {
        let (ncells, nlev) = (self.win.ncells(), self.win.nlev);
        for l in 0..nlev {
            let layer = l * ncells..(l + 1) * ncells;
            if l > 0
                && self.blocked[layer.clone()] == self.blocked[layer.start - ncells..layer.start]
            {
                for cell in self.masks.chunks_exact_mut(nlev) {
                    cell[l] = cell[l - 1];
                }
                continue;
            }
            self.build_level_masks(l);
        }
    }

    /// Masks of level `l`: a move along `h` is legal when the target is free and, for a
    /// diagonal, both flanking edge neighbours are free.
    fn build_level_masks(&mut self, l: usize) {
        const EVEN: u32 = 0b0101_0101_0101;
        let (ncols, nrows, nlev) = (self.win.ncols, self.win.nrows, self.win.nlev);
        let base = l * ncols * nrows;
        let blocked = &self.blocked[base..base + ncols * nrows];
        for w in BORDER..nrows.saturating_sub(BORDER) {
            for c in BORDER..ncols.saturating_sub(BORDER) {
                let cell = w * ncols + c;
                if blocked[cell] {
                    continue;
                }
                let d = &self.delta[c & 1];
                let mut nb = 0u32;
                for (h, &dh) in d.iter().enumerate() {
                    nb |= u32::from(!blocked[(cell as isize + dh) as usize]) << h;
                }
                let rot_l = ((nb << 1) | (nb >> 11)) & 0xFFF; // bit h = neighbour h − 1
                let rot_r = ((nb >> 1) | (nb << 11)) & 0xFFF; // bit h = neighbour h + 1
                self.masks[cell * nlev + l] = (nb & (EVEN | (rot_l & rot_r))) as u16;
            }
        }
    }
}
