//! ASCII warehouse layouts: parsing, validation and the geometry derived from them.
//!
//! Legend (one character per cell, rows top = north):
//!
//! | char | cell |
//! |---|---|
//! | `#` | wall (static box) |
//! | `H` | shelf / storage rack (static box) |
//! | `.` | floor |
//! | `R` | robot start (floor) |
//! | `S` | scanner rack: where the scanner is taken (label `scanner`) |
//! | `I` | inventory scan point (label `scan`) |
//! | `C` | charging station (label `charging_station`) |
//! | `P` | item pickup (label `item`) |
//! | `D` | shipping dock (label `deliver`) |
//!
//! A map is a rectangle of 3 to 64 rows and columns, enclosed by walls (`#`
//! on every border cell), with exactly one of each of `R S I C P D`, every
//! station reachable from `R` through 4-connected free cells. Trailing
//! whitespace and blank lines at the end are ignored.
//!
//! Coordinates: cell `(i, j)` has column `i` (x, east) and row `j` counted
//! from the bottom (y, north); text row `r` of a map with `h` rows is `j = h − 1 − r`.

use std::collections::VecDeque;

/// Largest map side, in cells.
pub const MAX_SIDE: usize = 64;
/// Smallest map side, in cells (one floor cell inside the walls).
pub const MIN_SIDE: usize = 3;

/// The five workflow stations, in workflow order. The discriminant is the
/// station's label id (see [`super::LABELS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Station {
    /// `S`: take the scanner.
    Scanner = 0,
    /// `I`: scan the inventory.
    Scan = 1,
    /// `C`: charging station (return the scanner; recharges the battery).
    Charger = 2,
    /// `P`: collect the item.
    Item = 3,
    /// `D`: shipping dock (deliver the item).
    Dock = 4,
}

impl Station {
    /// All stations in workflow (and label-id) order.
    pub const ALL: [Station; 5] = [
        Station::Scanner,
        Station::Scan,
        Station::Charger,
        Station::Item,
        Station::Dock,
    ];

    /// The map character.
    pub fn letter(self) -> char {
        match self {
            Station::Scanner => 'S',
            Station::Scan => 'I',
            Station::Charger => 'C',
            Station::Item => 'P',
            Station::Dock => 'D',
        }
    }

    /// The label emitted while the robot is on this station.
    pub fn label(self) -> &'static str {
        super::LABELS[self as usize]
    }

    fn from_letter(c: char) -> Option<Station> {
        Station::ALL.into_iter().find(|s| s.letter() == c)
    }
}

/// What occupies one cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    Floor,
    Wall,
    Shelf,
    Start,
    Station(Station),
}

impl Cell {
    /// Walls and shelves are static colliders; everything else is floor.
    pub fn is_blocked(self) -> bool {
        matches!(self, Cell::Wall | Cell::Shelf)
    }
}

/// A validated layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Map {
    /// Columns (x extent in cells).
    pub width: usize,
    /// Rows (y extent in cells).
    pub height: usize,
    /// `cells[j * width + i]`, `j` counted from the bottom.
    cells: Vec<Cell>,
    /// Start cell `(i, j)`.
    pub start: (usize, usize),
    /// Cell of each station, indexed by `Station as usize`.
    pub stations: [(usize, usize); 5],
}

/// An axis-aligned block of blocked cells `[i0, i1) × [j0, j1)` (cell units).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    pub i0: usize,
    pub j0: usize,
    pub i1: usize,
    pub j1: usize,
}

impl Map {
    /// Parses and validates `text`. The error is a message with line and
    /// column (1-based) when it concerns one character.
    pub fn parse(text: &str) -> Result<Map, String> {
        let mut lines: Vec<&str> = text.lines().map(|l| l.trim_end()).collect();
        while lines.last().is_some_and(|l| l.is_empty()) {
            lines.pop();
        }
        let height = lines.len();
        if !(MIN_SIDE..=MAX_SIDE).contains(&height) {
            return Err(format!(
                "the map has {height} rows; allowed: {MIN_SIDE} to {MAX_SIDE}"
            ));
        }
        let width = lines[0].chars().count();
        if !(MIN_SIDE..=MAX_SIDE).contains(&width) {
            return Err(format!(
                "line 1 has {width} columns; allowed: {MIN_SIDE} to {MAX_SIDE}"
            ));
        }
        let mut cells = vec![Cell::Floor; width * height];
        let mut start = None;
        let mut stations: [Option<(usize, usize)>; 5] = [None; 5];
        for (r, line) in lines.iter().enumerate() {
            let n = line.chars().count();
            if n != width {
                return Err(format!(
                    "line {} has {n} columns but line 1 has {width}: the map must be a rectangle",
                    r + 1
                ));
            }
            let j = height - 1 - r;
            for (i, ch) in line.chars().enumerate() {
                let at = format!("line {}, column {}", r + 1, i + 1);
                let cell = match ch {
                    '#' => Cell::Wall,
                    'H' => Cell::Shelf,
                    '.' => Cell::Floor,
                    'R' => Cell::Start,
                    c => match Station::from_letter(c) {
                        Some(s) => Cell::Station(s),
                        None => {
                            return Err(format!(
                                "{at}: unknown character `{}`; allowed: `#` wall, `H` shelf, `.` floor, \
                                 `R` robot start, `S` scanner, `I` scan point, `C` charging station, \
                                 `P` item, `D` shipping dock",
                                c.escape_default()
                            ))
                        }
                    },
                };
                let border = r == 0 || r + 1 == height || i == 0 || i + 1 == width;
                if border && cell != Cell::Wall {
                    return Err(format!(
                        "{at}: `{ch}` on the border; the map must be enclosed by walls (`#`)"
                    ));
                }
                match cell {
                    Cell::Start => {
                        if start.is_some() {
                            return Err(format!(
                                "{at}: a second robot start `R`; exactly one is allowed"
                            ));
                        }
                        start = Some((i, j));
                    }
                    Cell::Station(s) => {
                        if stations[s as usize].is_some() {
                            return Err(format!(
                                "{at}: a second `{ch}` ({}); exactly one is allowed",
                                s.label()
                            ));
                        }
                        stations[s as usize] = Some((i, j));
                    }
                    _ => {}
                }
                cells[j * width + i] = cell;
            }
        }
        let start = start.ok_or("the map has no robot start `R`")?;
        let mut found = [(0, 0); 5];
        for s in Station::ALL {
            found[s as usize] = stations[s as usize].ok_or_else(|| {
                format!(
                    "the map has no `{}` ({} station); exactly one is required",
                    s.letter(),
                    s.label()
                )
            })?;
        }
        let map = Map {
            width,
            height,
            cells,
            start,
            stations: found,
        };
        let reach = map.reachable_from(start);
        for s in Station::ALL {
            let (i, j) = found[s as usize];
            if !reach[j * width + i] {
                return Err(format!(
                    "line {}, column {}: `{}` ({}) cannot be reached from the robot start `R`",
                    height - j,
                    i + 1,
                    s.letter(),
                    s.label()
                ));
            }
        }
        Ok(map)
    }

    /// The cell at `(i, j)`.
    pub fn cell(&self, i: usize, j: usize) -> Cell {
        self.cells[j * self.width + i]
    }

    /// Whether `(i, j)` is a wall or shelf.
    pub fn is_blocked(&self, i: usize, j: usize) -> bool {
        self.cell(i, j).is_blocked()
    }

    /// The station at `(i, j)`, if any.
    pub fn station_at(&self, i: usize, j: usize) -> Option<Station> {
        match self.cell(i, j) {
            Cell::Station(s) => Some(s),
            _ => None,
        }
    }

    /// The cell of a station.
    pub fn station(&self, s: Station) -> (usize, usize) {
        self.stations[s as usize]
    }

    /// Free cells reachable from `from` by 4-connected moves.
    pub fn reachable_from(&self, from: (usize, usize)) -> Vec<bool> {
        let mut seen = vec![false; self.cells.len()];
        let mut queue = VecDeque::from([from]);
        seen[from.1 * self.width + from.0] = true;
        while let Some((i, j)) = queue.pop_front() {
            let next = [
                (i + 1, j),
                (i.wrapping_sub(1), j),
                (i, j + 1),
                (i, j.wrapping_sub(1)),
            ];
            for (a, b) in next {
                if a < self.width && b < self.height && !self.is_blocked(a, b) {
                    let k = b * self.width + a;
                    if !seen[k] {
                        seen[k] = true;
                        queue.push_back((a, b));
                    }
                }
            }
        }
        seen
    }

    /// Length of the shortest 4-connected path between two free cells, if any.
    pub fn path_length(&self, from: (usize, usize), to: (usize, usize)) -> Option<usize> {
        let mut dist = vec![usize::MAX; self.cells.len()];
        let mut queue = VecDeque::from([from]);
        dist[from.1 * self.width + from.0] = 0;
        while let Some((i, j)) = queue.pop_front() {
            let d = dist[j * self.width + i];
            if (i, j) == to {
                return Some(d);
            }
            for (a, b) in [
                (i + 1, j),
                (i.wrapping_sub(1), j),
                (i, j + 1),
                (i, j.wrapping_sub(1)),
            ] {
                if a < self.width && b < self.height && !self.is_blocked(a, b) {
                    let k = b * self.width + a;
                    if dist[k] == usize::MAX {
                        dist[k] = d + 1;
                        queue.push_back((a, b));
                    }
                }
            }
        }
        None
    }

    /// Cell moves of the shortest workflow route `R → S → I → C → P → D`.
    pub fn shortest_route(&self) -> usize {
        let mut at = self.start;
        let mut total = 0;
        for s in Station::ALL {
            let to = self.station(s);
            total += self.path_length(at, to).expect("validated: reachable");
            at = to;
        }
        total
    }

    /// Blocked cells merged into few rectangles (row runs, then identical runs
    /// of consecutive rows), so that walls are smooth for the robot and cheap
    /// for the broad phase.
    pub fn blocks(&self) -> Vec<Block> {
        let mut done: Vec<Block> = Vec::new();
        let mut open: Vec<Block> = Vec::new();
        for j in 0..self.height {
            let mut runs = Vec::new();
            let mut i = 0;
            while i < self.width {
                if self.is_blocked(i, j) {
                    let i0 = i;
                    while i < self.width && self.is_blocked(i, j) {
                        i += 1;
                    }
                    runs.push((i0, i));
                } else {
                    i += 1;
                }
            }
            let mut next_open = Vec::new();
            for (i0, i1) in runs {
                if let Some(k) = open.iter().position(|b| b.i0 == i0 && b.i1 == i1) {
                    let mut b = open.swap_remove(k);
                    b.j1 = j + 1;
                    next_open.push(b);
                } else {
                    next_open.push(Block {
                        i0,
                        j0: j,
                        i1,
                        j1: j + 1,
                    });
                }
            }
            done.append(&mut open);
            open = next_open;
        }
        done.append(&mut open);
        done.sort_by_key(|b| (b.j0, b.i0));
        done
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "#######\n#R.S.I#\n#.H.H.#\n#C.P.D#\n#######\n";

    #[test]
    fn parses_orientation_and_stations() {
        let m = Map::parse(SMALL).unwrap();
        assert_eq!((m.width, m.height), (7, 5));
        assert_eq!(m.start, (1, 3), "text row 1 is j = 3 (north up)");
        assert_eq!(m.station(Station::Scanner), (3, 3));
        assert_eq!(m.station(Station::Dock), (5, 1));
        assert_eq!(m.cell(2, 2), Cell::Shelf);
        assert!(m.is_blocked(0, 0) && !m.is_blocked(1, 1));
        // R→S 2, S→I 2, I→C 6, C→P 2, P→D 2.
        assert_eq!(m.shortest_route(), 14);
    }

    #[test]
    fn blocks_cover_exactly_the_blocked_cells() {
        let m = Map::parse(SMALL).unwrap();
        let mut covered = vec![0; m.width * m.height];
        for b in m.blocks() {
            for j in b.j0..b.j1 {
                for i in b.i0..b.i1 {
                    covered[j * m.width + i] += 1;
                }
            }
        }
        for j in 0..m.height {
            for i in 0..m.width {
                let want = usize::from(m.is_blocked(i, j));
                assert_eq!(covered[j * m.width + i], want, "cell ({i}, {j})");
            }
        }
        assert!(m.blocks().len() <= 6, "{:?}", m.blocks());
    }

    #[test]
    fn rejections() {
        let bad = |t: &str| Map::parse(t).unwrap_err();
        assert!(bad("#####\n#R.S#\n#ICPD\n#####").contains("border"));
        assert!(bad("######\n#RSIC#\n#PD#\n######").contains("rectangle"));
        assert!(bad("#######\n#RxSIC#\n#P...D#\n#######").contains("unknown character `x`"));
        assert!(bad("#######\n#RRSIC#\n#P...D#\n#######").contains("second robot start"));
        assert!(bad("#######\n#..SIC#\n#P...D#\n#######").contains("no robot start"));
        assert!(bad("#######\n#R.SIC#\n#P....#\n#######").contains("no `D`"));
        let e = bad("#######\n#R.SIC#\n#####H#\n#P..D.#\n#######");
        assert!(e.contains("cannot be reached"), "{e}");
        assert!(bad("##\n##").contains("rows"));
    }
}
