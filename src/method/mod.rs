//! The student methods and their transfer hyperparameters, each declared once: the method table ([`table`]), the kinds of term its rows are made of ([`kinds`]) and the hyperparameter table ([`hyper`]).

pub mod hyper;
pub mod kinds;
pub mod table;

pub use hyper::{Param, Transfer, TransferFile, TransferOverride, Volatility, PARAMS};
pub use table::{
    display_name, info, Ablates, AutomatonTerm, Gate, Method, MethodInfo, Role, Tactics, METHODS,
};
