//! numpy arrays in and out: dtype conversion, shape checks, finite values.

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::IntoPyDict;

use crate::errors::{memory_error, shape_error};

/// An array as its dtype and shape (`float32 array of shape (3, 2)`); anything else as its
/// type and the start of its repr (`a str: 'abc'`).
fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let (Ok(dtype), Ok(shape)) = (obj.getattr("dtype"), obj.getattr("shape")) {
        return format!("{dtype} array of shape {shape}");
    }
    let name = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "object".into());
    let mut repr = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    if repr.chars().count() > 40 {
        repr = repr.chars().take(40).collect::<String>() + "...";
    }
    format!("a {name}: {repr}")
}

/// `numpy.asarray(obj, dtype=float64)`: lists, float32 and integer arrays, non-contiguous
/// views are accepted; other things (strings, objects) are a ShapeError naming what was
/// expected, and an array whose conversion does not fit in memory a MemoryError naming `what`.
fn as_f64<'py>(obj: &Bound<'py, PyAny>, what: &str, expected: &str) -> PyResult<Bound<'py, PyAny>> {
    let np = PyModule::import(obj.py(), "numpy")?;
    np.call_method("asarray", (obj,), Some(&[("dtype", "float64")].into_py_dict(obj.py())?)).map_err(|e| {
        // (numpy's own MemoryError, copying a view too large for memory, stays one, named)
        if e.is_instance_of::<pyo3::exceptions::PyMemoryError>(obj.py()) {
            memory_error(format!("{what}: {} does not fit in memory as float64", describe(obj)))
        } else {
            shape_error(format!("{what}: expected a float64 array of shape {expected}, got {}", describe(obj)))
        }
    })
}

/// A 1-D float64 vector of length `n`; with `finite`, NaN and infinities are a ShapeError
/// naming the first.
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, n: usize, finite: bool) -> PyResult<Vec<f64>> {
    // (an array's length before any conversion, which copies a view of another dtype: a
    // broadcast view may be longer than memory; objects without a shape, such as lists, are
    // checked after)
    if let Ok(shape) = obj.getattr("shape").and_then(|s| s.extract::<Vec<usize>>()) {
        if shape.len() == 1 && shape[0] != n {
            return Err(shape_error(format!("{what}: expected shape ({n},), got ({},)", shape[0])));
        }
    }
    let obj = &as_f64(obj, what, &format!("({n},)"))?;
    let arr: PyReadonlyArray1<f64> = obj
        .extract()
        .map_err(|_| shape_error(format!("{what}: expected a float64 array of shape ({n},), got {}", describe(obj))))?;
    // (the length before the copy: a broadcast view may be longer than memory)
    if arr.len() != n {
        return Err(shape_error(format!("{what}: expected shape ({n},), got ({},)", arr.len())));
    }
    let v = arr.as_array().to_vec();
    if finite {
        if let Some(k) = v.iter().position(|x| !x.is_finite()) {
            return Err(shape_error(format!("{what}: expected finite values, {what}[{k}] is {}", v[k])));
        }
    }
    Ok(v)
}

/// A frames x `markers` x 3 float64 array, flattened row-major, and its frame count.
pub fn positions(obj: &Bound<'_, PyAny>, markers: usize) -> PyResult<(Vec<f64>, usize)> {
    let obj = &as_f64(obj, "positions", &format!("(frames, {markers}, 3)"))?;
    let arr: PyReadonlyArray3<f64> = obj.extract().map_err(|_| {
        shape_error(format!(
            "positions: expected a float64 array of shape (frames, {markers}, 3), got {}",
            describe(obj)
        ))
    })?;
    let shape = arr.shape().to_vec();
    if shape[1] != markers || shape[2] != 3 {
        return Err(shape_error(format!(
            "positions: expected shape (frames, {markers}, 3) to match the {markers} marker names, got {shape:?}"
        )));
    }
    // (a broadcast view holds far more elements than memory: refused as such, not an abort)
    let mut v = Vec::new();
    v.try_reserve_exact(arr.len()).map_err(|_| {
        memory_error(format!(
            "positions: {} frames of {markers} markers ({:.1} GB as float64) do not fit in memory",
            shape[0],
            arr.len() as f64 * 8e-9
        ))
    })?;
    v.extend(arr.as_array().iter().copied());
    Ok((v, shape[0]))
}

/// One frame of `markers` x 3 values into `out` (row-major, replacing its contents, without
/// allocating once `out` holds a frame): a float64 array is read as it is (contiguous or not),
/// anything else (float32, integers, lists) through `numpy.asarray(obj, dtype=float64)`.
pub fn frame_into(obj: &Bound<'_, PyAny>, markers: usize, out: &mut Vec<f64>) -> PyResult<()> {
    let expected = format!("({markers}, 3)");
    let copy = |arr: PyReadonlyArray2<f64>, out: &mut Vec<f64>| {
        if arr.shape() != [markers, 3] {
            return Err(shape_error(format!(
                "positions: expected shape {expected} (one row per marker name, x y z in m), got {:?}",
                arr.shape()
            )));
        }
        out.clear();
        // (`as_slice` also takes a Fortran-ordered array, whose memory is column-major)
        match arr.as_slice() {
            Ok(s) if arr.is_c_contiguous() => out.extend_from_slice(s),
            _ => out.extend(arr.as_array().iter().copied()),
        }
        Ok(())
    };
    if let Ok(arr) = obj.cast::<PyArray2<f64>>() {
        return copy(arr.try_readonly().map_err(|e| shape_error(format!("positions: {e}")))?, out);
    }
    let obj = &as_f64(obj, "positions", &expected)?;
    let arr: PyReadonlyArray2<f64> = obj.extract().map_err(|_| {
        shape_error(format!("positions: expected a float64 array of shape {expected}, got {}", describe(obj)))
    })?;
    copy(arr, out)
}

/// A row-major `rows x cols` array from a flat vector.
pub fn matrix<'py>(py: Python<'py>, rows: usize, cols: usize, values: Vec<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), values).expect("rows x cols values").into_pyarray(py)
}

/// A nalgebra matrix as a numpy array.
pub fn dmatrix<'py>(py: Python<'py>, j: &nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = j.shape();
    Array2::from_shape_fn((r, c), |(a, b)| j[(a, b)]).into_pyarray(py)
}

/// A `lab_rotation` argument: a str (`"x:-90"`, or several comma-separated as on the
/// command line) or a list of str, each `AXIS:DEGREES`; anything else is a TypeError naming
/// the argument (checked for its form by the job set-up).
pub fn lab_rotation_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(obj) = obj else {
        return Ok(Vec::new());
    };
    if let Ok(s) = obj.extract::<String>() {
        return Ok(s.split(',').map(|p| p.trim().to_string()).collect());
    }
    obj.extract::<Vec<String>>().map_err(|_| {
        let got = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        pyo3::exceptions::PyTypeError::new_err(format!(
            "lab_rotation: expected a str such as \"x:-90\" or a list of them, got {got}"
        ))
    })
}

/// A list of paths named `what`; a single str or path is a TypeError saying to give a list
/// (PyO3's own message named neither).
pub fn paths_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<std::path::PathBuf>> {
    let got = || obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    if obj.extract::<std::path::PathBuf>().is_ok() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: expected a list of paths, got one {} (for a single trial: [path])",
            got()
        )));
    }
    obj.extract::<Vec<std::path::PathBuf>>()
        .map_err(|_| pyo3::exceptions::PyTypeError::new_err(format!("{what}: expected a list of paths, got {}", got())))
}
