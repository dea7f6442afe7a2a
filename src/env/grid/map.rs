//! ASCII grid maps: parsing, validation, and the precomputed tables the grid
//! engine steps on.
//!
//! # Format
//!
//! One text row per grid row, top row first; every row has the same number of
//! characters (trailing whitespace is ignored). Lines starting with `;` are
//! comments and may appear anywhere (use them for a legend); blank lines are
//! allowed only before and after the grid. Characters shared by every game:
//!
//! | char | tile |
//! |---|---|
//! | `#` | wall (impassable) |
//! | `~` | water (impassable) |
//! | `.` | floor |
//! | `S` | the start tile (floor); exactly one |
//!
//! Each game adds its own item letters (a [`TileDef`] legend). Anything else
//! is an error naming the line and column.
//!
//! # Coordinates
//!
//! `x` is the column counted from the left, `y` the row counted from the
//! **bottom** (the file's last grid row is `y = 0`), so `up` increases `y` and
//! the map draws the right way up in a y-up plot. Cells outside the map count
//! as walls.
//!
//! # Tables
//!
//! Only passable cells reachable from `S` get a cell id (in reading order), so
//! tabular indices cover no wall or unreachable cell. Every item tile must be
//! reachable; a floor area cut off from `S` is simply not indexed.

use crate::error::ConfigError;

/// Wall character.
pub const WALL: char = '#';
/// Water character (impassable, drawn differently from walls).
pub const WATER: char = '~';
/// Floor character.
pub const FLOOR: char = '.';
/// Start tile character (a floor tile).
pub const START: char = 'S';
/// Comment lines start with this.
pub const COMMENT: char = ';';
/// Largest width and height of a map.
pub const MAX_SIDE: usize = 1000;

/// Movement directions in action order: `up, right, down, left`.
pub const DIRECTIONS: [(i64, i64); 4] = [(0, 1), (1, 0), (0, -1), (-1, 0)];

/// No cell at this position (wall, water, outside, or unreachable).
pub const NO_CELL: u32 = u32::MAX;

/// One item letter of a game's legend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileDef {
    /// The map character.
    pub ch: char,
    /// The game's tile kind (>= 1; 0 is plain floor).
    pub kind: u8,
    /// Name used in messages and as the scene marker.
    pub name: &'static str,
}

/// What lies on a cell: `kind` 0 is plain floor; otherwise a game tile, and
/// `index` numbers the tiles of that kind in reading order (from 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tile {
    pub kind: u8,
    pub index: u8,
}

/// An item tile as found on the map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Item {
    pub kind: u8,
    pub index: u8,
    pub cell: u32,
    pub x: u16,
    pub y: u16,
    /// 1-based line and column in the map text.
    pub line: usize,
    pub column: usize,
}

/// A parsed, validated map.
#[derive(Clone, Debug, PartialEq)]
pub struct Map {
    /// The map's name as given in the environment file.
    pub name: String,
    pub width: usize,
    pub height: usize,
    /// Cell id → `(x, y)`.
    pub coords: Vec<(u16, u16)>,
    /// `y * width + x` → cell id, or [`NO_CELL`].
    pub cell_at: Vec<u32>,
    /// Neighbour table: `next[cell][dir]` for `dir` in `up, right, down,
    /// left`; moving into a wall, water or the map edge stays in place.
    pub next: Vec<[u32; 4]>,
    /// Cell id → tile.
    pub tiles: Vec<Tile>,
    /// Cell id of `S`.
    pub start: u32,
    /// Plain floor cells (including `S`), the candidates for random starts.
    pub floor_cells: Vec<u32>,
    /// Item tiles in reading order.
    pub items: Vec<Item>,
    /// Impassable tiles `(x, y, char)` for drawing.
    pub blocked: Vec<(u16, u16, char)>,
}

impl Map {
    /// Number of indexed (reachable passable) cells.
    pub fn n_cells(&self) -> usize {
        self.coords.len()
    }

    /// The cell at integer coordinates, if indexed.
    #[inline]
    pub fn cell(&self, x: i64, y: i64) -> Option<u32> {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        let c = self.cell_at[y as usize * self.width + x as usize];
        (c != NO_CELL).then_some(c)
    }

    /// Items of one kind, in reading order.
    pub fn items_of(&self, kind: u8) -> impl Iterator<Item = &Item> {
        self.items.iter().filter(move |i| i.kind == kind)
    }

    /// Number of items of one kind.
    pub fn count(&self, kind: u8) -> usize {
        self.items_of(kind).count()
    }

    /// `map `name`, line L, column C` for messages.
    pub fn at(&self, line: usize, column: usize) -> String {
        format!("map `{}`, line {line}, column {column}", self.name)
    }
}

/// Parses `text` (the map called `name`) with a game's item `legend`.
/// Errors are [`ConfigError`]s for `file` / `key` (the setting that named the
/// map, e.g. `target.map`) that give the line and column.
pub fn parse(
    text: &str,
    name: &str,
    legend: &[TileDef],
    file: &str,
    key: &str,
) -> Result<Map, ConfigError> {
    let fail = |msg: String| ConfigError::new(file, key, format!("map `{name}`: {msg}"));
    let allowed = || {
        let mut s = format!("`{WALL}` wall, `{WATER}` water, `{FLOOR}` floor, `{START}` start");
        for d in legend {
            s.push_str(&format!(", `{}` {}", d.ch, d.name));
        }
        s
    };

    // Grid rows with their 1-based line numbers; comments dropped, blank
    // lines trimmed at both ends.
    let mut rows: Vec<(usize, Vec<char>)> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.starts_with(COMMENT))
        .map(|(i, l)| (i + 1, l.trim_end().chars().collect()))
        .collect();
    while rows.last().is_some_and(|(_, r)| r.is_empty()) {
        rows.pop();
    }
    let first = rows.iter().position(|(_, r)| !r.is_empty());
    let rows = match first {
        Some(f) => rows.split_off(f),
        None => return Err(fail("the map has no grid rows".into())),
    };
    let (line0, width) = (rows[0].0, rows[0].1.len());
    let height = rows.len();
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(fail(format!(
            "the map is {width}x{height}; at most {MAX_SIDE}x{MAX_SIDE} is supported"
        )));
    }
    for (line, r) in &rows {
        if r.len() != width {
            return Err(fail(format!(
                "line {line}: ragged row: it has {} characters, but the first grid row (line {line0}) has {width}; all rows must have the same width{}",
                r.len(),
                if r.is_empty() { " (blank lines are only allowed before and after the grid)" } else { "" }
            )));
        }
    }

    // Classify every character.
    #[derive(Clone, Copy, PartialEq)]
    enum Raw {
        Blocked(char),
        Floor,
        Item(u8),
    }
    let mut raw = vec![Raw::Floor; width * height];
    let mut start: Option<(usize, usize, usize, usize)> = None; // (x, y, line, col)
    for (row, (line, r)) in rows.iter().enumerate() {
        let y = height - 1 - row;
        for (col, &ch) in r.iter().enumerate() {
            let cell = match ch {
                WALL | WATER => Raw::Blocked(ch),
                FLOOR => Raw::Floor,
                START => {
                    if let Some((_, _, l, c)) = start {
                        return Err(fail(format!(
                            "line {line}, column {}: a second start `{START}` (the first is at line {l}, column {c}); a map has exactly one",
                            col + 1
                        )));
                    }
                    start = Some((col, y, *line, col + 1));
                    Raw::Floor
                }
                _ => match legend.iter().find(|d| d.ch == ch) {
                    Some(d) => Raw::Item(d.kind),
                    None => {
                        return Err(fail(format!(
                            "line {line}, column {}: unknown character `{}`; allowed: {}",
                            col + 1,
                            ch.escape_default(),
                            allowed()
                        )))
                    }
                },
            };
            raw[y * width + col] = cell;
        }
    }
    let Some((sx, sy, sline, scol)) = start else {
        return Err(fail(format!(
            "no start tile `{START}`; a map has exactly one"
        )));
    };

    // Flood fill from the start over passable tiles.
    let passable = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < width
            && (y as usize) < height
            && !matches!(raw[y as usize * width + x as usize], Raw::Blocked(_))
    };
    let mut reach = vec![false; width * height];
    let mut stack = vec![(sx as i64, sy as i64)];
    reach[sy * width + sx] = true;
    while let Some((x, y)) = stack.pop() {
        for (dx, dy) in DIRECTIONS {
            let (nx, ny) = (x + dx, y + dy);
            if passable(nx, ny) && !reach[ny as usize * width + nx as usize] {
                reach[ny as usize * width + nx as usize] = true;
                stack.push((nx, ny));
            }
        }
    }

    // Cell ids in reading order (top row first).
    let mut cell_at = vec![NO_CELL; width * height];
    let mut coords = Vec::new();
    let mut tiles = Vec::new();
    let mut floor_cells = Vec::new();
    let mut items = Vec::new();
    let mut blocked = Vec::new();
    let mut per_kind = [0u16; 256];
    for (row, (line, _)) in rows.iter().enumerate() {
        let y = height - 1 - row;
        for x in 0..width {
            let i = y * width + x;
            match raw[i] {
                Raw::Blocked(ch) => {
                    blocked.push((x as u16, y as u16, ch));
                    continue;
                }
                Raw::Item(kind) if !reach[i] => {
                    let name_of = legend
                        .iter()
                        .find(|d| d.kind == kind)
                        .map_or("item", |d| d.name);
                    let ch = legend.iter().find(|d| d.kind == kind).map_or('?', |d| d.ch);
                    return Err(fail(format!(
                        "line {line}, column {}: the {name_of} `{ch}` cannot be reached from the start `{START}` (line {sline}, column {scol}); walls `{WALL}` and water `{WATER}` block the way",
                        x + 1
                    )));
                }
                _ if !reach[i] => continue,
                _ => {}
            }
            let id = coords.len() as u32;
            cell_at[i] = id;
            coords.push((x as u16, y as u16));
            match raw[i] {
                Raw::Item(kind) => {
                    let index = per_kind[kind as usize];
                    if index > u8::MAX as u16 {
                        return Err(fail(format!(
                            "line {line}, column {}: more than 256 tiles of one kind",
                            x + 1
                        )));
                    }
                    per_kind[kind as usize] += 1;
                    tiles.push(Tile {
                        kind,
                        index: index as u8,
                    });
                    items.push(Item {
                        kind,
                        index: index as u8,
                        cell: id,
                        x: x as u16,
                        y: y as u16,
                        line: *line,
                        column: x + 1,
                    });
                }
                _ => {
                    tiles.push(Tile::default());
                    floor_cells.push(id);
                }
            }
        }
    }

    let next = coords
        .iter()
        .enumerate()
        .map(|(id, &(x, y))| {
            DIRECTIONS.map(|(dx, dy)| {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if passable(nx, ny) {
                    cell_at[ny as usize * width + nx as usize]
                } else {
                    id as u32
                }
            })
        })
        .collect();

    Ok(Map {
        name: name.to_string(),
        width,
        height,
        start: cell_at[sy * width + sx],
        coords,
        cell_at,
        next,
        tiles,
        floor_cells,
        items,
        blocked,
    })
}

/// Shortest-path distances (in moves) from `from` to every cell, over the
/// neighbour table; used to report map statistics and by tests.
pub fn distances(map: &Map, from: u32) -> Vec<u32> {
    let mut d = vec![u32::MAX; map.n_cells()];
    let mut queue = std::collections::VecDeque::new();
    d[from as usize] = 0;
    queue.push_back(from);
    while let Some(c) = queue.pop_front() {
        for &n in &map.next[c as usize] {
            if d[n as usize] == u32::MAX {
                d[n as usize] = d[c as usize] + 1;
                queue.push_back(n);
            }
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEGEND: &[TileDef] = &[TileDef {
        ch: 'K',
        kind: 1,
        name: "key",
    }];

    fn p(text: &str) -> Result<Map, ConfigError> {
        parse(text, "m.txt", LEGEND, "f.toml", "target.map")
    }

    #[test]
    fn coordinates_are_y_up_and_walls_block() {
        let m = p("; legend\n#####\n#S.K#\n#.#.#\n#####\n").unwrap();
        assert_eq!((m.width, m.height), (5, 4));
        let (sx, sy) = m.coords[m.start as usize];
        assert_eq!((sx, sy), (1, 2));
        // up from S is a wall: stay; down goes to y = 1.
        assert_eq!(m.next[m.start as usize][0], m.start);
        let down = m.next[m.start as usize][2];
        assert_eq!(m.coords[down as usize], (1, 1));
        assert_eq!(m.items.len(), 1);
        assert_eq!((m.items[0].line, m.items[0].column), (3, 4)); // the comment is line 1
        assert_eq!(m.n_cells(), 5);
    }

    #[test]
    fn unreachable_floor_is_not_indexed() {
        let m = p("#####\n#S#.#\n#####\n").unwrap();
        assert_eq!(m.n_cells(), 1);
        assert_eq!(m.cell(3, 1), None);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = p("####\n#SX#\n####\n").unwrap_err();
        assert_eq!(e.key, "target.map");
        assert!(e.message.contains("line 2, column 3"), "{e}");
        assert!(e.message.contains("unknown character `X`"), "{e}");
        let e = p("####\n#S.#\n###\n").unwrap_err();
        assert!(e.message.contains("line 3: ragged row"), "{e}");
        let e = p("####\n#..#\n####\n").unwrap_err();
        assert!(e.message.contains("no start"), "{e}");
        let e = p("####\n#SS#\n####\n").unwrap_err();
        assert!(e.message.contains("second start"), "{e}");
        let e = p("#####\n#S#K#\n#####\n").unwrap_err();
        assert!(e.message.contains("line 2, column 4"), "{e}");
        assert!(e.message.contains("cannot be reached"), "{e}");
        let e = p("; only a comment\n\n").unwrap_err();
        assert!(e.message.contains("no grid rows"), "{e}");
    }

    #[test]
    fn distances_follow_corridors() {
        let m = p("#######\n#S...K#\n#######\n").unwrap();
        let d = distances(&m, m.start);
        assert_eq!(d[m.items[0].cell as usize], 4);
    }
}
