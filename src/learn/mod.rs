//! Tabular learning on the product MDP: Q-table, episode loop, the eight
//! student methods, the teacher pipeline and one student run.

pub mod counterfactual;
pub mod episode;
pub mod knowledge;
pub mod lockstep;
pub mod mapped;
pub mod qtable;
pub mod student;
pub mod teacher;
pub mod teacher_instances;
pub mod telemetry;
pub mod trace;
pub mod transition;
pub mod update;

pub use crate::method::Method;
pub use knowledge::TeacherKnowledge;
pub use qtable::QTable;
pub use teacher::{train_teacher, TeacherArtifact, TeacherOptions, TrainedTeacher};
pub use update::{Hyper, Learner, Transition, UpdateInfo};
