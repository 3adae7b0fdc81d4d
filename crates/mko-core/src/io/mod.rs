//! File formats: the mko model file, TRC marker trials, CSV and OpenSim MOT results.

pub mod ik_setup;
pub mod model_file;
pub mod mot;
pub mod osim;
pub mod results;
pub mod trc;

pub use model_file::{load_model, parse_model, save_model};
pub use osim::load_osim;
pub use results::{write_csv, write_mot};
pub use trc::{read_trc, Trial};
