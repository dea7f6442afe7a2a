//! Environment files and maps embedded in the binary, so the tool runs with
//! no files present.

/// Built-in environment files, by name.
pub const ENV_FILES: &[(&str, &str)] = &[
    (
        "blind_craftsman",
        include_str!("../envs/blind_craftsman.toml"),
    ),
    ("dungeon_quest", include_str!("../envs/dungeon_quest.toml")),
    ("mountain_car", include_str!("../envs/mountain_car.toml")),
    (
        "mountain_car_collection",
        include_str!("../envs/mountain_car_collection.toml"),
    ),
    (
        "warehouse_robotics",
        include_str!("../envs/warehouse_robotics.toml"),
    ),
];

/// Built-in ASCII maps (`assets/maps/`), by file name.
pub const MAPS: &[(&str, &str)] = &[
    (
        "blind_craftsman_source.txt",
        include_str!("../assets/maps/blind_craftsman_source.txt"),
    ),
    (
        "blind_craftsman_target.txt",
        include_str!("../assets/maps/blind_craftsman_target.txt"),
    ),
    (
        "dungeon_quest_source.txt",
        include_str!("../assets/maps/dungeon_quest_source.txt"),
    ),
    (
        "dungeon_quest_target.txt",
        include_str!("../assets/maps/dungeon_quest_target.txt"),
    ),
    (
        "warehouse_source.txt",
        include_str!("../assets/maps/warehouse_source.txt"),
    ),
    (
        "warehouse_target.txt",
        include_str!("../assets/maps/warehouse_target.txt"),
    ),
];

/// The built-in file called `name` (with or without `.toml`).
pub fn env_file(name: &str) -> Option<(&'static str, &'static str)> {
    let n = name.strip_suffix(".toml").unwrap_or(name);
    ENV_FILES.iter().find(|(k, _)| *k == n).copied()
}

pub fn env_names() -> Vec<&'static str> {
    ENV_FILES.iter().map(|(k, _)| *k).collect()
}

/// A built-in map by file name (with or without a leading `assets/maps/`).
pub fn map(name: &str) -> Option<&'static str> {
    let n = name.strip_prefix("assets/maps/").unwrap_or(name);
    MAPS.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)
}

pub fn map_names() -> Vec<&'static str> {
    MAPS.iter().map(|(k, _)| *k).collect()
}
