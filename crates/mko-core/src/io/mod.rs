//! File formats: the mko model file, TRC and C3D marker trials, CSV and OpenSim MOT results.

pub mod c3d;
pub mod ik_setup;
pub mod inspect;
pub mod labels;
pub mod model_file;
pub mod mot;
pub mod osim;
pub mod results;
pub mod trc;

pub use model_file::{load_model, parse_model, save_model};
pub use osim::load_osim;
pub use results::{write_csv, write_mot};
pub use trc::{read_trc, Trial};

/// Reads a marker trial by extension: `.c3d` (C3D) or anything else as TRC.
pub fn read_trial(path: impl AsRef<std::path::Path>) -> crate::error::Result<Trial> {
    let path = path.as_ref();
    if is_c3d(path) {
        c3d::read_c3d(path)
    } else {
        read_trc(path)
    }
}

/// Whether `path` ends in `.c3d` (any case).
pub fn is_c3d(path: &std::path::Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

impl Trial {
    /// Rotates every position by `r` (lab axes into model axes).
    pub fn rotate(&mut self, r: &nalgebra::Matrix3<f64>) {
        for p in self.positions.chunks_exact_mut(3) {
            let v = r * nalgebra::Vector3::new(p[0], p[1], p[2]);
            p.copy_from_slice(v.as_slice());
        }
    }
}

/// Parses `AXIS:DEGREES` rotations (applied left to right, about the lab's fixed axes).
pub fn lab_rotation(items: &[String]) -> crate::error::Result<nalgebra::Matrix3<f64>> {
    let mut r = nalgebra::Matrix3::identity();
    for it in items {
        let bad = || {
            crate::error::Error::settings(
                "lab-rotation",
                format!("`{it}`: expected AXIS:DEGREES with AXIS x, y or z (e.g. x:-90)"),
            )
        };
        let (axis, deg) = it.split_once(':').ok_or_else(bad)?;
        let deg: f64 = deg.trim().parse().map_err(|_| bad())?;
        let a = match axis.trim() {
            "x" | "X" => nalgebra::Vector3::x(),
            "y" | "Y" => nalgebra::Vector3::y(),
            "z" | "Z" => nalgebra::Vector3::z(),
            _ => return Err(bad()),
        };
        r = crate::model::frame::axis_angle(&a, deg.to_radians()) * r;
    }
    Ok(r)
}
