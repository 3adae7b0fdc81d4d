//! `mko.Model`: the skeletal model and its kinematics.

use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use mko_core::model::CoordinateKind;
use mko_core::Data;

use crate::convert::{dmatrix, matrix, vector};
use crate::errors::{to_py, trial_error};

/// A skeletal model: bodies, joints, coordinates, markers and loop closures; immutable once
/// loaded.
///
/// Units are metres and radians. ``q`` arguments hold the independent coordinates (the
/// solver's unknowns, named by ``independent_names``); results over all coordinates follow
/// ``coordinate_names``.
///
/// Examples
/// --------
/// >>> model = mko.Model.load("models/upperlimb67.json")
/// >>> model.n_independent, model.n_loops
/// (61, 4)
#[pyclass(module = "mko", frozen)]
pub struct Model {
    pub inner: Arc<mko_core::Model>,
}

#[pymethods]
impl Model {
    /// Loads a model file.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     An mko model file (``.json``, see ``docs/model-format.md``) or an OpenSim model
    ///     (``.osim``).
    /// markerset : str or os.PathLike, optional
    ///     An OpenSim marker set file (``.xml``) applied as ``with_marker_set`` applies it.
    /// markerset_only : bool
    ///     With ``markerset``: keep only the set's markers.
    ///
    /// Returns
    /// -------
    /// Model
    ///
    /// Raises
    /// ------
    /// FileNotFoundError
    ///     The file does not exist.
    /// FileFormatError
    ///     The file is malformed (the message names the line).
    /// ModelError
    ///     The model is inconsistent (the message names the body, joint or marker).
    ///
    /// Examples
    /// --------
    /// >>> mko.Model.load("models/fullbody47.json").n_markers
    /// 40
    #[staticmethod]
    #[pyo3(signature = (path, *, markerset=None, markerset_only=false))]
    fn load(py: Python<'_>, path: PathBuf, markerset: Option<PathBuf>, markerset_only: bool) -> PyResult<Model> {
        if markerset_only && markerset.is_none() {
            return Err(to_py(mko_core::Error::settings("markerset_only", "needs a markerset")));
        }
        let m = py
            .detach(|| {
                let m = mko_core::io::load_model(&path)?;
                match &markerset {
                    Some(set) => Ok(mko_core::io::apply_marker_set(&m, set, markerset_only)?.0),
                    None => Ok(m),
                }
            })
            .map_err(to_py)?;
        Ok(Model { inner: Arc::new(m) })
    }

    /// This model with the markers of an OpenSim marker set file, as OpenSim's
    /// ``Model.updateMarkerSet`` (the Scale tool's ``<marker_set_file>``) applies them: a marker
    /// of the set replaces the model's of the same name (keeping its weight), one the model
    /// lacks is added (weight 1); markers on ground are left out (a model marker of the name
    /// is removed).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The marker set (``<OpenSimDocument><MarkerSet>``, OpenSim 2 to 4: each marker on a
    ///     body by ``<socket_parent_frame>/bodyset/NAME`` or ``<body>``, ``<location>`` in m).
    /// only : bool
    ///     Keep only the set's markers (the model's others are removed).
    ///
    /// Returns
    /// -------
    /// Model
    ///     A new model (this one is unchanged).
    ///
    /// Raises
    /// ------
    /// FileNotFoundError
    ///     The file does not exist.
    /// FileFormatError
    ///     The file is malformed, or names a body the model lacks (the message names the line
    ///     and the marker).
    ///
    /// Examples
    /// --------
    /// >>> gait = mko.Model.load("tests/data/opensim/gait2392/subject01_simbody.osim")
    /// >>> gait.with_marker_set("tests/data/opensim/gait2392/gait2392_Scale_MarkerSet.xml").n_markers
    /// 39
    #[pyo3(signature = (path, *, only=false))]
    fn with_marker_set(&self, py: Python<'_>, path: PathBuf, only: bool) -> PyResult<Model> {
        let m = py.detach(|| mko_core::io::apply_marker_set(&self.inner, &path, only)).map_err(to_py)?.0;
        Ok(Model { inner: Arc::new(m) })
    }

    /// Writes the model as an mko model file (``.json``, see ``docs/model-format.md``), which
    /// ``Model.load`` and ``mko solve`` read: a calibrated model, or an OpenSim model
    /// converted.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     The file to write (replaced whole, never left half written).
    ///
    /// Raises
    /// ------
    /// SettingsError
    ///     ``path`` does not end ``.json`` (nothing is written).
    /// OSError
    ///     The file cannot be written.
    ///
    /// Examples
    /// --------
    /// >>> mko.Model.load("models/fullbody47.json").save("/tmp/fullbody47_copy.json")
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| mko_core::io::save_model(self.inner.spec(), &path)).map_err(to_py)
    }

    /// The model's name (str).
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Names of all coordinates, in model order (list of str, ``n_coordinates`` long).
    #[getter]
    fn coordinate_names(&self) -> Vec<String> {
        self.inner.coordinates().iter().map(|c| c.name.clone()).collect()
    }

    /// Names of the independent coordinates, the solver's unknowns, in ``q`` order (list of
    /// str, ``n_independent`` long).
    #[getter]
    fn independent_names(&self) -> Vec<String> {
        self.inner.independent_names().iter().map(|s| s.to_string()).collect()
    }

    /// Names of the markers, in model order (list of str, ``n_markers`` long).
    #[getter]
    fn marker_names(&self) -> Vec<String> {
        self.inner.markers().iter().map(|m| m.name.clone()).collect()
    }

    /// Whether each coordinate (model order) is rotational, in radians, rather than
    /// translational, in metres, or coupled (bool array, shape ``(n_coordinates,)``; see
    /// ``coordinate_units``).
    #[getter]
    fn is_rotational<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self.inner.coordinates().iter().map(|c| c.kind == CoordinateKind::Rotational).collect();
        PyArray1::from_vec(py, v)
    }

    /// The unit of each coordinate's values (model order, list of str): ``"rad"``, ``"m"``, or
    /// ``"coupled"`` for OpenSim's coupled motion type (a coordinate that moves its joint only
    /// through functions, Rajagopal's ``knee_angle_r_beta``: its value is in the model's own
    /// unit, there the knee angle in radians, and is written unconverted, as OpenSim does).
    #[getter]
    fn coordinate_units(&self) -> Vec<&'static str> {
        self.inner.coordinates().iter().map(|c| c.kind.unit()).collect()
    }

    /// Lower limits of the independent coordinates (float64 array, shape ``(n_independent,)``,
    /// rad or m; ``-inf`` where unbounded).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.independent_limits().0)
    }

    /// Upper limits of the independent coordinates (float64 array, shape ``(n_independent,)``,
    /// rad or m; ``inf`` where unbounded).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.independent_limits().1)
    }

    /// Default values of the independent coordinates, clamped into their limits (float64
    /// array, shape ``(n_independent,)``, rad or m).
    #[getter]
    fn defaults<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.independent_defaults())
    }

    /// Number of bodies, ground excluded (int).
    #[getter]
    fn n_bodies(&self) -> usize {
        self.inner.bodies().len() - 1
    }

    /// Number of coordinates, independent and dependent (int).
    #[getter]
    fn n_coordinates(&self) -> usize {
        self.inner.coordinates().len()
    }

    /// Number of independent coordinates, the length of ``q`` (int).
    #[getter]
    fn n_independent(&self) -> usize {
        self.inner.nq()
    }

    /// Number of markers (int).
    #[getter]
    fn n_markers(&self) -> usize {
        self.inner.markers().len()
    }

    /// Number of loop closures (int).
    #[getter]
    fn n_loops(&self) -> usize {
        self.inner.loops().len()
    }

    /// Number of loop-closure equations: 6 per loop, 3 for a position-only loop (int).
    #[getter]
    fn n_loop_equations(&self) -> usize {
        self.inner.loop_equations()
    }

    /// Marker positions in ground at the independent coordinates ``q``.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n_independent,)
    ///     Independent coordinates, rad and m (any float dtype; converted to float64).
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (n_markers, 3)
    ///     Marker positions, m, in model marker order.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     ``q`` has the wrong length, is not numeric, or holds NaN or infinity.
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/fullbody47.json")
    /// >>> model.forward_kinematics(model.defaults).shape
    /// (40, 3)
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &*self.inner;
        let q = vector(q, "q", m.nq(), true)?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::update_markers(m, &mut d);
        let flat: Vec<f64> = d.markers.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
        Ok(matrix(py, m.markers().len(), 3, flat))
    }

    /// Jacobian of the marker positions with respect to the independent coordinates.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n_independent,)
    ///     Independent coordinates, rad and m.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (3 * n_markers, n_independent)
    ///     Row ``3 i + axis`` holds d(marker i, axis)/dq, m per rad or m per m.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     ``q`` has the wrong length, is not numeric, or holds NaN or infinity.
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/fullbody47.json")
    /// >>> model.marker_jacobian(model.defaults).shape
    /// (120, 47)
    fn marker_jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &*self.inner;
        let q = vector(q, "q", m.nq(), true)?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::update_markers(m, &mut d);
        mko_core::compute_marker_jacobian(m, &mut d);
        Ok(dmatrix(py, &d.marker_jacobian))
    }

    /// Loop-closure residuals in the six-equation form of Livet et al. 2022.
    ///
    /// Parameters
    /// ----------
    /// q : array_like, shape (n_independent,)
    ///     Independent coordinates, rad and m.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (6 * n_loops,)
    ///     Per loop, the position residual (3 values, m, in the closest common ancestor's
    ///     frame) then the rotation residual ``diag(R_s^T R_n) - 1`` (3 values, unitless).
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     ``q`` has the wrong length, is not numeric, or holds NaN or infinity.
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/upperlimb67.json")
    /// >>> model.loop_residual(model.assemble(model.defaults)).shape
    /// (24,)
    fn loop_residual<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = &*self.inner;
        let q = vector(q, "q", m.nq(), true)?;
        let mut d = Data::new(m);
        mko_core::forward_kinematics(m, &mut d, &q);
        mko_core::compute_loop_residuals(m, &mut d, mko_core::RotationForm::Diagonal);
        Ok(PyArray1::from_vec(py, d.loop_residual))
    }

    /// A configuration near ``q_guess``, within the limits, that closes every loop.
    ///
    /// Parameters
    /// ----------
    /// q_guess : array_like, shape (n_independent,)
    ///     Independent coordinates to start from, rad and m.
    ///
    /// Returns
    /// -------
    /// numpy.ndarray, shape (n_independent,)
    ///     The assembled independent coordinates, rad and m.
    ///
    /// Raises
    /// ------
    /// ShapeError
    ///     ``q_guess`` has the wrong length, is not numeric, or holds NaN or infinity.
    /// TrialError
    ///     The loops could not be closed (the message gives the largest residual).
    ///
    /// Examples
    /// --------
    /// >>> model = mko.Model.load("models/upperlimb67.json")
    /// >>> q = model.assemble(model.defaults)
    /// >>> bool(abs(model.loop_residual(q)).max() < 1e-9)
    /// True
    fn assemble<'py>(&self, py: Python<'py>, q_guess: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = &*self.inner;
        let q = vector(q_guess, "q_guess", m.nq(), true)?;
        let a = py.detach(|| {
            let mut d = Data::new(m);
            mko_core::solve::assemble::assemble(m, &mut d, &q, &Default::default())
        });
        if !a.converged {
            return Err(trial_error(format!(
                "assembly did not close the loops (largest residual {:.3e})",
                a.max_residual
            )));
        }
        Ok(PyArray1::from_vec(py, a.q))
    }

    /// The independent coordinates no marker (of all the model's) and no loop can determine at
    /// the default pose: those with a component in an exact null direction of the marker and
    /// loop Jacobian. Among equally good fits, the solvers keep them nearest the previous frame.
    /// This method never raises.
    ///
    /// Returns
    /// -------
    /// list of str
    ///     Names of independent coordinates, in ``independent_names`` order.
    ///
    /// Examples
    /// --------
    /// >>> mko.Model.load("models/fullbody47.json").unobservable_coordinates()
    /// ['LowerTrunk_J2', 'LowerTrunk', 'UpperTrunk_J2', 'Thorax']
    fn unobservable_coordinates(&self) -> Vec<String> {
        let names = self.inner.independent_names();
        self.inner.unobservable_coordinates().into_iter().map(|k| names[k].to_string()).collect()
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Model('{}': {} coordinates ({} independent), {} markers, {} loops)",
            m.name(),
            m.coordinates().len(),
            m.nq(),
            m.markers().len(),
            m.loops().len()
        )
    }
}
