//! File formats: the mko model file, OpenSim models, marker sets, IK and Scale setups, TRC and C3D marker trials,
//! CSV and OpenSim MOT results.

pub(crate) mod atomic;
pub mod c3d;
pub mod ik_setup;
pub mod inspect;
pub mod labels;
pub mod marker_set;
pub mod model_file;
pub mod mot;
pub mod osim;
pub mod results;
pub mod scale_setup;
pub mod stream;
pub mod trc;
pub mod trial;
pub(crate) mod xml;

pub use atomic::{check_extension, check_outputs, write_text};
pub use marker_set::{apply_marker_set, read_marker_set, MarkerSetChanges};
pub use model_file::{load_model, parse_model, save_model};
pub use osim::load_osim;
pub use results::{write_coordinates, write_csv, write_mot};
pub use trc::read_trc;
pub use trial::{is_c3d, lab_rotation, read_trial, Trial};
