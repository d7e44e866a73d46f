//! The FMI 2.0 co-simulation C API. Every function checks its pointers, runs the instance's
//! safe method inside `catch_unwind` (no panic crosses the boundary: a bug becomes
//! `fmi2Error` with its message in the log and the instance refuses all but `fmi2Reset` and
//! `fmi2FreeInstance`), and logs the reason of every `fmi2Error` through the importer's
//! logger, category `logStatusError`.

use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use sdmg_sim::scenario::{Scenario, Validated};

use crate::description::guid;
use crate::fmi2::*;
use crate::instance::{Instance, Refused, State};
use crate::{RESOURCE_SCENARIO, resource_path};

/// What `fmi2Component` points to.
struct Component {
    logger: Logger,
    instance: Instance,
}

struct Logger {
    callback: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    name: CString,
    /// `fmi2SetDebugLogging`: events are logged only when on; errors always are.
    debug: bool,
}

impl Logger {
    fn log(&self, status: Fmi2Status, category: &CStr, message: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the importer's logger, called as fmi2CallbackLogger with a "%s" format,
        // so the message is never read as a format.
        unsafe {
            callback(
                self.environment,
                self.name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    fn error(&self, message: &str) {
        self.log(Fmi2Status::Error, c"logStatusError", message);
    }
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_string())
}

/// Runs `f` on the instance behind `c`: `fmi2OK`, or `fmi2Error` with the reason logged.
///
/// # Safety
/// `c` is null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn with(
    c: Fmi2Component,
    call: &str,
    f: impl FnOnce(&mut Instance, &Logger) -> Result<(), Refused>,
) -> Fmi2Status {
    if c.is_null() {
        return Fmi2Status::Error;
    }
    // SAFETY: by the contract above.
    let component = unsafe { &mut *(c as *mut Component) };
    let Component { logger, instance } = component;
    if instance.state() == State::Failed && call != "fmi2Reset" {
        logger.error(&format!(
            "{call}: refused after an internal error; call fmi2Reset or fmi2FreeInstance"
        ));
        return Fmi2Status::Error;
    }
    match catch_unwind(AssertUnwindSafe(|| f(instance, logger))) {
        Ok(Ok(())) => Fmi2Status::Ok,
        Ok(Err(refused)) => {
            logger.error(&format!("{call}: {refused}"));
            Fmi2Status::Error
        }
        Err(payload) => {
            instance.fail();
            logger.error(&format!(
                "{call}: internal error (a bug in sdmg, please report it): {}",
                panic_text(payload.as_ref())
            ));
            Fmi2Status::Error
        }
    }
}

/// `values[k]` for `k < n`, or `None` for a null pointer with `n > 0`.
///
/// # Safety
/// A non-null `p` points to `n` values.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match (p.is_null(), n) {
        (_, 0) => Some(&[]),
        (true, _) => None,
        // SAFETY: by the contract above.
        (false, n) => Some(unsafe { std::slice::from_raw_parts(p, n) }),
    }
}

/// # Safety
/// A non-null `p` points to `n` writable values.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (p.is_null(), n) {
        (_, 0) => Some(&mut []),
        (true, _) => None,
        // SAFETY: by the contract above.
        (false, n) => Some(unsafe { std::slice::from_raw_parts_mut(p, n) }),
    }
}

fn null_arrays<T>() -> Result<T, Refused> {
    Err(Refused("a null array with nvr > 0".into()))
}

/// A `fmi2String` argument, or "" when null.
///
/// # Safety
/// A non-null `s` is a NUL-terminated string.
unsafe fn text(s: Fmi2String) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY: by the contract above.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    _n_categories: usize,
    _categories: *const Fmi2String,
) -> Fmi2Status {
    if c.is_null() {
        return Fmi2Status::Error;
    }
    // SAFETY: FMI 2.0's contract.
    let component = unsafe { &mut *(c as *mut Component) };
    component.logger.debug = logging_on != FMI2_FALSE;
    Fmi2Status::Ok
}

/// Reads and checks the scenario in the resources: `Err` with the reason to log.
fn load(resources: &str, fmu_guid: &str) -> Result<Scenario, String> {
    let dir = resource_path(resources).ok_or_else(|| {
        format!("fmuResourceLocation \"{resources}\" is not a file URI of a local directory")
    })?;
    let path: PathBuf = dir.join(RESOURCE_SCENARIO);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if guid(&text) != fmu_guid {
        return Err(format!(
            "the GUID \"{fmu_guid}\" is not that of {} (\"{}\"): the FMU's files do not belong \
             together",
            path.display(),
            guid(&text)
        ));
    }
    // The cyber layer runs DVSSS's channel: a misfit is reported at its line, as validation's.
    let v =
        Validated::from_toml_str(&text, &path.display().to_string()).map_err(|e| e.to_string())?;
    v.check_channel().map_err(|e| e.to_string())?;
    Ok(v.scenario)
}

/// # Safety
/// FMI 2.0: strings NUL-terminated or null, `functions` null or valid for this call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: FMI 2.0's contract; the struct is copied, not kept.
    let functions = unsafe { *functions };
    // SAFETY: FMI 2.0's contract for the strings.
    let (name, fmu_guid, resources) = unsafe {
        (
            text(instance_name),
            text(fmu_guid),
            text(fmu_resource_location),
        )
    };
    let logger = Logger {
        callback: functions.logger,
        environment: functions.component_environment,
        name: CString::new(name.replace('\0', " ")).unwrap_or_default(),
        debug: logging_on != FMI2_FALSE,
    };
    let made = catch_unwind(|| {
        if fmu_type != FMI2_CO_SIMULATION {
            return Err(format!(
                "fmuType = {}: this FMU is for co-simulation only",
                if fmu_type == FMI2_MODEL_EXCHANGE {
                    "fmi2ModelExchange".to_string()
                } else {
                    fmu_type.to_string()
                }
            ));
        }
        let scenario = load(&resources, &fmu_guid)?;
        Instance::new(scenario).map_err(|e| e.to_string())
    });
    match made {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Component { logger, instance })) as _,
        Ok(Err(reason)) => {
            logger.error(&format!("fmi2Instantiate: {reason}"));
            std::ptr::null_mut()
        }
        Err(payload) => {
            logger.error(&format!(
                "fmi2Instantiate: internal error (a bug in sdmg, please report it): {}",
                panic_text(payload.as_ref())
            ));
            std::ptr::null_mut()
        }
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], not used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if !c.is_null() {
        // SAFETY: FMI 2.0's contract; dropping a component cannot panic into C: its parts
        // are plain Rust values.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    stop_time_defined: Fmi2Boolean,
    stop_time: Fmi2Real,
) -> Fmi2Status {
    let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
    // SAFETY: FMI 2.0's contract.
    unsafe {
        with(c, "fmi2SetupExperiment", |i, _| {
            i.setup_experiment(start_time, stop)
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        with(c, "fmi2EnterInitializationMode", |i, _| {
            i.enter_initialization()
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        with(c, "fmi2ExitInitializationMode", |i, _| {
            i.exit_initialization()
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { with(c, "fmi2Terminate", |i, _| i.terminate()) }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        with(c, "fmi2Reset", |i, _| {
            i.reset();
            Ok(())
        })
    }
}

/// An exported FMI 2.0 array access `$name(c, vr, nvr, value)`: the instance look-up and the
/// null-array check shared by the getters and setters, then `$body` on the instance `$i` and
/// the slices `$vr` and `$value` (`value` through `$as_slice`, for its pointer's mutability).
macro_rules! value_access {
    ($name:ident, $ptr:ty, $as_slice:ident, |$i:ident, $vr:ident, $value:ident| $body:block) => {
        /// # Safety
        /// FMI 2.0: `c` from [`fmi2Instantiate`], `vr` and `value` arrays of `nvr`.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: $ptr,
        ) -> Fmi2Status {
            // SAFETY: FMI 2.0's contract.
            unsafe {
                with(c, stringify!($name), |$i, _| {
                    let (Some($vr), Some($value)) = (slice(vr, nvr), $as_slice(value, nvr)) else {
                        return null_arrays();
                    };
                    $body
                })
            }
        }
    };
}

macro_rules! getter {
    ($name:ident, $ty:ty, $method:ident, $convert:expr) => {
        value_access!($name, *mut $ty, slice_mut, |i, vr, value| {
            for (r, out) in vr.iter().zip(value) {
                *out = $convert(i.$method(*r)?);
            }
            Ok(())
        });
    };
}

macro_rules! setter {
    ($name:ident, $ty:ty, $check:ident, $method:ident, $convert:expr) => {
        value_access!($name, *const $ty, slice, |i, vr, value| {
            // All or nothing: a refused value leaves the others unset too.
            for (r, v) in vr.iter().zip(value) {
                i.$check(*r, $convert(*v))?;
            }
            for (r, v) in vr.iter().zip(value) {
                i.$method(*r, $convert(*v))?;
            }
            Ok(())
        });
    };
}

getter!(fmi2GetReal, Fmi2Real, get_real, |x| x);
getter!(fmi2GetInteger, Fmi2Integer, get_integer, |x| x);
getter!(fmi2GetBoolean, Fmi2Boolean, get_boolean, |b| if b {
    FMI2_TRUE
} else {
    FMI2_FALSE
});
setter!(fmi2SetReal, Fmi2Real, check_set_real, set_real, |x| x);
setter!(
    fmi2SetInteger,
    Fmi2Integer,
    check_set_integer,
    set_integer,
    |x| x
);

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `vr` and `value` arrays of `nvr`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        refuse_values(
            c,
            "fmi2SetBoolean",
            vr,
            nvr,
            "no Boolean input or parameter",
        )
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `vr` and `value` arrays of `nvr`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { refuse_values(c, "fmi2GetString", vr, nvr, "no String variable") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `vr` and `value` arrays of `nvr`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { refuse_values(c, "fmi2SetString", vr, nvr, "no String variable") }
}

/// OK for no value references, else an error: the FMU has `what` of this type.
///
/// # Safety
/// `c` from [`fmi2Instantiate`], `vr` an array of `nvr`.
unsafe fn refuse_values(
    c: Fmi2Component,
    call: &str,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    what: &str,
) -> Fmi2Status {
    // SAFETY: by the contract above.
    unsafe {
        with(c, call, |_, _| {
            let Some(vr) = slice(vr, nvr) else {
                return null_arrays();
            };
            match vr.first() {
                None => Ok(()),
                Some(r) => Err(Refused(format!("value reference {r}: this FMU has {what}"))),
            }
        })
    }
}

/// An optional FMI 2.0 capability the FMU does not have (its modelDescription.xml says so).
///
/// # Safety
/// `c` null or from [`fmi2Instantiate`].
unsafe fn unsupported(c: Fmi2Component, call: &str, flag: &str) -> Fmi2Status {
    // SAFETY: by the contract above.
    unsafe {
        with(c, call, |_, _| {
            Err(Refused(format!("not supported ({flag})")))
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, _s: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, _s: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, _s: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    _s: Fmi2FmuState,
    _size: *mut usize,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        unsupported(
            c,
            "fmi2SerializedFMUstateSize",
            "canSerializeFMUstate = false",
        )
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    _s: Fmi2FmuState,
    _bytes: *mut Fmi2Byte,
    _size: usize,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    _bytes: *const Fmi2Byte,
    _size: usize,
    _s: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetDirectionalDerivative",
            "providesDirectionalDerivative = false",
        )
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        unsupported(
            c,
            "fmi2SetRealInputDerivatives",
            "canInterpolateInputs = false",
        )
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        unsupported(
            c,
            "fmi2GetRealOutputDerivatives",
            "maxOutputDerivativeOrder = 0",
        )
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe {
        with(c, "fmi2DoStep", |i, logger| {
            let events = i.do_step(current_communication_point, communication_step_size)?;
            if logger.debug {
                for event in events {
                    logger.log(Fmi2Status::Ok, c"logEvents", &event);
                }
            }
            Ok(())
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2CancelStep", "canRunAsynchronuously = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    // Only meaningful after fmi2DoStep returned fmi2Pending, which this FMU never does.
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2GetStatus", "canRunAsynchronuously = false") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    let (call, wanted) = ("fmi2GetRealStatus", FMI2_LAST_SUCCESSFUL_TIME);
    // SAFETY: FMI 2.0's contract.
    unsafe { status(c, call, (kind, wanted), "real", value, |i| i.time()) }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2GetIntegerStatus", "no integer status") }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `value` writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    let (call, wanted) = ("fmi2GetBooleanStatus", FMI2_TERMINATED);
    // The FMU never asks the master to stop.
    // SAFETY: FMI 2.0's contract.
    unsafe { status(c, call, (kind, wanted), "Boolean", value, |_| FMI2_FALSE) }
}

/// The one value of status `kind` this FMU has of type `ty` (`wanted`, the kind it answers),
/// `get` of the instance, written to `value`.
///
/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`], `value` writable.
unsafe fn status<T>(
    c: Fmi2Component,
    call: &str,
    (kind, wanted): (c_int, c_int),
    ty: &str,
    value: *mut T,
    get: impl FnOnce(&Instance) -> T,
) -> Fmi2Status {
    // SAFETY: by the contract above.
    unsafe {
        with(c, call, |i, _| {
            if kind != wanted {
                return Err(Refused(format!("status kind {kind} has no {ty} value")));
            }
            let Some(out) = slice_mut(value, 1) else {
                return null_arrays();
            };
            out[0] = get(i);
            Ok(())
        })
    }
}

/// # Safety
/// FMI 2.0: `c` from [`fmi2Instantiate`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    _kind: c_int,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: FMI 2.0's contract.
    unsafe { unsupported(c, "fmi2GetStringStatus", "no string status") }
}
