//! A column of the time series handed to Python without a copy: the vector the simulation
//! recorded into, owned by a Python object that exports it read-only through the buffer
//! protocol. `pyarrow.py_buffer` wraps it, so an hour of rows (hundreds of MB) reaches Arrow
//! with no byte moved.

use std::ffi::c_int;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyType};
use pyo3::{PyTypeInfo, ffi};
use sdmg_sim::series::MODE_NAMES;

enum Data {
    F64(Vec<f64>),
    U8(Vec<u8>),
    I32(Vec<i32>),
    I64(Vec<i64>),
}

/// `sdmg._sdmg.Buffer`: one column's values (`f64`, `u8`, or a string column's `i32`/`i64`
/// offsets; native byte order, which is
/// little-endian on every platform the package is built for), read-only. Pickles as the
/// `bytes` of the same values.
#[pyclass(module = "sdmg._sdmg", frozen)]
pub struct Buffer {
    data: Data,
}

impl Buffer {
    pub fn f64(values: Vec<f64>) -> Buffer {
        Buffer {
            data: Data::F64(values),
        }
    }

    pub fn u8(values: Vec<u8>) -> Buffer {
        Buffer {
            data: Data::U8(values),
        }
    }

    fn i32(values: Vec<i32>) -> Buffer {
        Buffer {
            data: Data::I32(values),
        }
    }

    fn i64(values: Vec<i64>) -> Buffer {
        Buffer {
            data: Data::I64(values),
        }
    }

    /// The values as bytes.
    fn bytes(&self) -> &[u8] {
        match &self.data {
            Data::F64(v) => bytemuck::cast_slice(v),
            Data::U8(v) => v,
            Data::I32(v) => bytemuck::cast_slice(v),
            Data::I64(v) => bytemuck::cast_slice(v),
        }
    }
}

#[cfg(not(target_endian = "little"))]
compile_error!("the time series' buffers are handed to Arrow as little-endian values");

#[pymethods]
impl Buffer {
    /// Fills `view` with the values, read-only; a request for a writable view fails with
    /// `BufferError` (raised by `PyBuffer_FillInfo`).
    unsafe fn __getbuffer__(
        slf: Bound<'_, Self>,
        view: *mut ffi::Py_buffer,
        flags: c_int,
    ) -> PyResult<()> {
        let bytes = slf.get().bytes();
        // SAFETY: `view` is the view the interpreter asks this object to fill. The pointer
        // handed out stays valid while the view lives: `PyBuffer_FillInfo` keeps a reference
        // to `slf` in it, the class is frozen and `data` is never changed after
        // construction, so the vector is neither moved nor freed before the view is
        // released. The buffer is marked read-only (1), so nobody writes through it.
        let rc = unsafe {
            ffi::PyBuffer_FillInfo(
                view,
                slf.as_ptr(),
                bytes.as_ptr() as *mut std::ffi::c_void,
                bytes.len() as ffi::Py_ssize_t,
                1,
                flags,
            )
        };
        if rc == -1 {
            return Err(PyErr::fetch(slf.py()));
        }
        Ok(())
    }

    /// The length in bytes.
    fn __len__(&self) -> usize {
        self.bytes().len()
    }

    /// `(bytes, (the values' bytes,))`: unpickled, a column is a `bytes` object, which
    /// `pyarrow.py_buffer` takes all the same.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyType>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        Ok((
            PyBytes::type_object(py),
            (PyBytes::new(py, slf.get().bytes()),),
        ))
    }
}

/// The mode codes of `codes` (a [`Buffer`] of indices into `MODE_NAMES`, or the `bytes` it
/// unpickles as) as Arrow's string layout: `(offsets, data, large)`, the offsets `i32` (or
/// `i64` when `large`, for more than 2 GiB of text), a name per code. Built here in one pass,
/// for `pyarrow.Array.from_buffers`; a code out of range raises ValueError.
#[pyfunction]
pub fn mode_strings_raw(codes: &Bound<'_, PyAny>) -> PyResult<(Buffer, Buffer, bool)> {
    let codes: &[u8] = if let Ok(b) = codes.cast::<Buffer>() {
        b.get().bytes()
    } else if let Ok(b) = codes.cast::<PyBytes>() {
        b.as_bytes()
    } else {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "mode codes are a Buffer or bytes",
        ));
    };
    let names = MODE_NAMES.map(str::as_bytes);
    if let Some(bad) = codes.iter().find(|&&c| usize::from(c) >= names.len()) {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "mode code {bad} is not one of 0..{}",
            names.len()
        )));
    }
    let n = codes.len();
    // Every name is NAME_BYTES long: name k starts at k·NAME_BYTES, and each is copied as
    // one fixed-size write (no per-name length, no memcpy call).
    let mut data = vec![0u8; n * NAME_BYTES];
    for (out, &c) in data.chunks_exact_mut(NAME_BYTES).zip(codes) {
        out.copy_from_slice(&names[usize::from(c)][..NAME_BYTES]);
    }
    // Arrow's offsets: name k starts at k·NAME_BYTES
    let large = i32::try_from(data.len()).is_err();
    let offsets = if large {
        Buffer::i64((0..=n as i64).map(|k| k * NAME_BYTES as i64).collect())
    } else {
        // k·NAME_BYTES <= data.len(), which fits i32 here
        Buffer::i32((0..=n as i32).map(|k| k * NAME_BYTES as i32).collect())
    };
    Ok((offsets, Buffer::u8(data), large))
}

/// The length of every name in `MODE_NAMES` (checked when compiling).
const NAME_BYTES: usize = 3;
const _: () = {
    let mut k = 0;
    while k < MODE_NAMES.len() {
        assert!(MODE_NAMES[k].len() == NAME_BYTES);
        k += 1;
    }
};
