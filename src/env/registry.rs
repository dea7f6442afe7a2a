//! The built-in environments, one row each: name (= `env.kind`), the embedded
//! environment file, the maps it embeds, and the constructor that parses both
//! variants of a file of that kind. Everything else (the kinds a file may
//! name, the built-in files and maps, `cadent envs`) is read from these rows,
//! so adding an environment adds one row here (see
//! `docs/ADDING_AN_ENVIRONMENT.md`).

use crate::env::context::{BuiltinMaps, EnvContext};
use crate::env::variants::factory;
use crate::env::variants::EnvFactory;
use crate::error::{ConfigError, Result};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// One built-in environment.
pub struct Environment {
    /// The kind's name (`env.kind` in a file) and the built-in file's name
    /// (`envs/<name>.toml`).
    pub name: &'static str,
    /// `envs/<name>.toml`, embedded.
    pub file: &'static str,
    /// The maps the built-in file names, `(file name, text)`, embedded from
    /// `assets/maps/` (any file of any kind may use them by name).
    pub maps: &'static [(&'static str, &'static str)],
    /// The Gymnasium id the Python package registers it under
    /// (`cadent/<Name>-v<version>`).
    pub gym_id: &'static str,
    /// Parses and validates both variants of a file of this kind.
    pub parse: Parse,
    /// Rough cost of one learning step (environment step and update), in
    /// nanoseconds: only used to start the longest runs first.
    pub step_cost_ns: f64,
    /// The context features a generated instance samples (the physics
    /// worlds' gravity, mass, ...; empty for the grid worlds and the classic
    /// car): they enable the context splits of `[instances]`
    /// ([`crate::env::generate::splits`]) and the Python `context_in_obs`.
    pub context: &'static [&'static str],
    /// Whether a file of this kind may select generated instances
    /// (`[generator]`, `<variant>.instance`, and so `teacher.instances`).
    pub generator: bool,
}

/// An environment's constructor: both variants of a file, validated, as a factory.
pub type Parse = fn(&EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError>;

/// `("name.txt", <assets/maps/name.txt>)`.
macro_rules! map {
    ($file:literal) => {
        ($file, include_str!(concat!("../../assets/maps/", $file)))
    };
}

/// The built-in environments, one row each. The row order is the order of
/// [`EnvKind::ALL`] (kinds in messages and `cadent envs`).
pub const ENVIRONMENTS: &[Environment] = &[
    // Grid world: wood, factory, tools, home (paper §5).
    Environment {
        name: "blind_craftsman",
        file: include_str!("../../envs/blind_craftsman.toml"),
        maps: &[
            map!("blind_craftsman_source.txt"),
            map!("blind_craftsman_target.txt"),
            // The misleading-teacher study's source (docs/METHODS.md §12).
            map!("blind_craftsman_source_swapped.txt"),
        ],
        gym_id: "cadent/BlindCraftsman-v0",
        parse: |ctx| factory(super::blind_craftsman::parse(ctx)),
        step_cost_ns: 60.0,
        context: &[],
        generator: true,
    },
    // Grid maze: key, chest/sword, shield, dragon (paper §5).
    Environment {
        name: "dungeon_quest",
        file: include_str!("../../envs/dungeon_quest.toml"),
        maps: &[
            map!("dungeon_quest_source.txt"),
            map!("dungeon_quest_target.txt"),
            // The misleading-teacher study's source (docs/METHODS.md §12).
            map!("dungeon_quest_source_moved.txt"),
        ],
        gym_id: "cadent/DungeonQuest-v0",
        parse: |ctx| factory(super::dungeon_quest::parse(ctx)),
        step_cost_ns: 60.0,
        context: &[],
        generator: true,
    },
    // rapier2d rover on hilly terrain collecting parts (paper §5).
    Environment {
        name: "mountain_car_collection",
        file: include_str!("../../envs/mountain_car_collection.toml"),
        maps: &[],
        gym_id: "cadent/MountainCarCollection-v0",
        parse: |ctx| factory(super::mountain_car_collection::parse(ctx)),
        step_cost_ns: 13000.0,
        context: super::mountain_car_collection::generator::CONTEXT,
        generator: true,
    },
    // rapier2d top-down robot in a warehouse (paper §5).
    Environment {
        name: "warehouse_robotics",
        file: include_str!("../../envs/warehouse_robotics.toml"),
        maps: &[
            map!("warehouse_source.txt"),
            map!("warehouse_target.txt"),
            // The misleading-teacher study's source (docs/METHODS.md §12).
            map!("warehouse_source_mirrored.txt"),
        ],
        gym_id: "cadent/WarehouseRobotics-v0",
        parse: |ctx| factory(super::warehouse_robotics::parse(ctx)),
        step_cost_ns: 20000.0,
        context: super::warehouse_robotics::generator::CONTEXT,
        generator: true,
    },
    // Gymnasium MountainCar-v0, exactly.
    Environment {
        name: "mountain_car",
        file: include_str!("../../envs/mountain_car.toml"),
        maps: &[],
        gym_id: "cadent/MountainCar-v0",
        parse: |ctx| factory(super::mountain_car::parse(ctx)),
        step_cost_ns: 90.0,
        context: &[],
        generator: false,
    },
];

/// Which simulator an environment file configures (`env.kind`): a row of
/// [`ENVIRONMENTS`]. Serialized as its name.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct EnvKind(u8);

const N: usize = ENVIRONMENTS.len();
const _: () = assert!(N <= u8::MAX as usize, "EnvKind holds a row index in a u8");

/// Every kind's name, in row order (what an unknown `env.kind` is told).
const NAMES: [&str; N] = {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = ENVIRONMENTS[i].name;
        i += 1;
    }
    names
};

impl EnvKind {
    /// Every kind, in row order.
    pub const ALL: [EnvKind; N] = {
        let mut all = [EnvKind(0); N];
        let mut i = 0;
        while i < N {
            all[i] = EnvKind(i as u8);
            i += 1;
        }
        all
    };

    /// The kind called `name`.
    pub fn from_name(name: &str) -> Option<EnvKind> {
        NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| EnvKind(i as u8))
    }

    /// Its row.
    pub fn environment(self) -> &'static Environment {
        &ENVIRONMENTS[self.0 as usize]
    }

    pub fn name(self) -> &'static str {
        self.environment().name
    }
}

impl std::fmt::Debug for EnvKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "EnvKind({})", self.name())
    }
}

impl Serialize for EnvKind {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_unit_variant("EnvKind", self.0 as u32, self.name())
    }
}

/// Read as a unit variant of an enum whose variants are the row names, so a
/// file sees exactly what a derived enum would accept and report (`unknown
/// variant `x`, expected one of ...`).
impl<'de> Deserialize<'de> for EnvKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::{self, EnumAccess, Unexpected, VariantAccess, Visitor};
        struct Name(EnvKind);
        impl<'de> Deserialize<'de> for Name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
                struct V;
                impl Visitor<'_> for V {
                    type Value = Name;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        f.write_str("variant identifier")
                    }
                    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Name, E> {
                        match usize::try_from(v) {
                            Ok(i) if i < N => Ok(Name(EnvKind(i as u8))),
                            _ => Err(E::invalid_value(
                                Unexpected::Unsigned(v),
                                &format!("variant index 0 <= i < {N}").as_str(),
                            )),
                        }
                    }
                    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Name, E> {
                        EnvKind::from_name(v)
                            .map(Name)
                            .ok_or_else(|| E::unknown_variant(v, &NAMES))
                    }
                    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> std::result::Result<Name, E> {
                        match std::str::from_utf8(v) {
                            Ok(s) => self.visit_str(s),
                            Err(_) => Err(E::unknown_variant(&String::from_utf8_lossy(v), &NAMES)),
                        }
                    }
                }
                d.deserialize_identifier(V)
            }
        }
        struct Kind;
        impl<'de> Visitor<'de> for Kind {
            type Value = EnvKind;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("enum EnvKind")
            }
            fn visit_enum<A: EnumAccess<'de>>(
                self,
                a: A,
            ) -> std::result::Result<EnvKind, A::Error> {
                let (Name(kind), variant) = a.variant::<Name>()?;
                variant.unit_variant()?;
                Ok(kind)
            }
        }
        d.deserialize_enum("EnvKind", &NAMES, Kind)
    }
}

/// Parses and validates both variants of `ctx.file` for `kind`.
pub fn parse(kind: EnvKind, ctx: &EnvContext) -> Result<Box<dyn EnvFactory>, ConfigError> {
    (kind.environment().parse)(ctx)
}

/// The built-in file called `name` (with or without `.toml`): `(name, text)`.
pub fn env_file(name: &str) -> Option<(&'static str, &'static str)> {
    let n = name.strip_suffix(".toml").unwrap_or(name);
    ENVIRONMENTS
        .iter()
        .find(|e| e.name == n)
        .map(|e| (e.name, e.file))
}

/// The built-in environment registered under Gymnasium id `id`
/// (`cadent/DungeonQuest-v0`).
pub fn by_gym_id(id: &str) -> Option<&'static Environment> {
    ENVIRONMENTS.iter().find(|e| e.gym_id == id)
}

/// The built-in environments' names, in alphabetical order.
pub fn env_names() -> Vec<&'static str> {
    let mut names: Vec<&str> = ENVIRONMENTS.iter().map(|e| e.name).collect();
    names.sort_unstable();
    names
}

/// A built-in map by file name (with or without a leading `assets/maps/`).
pub fn map(name: &str) -> Option<&'static str> {
    let n = name.strip_prefix("assets/maps/").unwrap_or(name);
    ENVIRONMENTS
        .iter()
        .flat_map(|e| e.maps)
        .find(|(k, _)| *k == n)
        .map(|(_, text)| *text)
}

/// The built-in maps, as an [`EnvContext`] looks them up.
pub const BUILTIN_MAPS: BuiltinMaps = BuiltinMaps {
    find: map,
    names: map_names,
};

/// The built-in maps' file names, in alphabetical order.
pub fn map_names() -> Vec<&'static str> {
    let mut names: Vec<&str> = ENVIRONMENTS
        .iter()
        .flat_map(|e| e.maps)
        .map(|(k, _)| *k)
        .collect();
    names.sort_unstable();
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_have_distinct_names_and_maps() {
        let mut names = env_names();
        names.dedup();
        assert_eq!(names.len(), ENVIRONMENTS.len());
        let mut maps = map_names();
        maps.dedup();
        assert_eq!(
            maps.len(),
            ENVIRONMENTS.iter().map(|e| e.maps.len()).sum::<usize>()
        );
    }

    #[test]
    fn gym_ids_are_distinct_and_versioned() {
        for e in ENVIRONMENTS {
            let name = e
                .gym_id
                .strip_prefix("cadent/")
                .and_then(|n| n.rsplit_once("-v"))
                .map(|(n, v)| (n, v.parse::<u32>().is_ok()));
            assert!(
                matches!(name, Some((n, true)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_alphanumeric())),
                "{}: {}",
                e.name,
                e.gym_id
            );
            assert_eq!(by_gym_id(e.gym_id).map(|r| r.name), Some(e.name));
        }
        assert!(by_gym_id("dungeon_quest").is_none());
    }

    #[test]
    fn kinds_round_trip_through_their_names() {
        for k in EnvKind::ALL {
            assert_eq!(EnvKind::from_name(k.name()), Some(k));
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(json, format!("\"{}\"", k.name()));
            assert_eq!(serde_json::from_str::<EnvKind>(&json).unwrap(), k);
        }
        let e = serde_json::from_str::<EnvKind>("\"no_such_kind\"").unwrap_err();
        assert!(
            e.to_string().starts_with(
                "unknown variant `no_such_kind`, expected one of `blind_craftsman`, `dungeon_quest`"
            ),
            "{e}"
        );
    }
}
