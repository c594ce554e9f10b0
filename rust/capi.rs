//! The C interface (cargo feature `capi`): a controller and a plant behind opaque handles, flat
//! `double` buffers with explicit lengths, an `int` status per call (`DitsmpcStatus`), and a
//! message owned by the handle. `include/ditsmpc.h` is generated from this file by cbindgen
//! (`scripts/header.sh`); `include/ditsmpc.hpp` wraps it for C++. docs/EMBEDDING.md shows the use.
//!
//! Contract of every function:
//! - a panic inside is caught (`catch_unwind`) and reported as `DITSMPC_STATUS_PANIC`; the
//!   controller is then poisoned (every `step` fails) until `ditsmpc_controller_reset`;
//! - pointers are checked against null, lengths against the plant's dimensions, before any read;
//! - `ditsmpc_controller_step` allocates nothing, takes no lock and does not print: the input
//!   checks of this layer (null, lengths, finite values) write static messages into the handle's
//!   preallocated message buffer; an error found by the core (e.g. a singular model when
//!   re-linearizing) is formatted into the same buffer (the core builds its error value on the
//!   heap: only that failure path allocates).
//! - nothing is changed on error: the controller's memory stays as before the call.
//!
//! The core does all the work through `AnyController` / `AnyPlant` (rust/dynamic.rs); this file
//! only converts.

use std::ffi::{c_char, c_int};
use std::fmt::{self, Write as _};
use std::panic::{catch_unwind, AssertUnwindSafe};

use serde_json::Value;

use crate::dynamic::{AnyController, AnyPlant};
use crate::error::Error;

/// The status every function returns (as an `int`). 0 is success.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DitsmpcStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is null.
    NullPointer = 1,
    /// A buffer's length does not match the plant's dimension.
    Length = 2,
    /// A value is not finite (NaN or infinity) where a finite one is required.
    NotFinite = 3,
    /// The configuration text is not valid UTF-8 JSON.
    Json = 4,
    /// A configuration or argument value is out of its documented range (the core's
    /// `Error::Parameter` and `Error::Shape`).
    Parameter = 5,
    /// The linear model cannot be used (a singular or badly conditioned C B).
    Model = 6,
    /// The caller's output buffer is too small; `*needed` says how large it must be.
    BufferTooSmall = 7,
    /// A panic inside the library (a bug): caught at the boundary; the controller is poisoned
    /// until `ditsmpc_controller_reset`.
    Panic = 8,
}

impl DitsmpcStatus {
    fn code(self) -> c_int {
        self as c_int
    }
}

/// Capacity of a handle's message, bytes including the terminating NUL (longer messages are
/// cut at a character boundary).
pub const DITSMPC_MESSAGE_CAPACITY: usize = 512;

/// A fixed, NUL-terminated message buffer: written without allocating.
struct Message {
    bytes: [u8; DITSMPC_MESSAGE_CAPACITY],
    len: usize,
}

impl Message {
    const fn new() -> Self {
        Self {
            bytes: [0; DITSMPC_MESSAGE_CAPACITY],
            len: 0,
        }
    }

    fn clear(&mut self) {
        self.len = 0;
        self.bytes[0] = 0;
    }

    fn set(&mut self, args: fmt::Arguments<'_>) {
        self.clear();
        let _ = self.write_fmt(args);
        self.bytes[self.len] = 0;
    }

    fn as_ptr(&self) -> *const c_char {
        self.bytes.as_ptr().cast()
    }
}

impl fmt::Write for Message {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = DITSMPC_MESSAGE_CAPACITY - 1 - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        // Interior NULs would cut the C string short: replace them.
        for (dst, src) in self.bytes[self.len..self.len + take]
            .iter_mut()
            .zip(s.as_bytes())
        {
            *dst = if *src == 0 { b'?' } else { *src };
        }
        self.len += take;
        Ok(())
    }
}

/// A controller (opaque). Made by `ditsmpc_controller_create`, freed by
/// `ditsmpc_controller_destroy`.
pub struct DitsmpcController {
    inner: AnyController,
    message: Message,
    poisoned: bool,
}

/// A plant (opaque), for closed loops in C: made by `ditsmpc_plant_create`, freed by
/// `ditsmpc_plant_destroy`.
pub struct DitsmpcPlant {
    inner: AnyPlant,
    message: Message,
}

thread_local! {
    /// The message of the last failed `*_create` on this thread (there is no handle to own it).
    static CREATE_ERROR: std::cell::RefCell<Message> = const { std::cell::RefCell::new(Message::new()) };
}

fn status_of(err: &Error) -> DitsmpcStatus {
    match err {
        Error::Parameter { .. } | Error::Shape { .. } => DitsmpcStatus::Parameter,
        Error::Model { .. } => DitsmpcStatus::Model,
        // No call of this interface starts cancellable work (a batch or a run); mapped for
        // completeness.
        Error::Cancelled => DitsmpcStatus::Parameter,
    }
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s
    } else {
        "unknown panic payload"
    }
}

fn create_failed(status: DitsmpcStatus, args: fmt::Arguments<'_>) -> c_int {
    CREATE_ERROR.with(|m| {
        if let Ok(mut m) = m.try_borrow_mut() {
            m.set(args);
        }
    });
    status.code()
}

/// The JSON document in `json[0..len]`, or a status and the message.
///
/// # Safety
/// `json` must point to `len` readable bytes (checked against null here).
unsafe fn read_document(json: *const c_char, len: usize) -> Result<Value, c_int> {
    if json.is_null() {
        return Err(create_failed(
            DitsmpcStatus::NullPointer,
            format_args!("json: null pointer"),
        ));
    }
    // SAFETY: non-null, and the caller guarantees `len` readable bytes.
    let bytes = unsafe { std::slice::from_raw_parts(json.cast::<u8>(), len) };
    serde_json::from_slice::<Value>(bytes).map_err(|e| {
        create_failed(
            DitsmpcStatus::Json,
            format_args!("json: not valid JSON in UTF-8 ({e})"),
        )
    })
}

/// Makes a controller from the configuration document that Python's `Controller.to_json()`
/// writes (plant included, no memory; a document with memory, as a pickle carries, is read too).
/// On success `*out` is the new handle and 0 is returned; on failure `*out` is set to NULL (when
/// `out` is not null) and `ditsmpc_controller_last_error(NULL)` gives this thread's message.
///
/// # Safety
/// `json` must point to `json_len` readable bytes (it need not be NUL-terminated); `out` must be
/// null or point to a writable `ditsmpc_controller *`.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_create(
    json: *const c_char,
    json_len: usize,
    out: *mut *mut DitsmpcController,
) -> c_int {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if out.is_null() {
            return create_failed(
                DitsmpcStatus::NullPointer,
                format_args!("out: null pointer"),
            );
        }
        // SAFETY: `out` is non-null and writable by the caller's contract.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: forwarded contract on `json`.
        let doc = match unsafe { read_document(json, json_len) } {
            Ok(d) => d,
            Err(code) => return code,
        };
        match AnyController::from_document(&doc) {
            Ok(inner) => {
                let handle = Box::new(DitsmpcController {
                    inner,
                    message: Message::new(),
                    poisoned: false,
                });
                // SAFETY: as above.
                unsafe { *out = Box::into_raw(handle) };
                DitsmpcStatus::Ok.code()
            }
            Err(e) => create_failed(status_of(&e), format_args!("{e}")),
        }
    }));
    result.unwrap_or_else(|p| {
        create_failed(
            DitsmpcStatus::Panic,
            format_args!("panic in ditsmpc_controller_create: {}", panic_text(&*p)),
        )
    })
}

/// Checks one input buffer: non-null, `len == expected`, finite. A static message, no allocation.
///
/// # Safety
/// `p` must be null or point to `len` readable doubles.
#[inline]
unsafe fn input<'a>(
    message: &mut Message,
    name: &str,
    p: *const f64,
    len: usize,
    expected: usize,
) -> Result<&'a [f64], DitsmpcStatus> {
    if p.is_null() {
        message.set(format_args!("{name}: null pointer"));
        return Err(DitsmpcStatus::NullPointer);
    }
    if len != expected {
        message.set(format_args!(
            "{name}: expected {expected} values, got a length of {len}"
        ));
        return Err(DitsmpcStatus::Length);
    }
    // SAFETY: non-null, `len` readable doubles by the caller's contract.
    let v = unsafe { std::slice::from_raw_parts(p, len) };
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        message.set(format_args!(
            "{name}: entry {i} is not finite (NaN or infinity)"
        ));
        return Err(DitsmpcStatus::NotFinite);
    }
    Ok(v)
}

/// One control step: measured state `s` (`n_states` values, `[q, q']` for a rigid arm), the
/// reference samples `r` and `r_next` (`2 n_joints` values each: `[q_r, q_r']` at t and t + Ts)
/// into the caller's `tau` (`n_joints` values). Allocation-free and lock-free. On error `tau` and
/// the controller's memory are unchanged. A null `h` returns `DITSMPC_STATUS_NULL_POINTER` (there is
/// no handle to hold a message).
///
/// # Safety
/// `h` must be null or a live handle used by one thread at a time; each buffer must be null or
/// hold its given length.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ditsmpc_controller_step(
    h: *mut DitsmpcController,
    s: *const f64,
    s_len: usize,
    r: *const f64,
    r_len: usize,
    r_next: *const f64,
    r_next_len: usize,
    tau: *mut f64,
    tau_len: usize,
) -> c_int {
    // SAFETY: null or a live handle, exclusively ours for this call (caller's contract).
    let Some(h) = (unsafe { h.as_mut() }) else {
        return DitsmpcStatus::NullPointer.code();
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        if h.poisoned {
            h.message.set(format_args!(
                "the controller is poisoned by an earlier panic: call ditsmpc_controller_reset"
            ));
            return DitsmpcStatus::Panic;
        }
        let (n, ns) = (h.inner.n_joints(), h.inner.n_states());
        // SAFETY (all three): forwarded buffer contract; checked in order, first failure wins.
        let checked = unsafe {
            input(&mut h.message, "s", s, s_len, ns).and_then(|s| {
                let r = input(&mut h.message, "r", r, r_len, 2 * n)?;
                Ok((
                    s,
                    r,
                    input(&mut h.message, "r_next", r_next, r_next_len, 2 * n)?,
                ))
            })
        };
        let (s, r, r_next) = match checked {
            Ok(v) => v,
            Err(e) => return e,
        };
        if tau.is_null() {
            h.message.set(format_args!("tau: null pointer"));
            return DitsmpcStatus::NullPointer;
        }
        if tau_len != n {
            h.message.set(format_args!(
                "tau: expected {n} values, got a length of {tau_len}"
            ));
            return DitsmpcStatus::Length;
        }
        // SAFETY: non-null, `tau_len` writable doubles, not aliasing the inputs (contract).
        let tau = unsafe { std::slice::from_raw_parts_mut(tau, tau_len) };
        match h.inner.step_into(s, r, r_next, tau) {
            Ok(()) => {
                h.message.clear();
                DitsmpcStatus::Ok
            }
            Err(e) => {
                h.message.set(format_args!("{e}"));
                status_of(&e)
            }
        }
    }));
    match result {
        Ok(status) => status.code(),
        Err(p) => {
            h.poisoned = true;
            h.message.set(format_args!(
                "panic in ditsmpc_controller_step: {}",
                panic_text(&*p)
            ));
            DitsmpcStatus::Panic.code()
        }
    }
}

/// Clears the controller's memory (as freshly created) and a poisoned state.
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_reset(h: *mut DitsmpcController) -> c_int {
    // SAFETY: null or a live handle (contract).
    let Some(h) = (unsafe { h.as_mut() }) else {
        return DitsmpcStatus::NullPointer.code();
    };
    match catch_unwind(AssertUnwindSafe(|| h.inner.reset())) {
        Ok(()) => {
            h.poisoned = false;
            h.message.clear();
            DitsmpcStatus::Ok.code()
        }
        Err(p) => {
            h.poisoned = true;
            h.message.set(format_args!(
                "panic in ditsmpc_controller_reset: {}",
                panic_text(&*p)
            ));
            DitsmpcStatus::Panic.code()
        }
    }
}

/// The diagnostics JSON (the keys of Python's `Controller.diagnostics()`: `CB`, the law's
/// matrices and the model `A`, `B`, `C` as lists of rows, `condition`, `zero_dynamics` as `[re, im]` pairs, `<name>_norm`)
/// at the model's linearization point. Writes a NUL-terminated text into `buf` when
/// `buf_len >= *needed`; `*needed` (bytes including the NUL) is always set on success or
/// `DITSMPC_STATUS_BUFFER_TOO_SMALL`. `buf` may be null when `buf_len` is 0 (a size query).
/// Allocates (not for a real-time loop).
///
/// # Safety
/// `h` null or live; `buf` null or `buf_len` writable bytes; `needed` null or writable.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_diagnostics(
    h: *mut DitsmpcController,
    buf: *mut c_char,
    buf_len: usize,
    needed: *mut usize,
) -> c_int {
    // SAFETY: null or a live handle (contract).
    let Some(h) = (unsafe { h.as_mut() }) else {
        return DitsmpcStatus::NullPointer.code();
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        if needed.is_null() {
            h.message.set(format_args!("needed: null pointer"));
            return DitsmpcStatus::NullPointer;
        }
        if buf.is_null() && buf_len > 0 {
            h.message
                .set(format_args!("buf: null pointer with a length of {buf_len}"));
            return DitsmpcStatus::NullPointer;
        }
        let text = match h.inner.diagnostics(None) {
            Ok(d) => diagnostics_json(&d, h.inner.n_joints()),
            Err(e) => {
                h.message.set(format_args!("{e}"));
                return status_of(&e);
            }
        };
        let size = text.len() + 1;
        // SAFETY: non-null checked above.
        unsafe { *needed = size };
        if buf_len < size {
            h.message.set(format_args!(
                "buf: {buf_len} bytes given, {size} needed (see *needed)"
            ));
            return DitsmpcStatus::BufferTooSmall;
        }
        // SAFETY: `buf` holds `buf_len >= size` writable bytes (contract).
        let out = unsafe { std::slice::from_raw_parts_mut(buf.cast::<u8>(), size) };
        out[..text.len()].copy_from_slice(text.as_bytes());
        out[text.len()] = 0;
        h.message.clear();
        DitsmpcStatus::Ok
    }));
    result
        .unwrap_or_else(|p| {
            h.message.set(format_args!(
                "panic in ditsmpc_controller_diagnostics: {}",
                panic_text(&*p)
            ));
            DitsmpcStatus::Panic
        })
        .code()
}

fn rows(values: &[f64], n: usize) -> Value {
    Value::Array(
        values
            .chunks(n.max(1))
            .map(|r| Value::Array(r.iter().map(|&x| Value::from(x)).collect()))
            .collect(),
    )
}

fn diagnostics_json(d: &crate::Diagnostics, n: usize) -> String {
    let mut m = serde_json::Map::new();
    m.insert("CB".into(), rows(&d.cb, n));
    m.insert("condition".into(), Value::from(d.condition));
    m.insert(
        "zero_dynamics".into(),
        Value::Array(
            d.zero_dynamics
                .iter()
                .map(|z| Value::Array(vec![Value::from(z.re), Value::from(z.im)]))
                .collect(),
        ),
    );
    m.insert(
        "observer_poles".into(),
        Value::Array(
            d.observer_poles
                .iter()
                .map(|z| Value::Array(vec![Value::from(z.re), Value::from(z.im)]))
                .collect(),
        ),
    );
    for (name, values, norm) in &d.law {
        m.insert((*name).into(), rows(values, n));
        m.insert(format!("{name}_norm"), Value::from(*norm));
    }
    // The model, as Python's `diagnostics()` has it: `A` and `C` have `NK` columns, `B` `N`.
    let ns = d.b.len() / n.max(1);
    m.insert("A".into(), rows(&d.a, ns));
    m.insert("B".into(), rows(&d.b, n));
    m.insert("C".into(), rows(&d.c, ns));
    Value::Object(m).to_string()
}

/// The message of the handle's last failed call (empty after a success), NUL-terminated, owned
/// by the handle and valid until its next call. With `h == NULL`: the message of this thread's
/// last failed `ditsmpc_controller_create` or `ditsmpc_plant_create`.
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_last_error(
    h: *const DitsmpcController,
) -> *const c_char {
    // SAFETY: null or a live handle (contract).
    match unsafe { h.as_ref() } {
        Some(h) => h.message.as_ptr(),
        None => create_error_ptr(),
    }
}

fn create_error_ptr() -> *const c_char {
    // The thread-local lives as long as the thread; the pointer stays valid until the next
    // failed create on this thread overwrites the text.
    CREATE_ERROR
        // SAFETY: a pointer into the live thread-local's buffer; only read through.
        .try_with(|m| unsafe { (*m.as_ptr()).as_ptr() })
        .unwrap_or(c"thread is exiting".as_ptr())
}

/// The joint count (the length of `tau`), 0 for a null handle.
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_n_joints(h: *const DitsmpcController) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { h.as_ref() }.map_or(0, |h| h.inner.n_joints())
}

/// The state dimension (the length of `s`), 0 for a null handle.
///
/// # Safety
/// `h` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_n_states(h: *const DitsmpcController) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { h.as_ref() }.map_or(0, |h| h.inner.n_states())
}

/// Frees a controller. A null handle is a no-op; using a handle after it is destroyed, or
/// destroying it twice, is undefined behaviour.
///
/// # Safety
/// `h` must be null or a live handle made by `ditsmpc_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_controller_destroy(h: *mut DitsmpcController) {
    if !h.is_null() {
        // SAFETY: made by `Box::into_raw` in `ditsmpc_controller_create`, not freed before.
        let b = unsafe { Box::from_raw(h) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}

/// Makes a plant from its JSON (`{"kind": "arm2", "n_joints": 2, parameters...}`, the `plant`
/// member of a controller document, or Python's `Plant.to_json()`). As
/// `ditsmpc_controller_create` for `*out` and the message.
///
/// # Safety
/// As `ditsmpc_controller_create`.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_plant_create(
    json: *const c_char,
    json_len: usize,
    out: *mut *mut DitsmpcPlant,
) -> c_int {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if out.is_null() {
            return create_failed(
                DitsmpcStatus::NullPointer,
                format_args!("out: null pointer"),
            );
        }
        // SAFETY: `out` is non-null and writable by the caller's contract.
        unsafe { *out = std::ptr::null_mut() };
        // SAFETY: forwarded contract on `json`.
        let doc = match unsafe { read_document(json, json_len) } {
            Ok(d) => d,
            Err(code) => return code,
        };
        match AnyPlant::from_value(&doc) {
            Ok(inner) => {
                let handle = Box::new(DitsmpcPlant {
                    inner,
                    message: Message::new(),
                });
                // SAFETY: as above.
                unsafe { *out = Box::into_raw(handle) };
                DitsmpcStatus::Ok.code()
            }
            Err(e) => create_failed(status_of(&e), format_args!("{e}")),
        }
    }));
    result.unwrap_or_else(|p| {
        create_failed(
            DitsmpcStatus::Panic,
            format_args!("panic in ditsmpc_plant_create: {}", panic_text(&*p)),
        )
    })
}

/// One RK4 step of the plant over `dt` seconds in `substeps` sub-steps, torque `tau` held:
/// from state `s` into `s_out` (both `n_states` values; they may not overlap). Allocation-free.
///
/// # Safety
/// `p` null or live; each buffer null or holding its given length.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn ditsmpc_plant_step(
    p: *mut DitsmpcPlant,
    s: *const f64,
    s_len: usize,
    tau: *const f64,
    tau_len: usize,
    dt: f64,
    substeps: usize,
    s_out: *mut f64,
    s_out_len: usize,
) -> c_int {
    // SAFETY: null or a live handle (contract).
    let Some(p) = (unsafe { p.as_mut() }) else {
        return DitsmpcStatus::NullPointer.code();
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        let (n, ns) = (p.inner.n_joints(), p.inner.n_states());
        // SAFETY: forwarded buffer contract; checked in order.
        let checked = unsafe {
            input(&mut p.message, "s", s, s_len, ns)
                .and_then(|s| Ok((s, input(&mut p.message, "tau", tau, tau_len, n)?)))
        };
        let (s, tau) = match checked {
            Ok(v) => v,
            Err(e) => return e,
        };
        if !(dt.is_finite() && dt > 0.0) || substeps == 0 {
            p.message.set(format_args!(
                "dt, substeps: need dt > 0 (finite) and substeps >= 1, got {dt} and {substeps}"
            ));
            return DitsmpcStatus::Parameter;
        }
        if s_out.is_null() {
            p.message.set(format_args!("s_out: null pointer"));
            return DitsmpcStatus::NullPointer;
        }
        if s_out_len != ns {
            p.message.set(format_args!(
                "s_out: expected {ns} values, got a length of {s_out_len}"
            ));
            return DitsmpcStatus::Length;
        }
        // SAFETY: non-null, `s_out_len` writable doubles (contract).
        let out = unsafe { std::slice::from_raw_parts_mut(s_out, s_out_len) };
        match p.inner.step_into(s, tau, dt, substeps, out) {
            Ok(()) => {
                p.message.clear();
                DitsmpcStatus::Ok
            }
            Err(e) => {
                p.message.set(format_args!("{e}"));
                status_of(&e)
            }
        }
    }));
    result
        .unwrap_or_else(|e| {
            p.message.set(format_args!(
                "panic in ditsmpc_plant_step: {}",
                panic_text(&*e)
            ));
            DitsmpcStatus::Panic
        })
        .code()
}

/// The plant's joint count, 0 for a null handle.
///
/// # Safety
/// `p` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_plant_n_joints(p: *const DitsmpcPlant) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { p.as_ref() }.map_or(0, |p| p.inner.n_joints())
}

/// The plant's state dimension, 0 for a null handle.
///
/// # Safety
/// `p` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_plant_n_states(p: *const DitsmpcPlant) -> usize {
    // SAFETY: null or a live handle (contract).
    unsafe { p.as_ref() }.map_or(0, |p| p.inner.n_states())
}

/// As `ditsmpc_controller_last_error`, for a plant (`NULL`: this thread's last failed create).
///
/// # Safety
/// `p` must be null or a live handle.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_plant_last_error(p: *const DitsmpcPlant) -> *const c_char {
    // SAFETY: null or a live handle (contract).
    match unsafe { p.as_ref() } {
        Some(p) => p.message.as_ptr(),
        None => create_error_ptr(),
    }
}

/// Frees a plant; null is a no-op (as `ditsmpc_controller_destroy`).
///
/// # Safety
/// `p` must be null or a live handle made by `ditsmpc_plant_create`.
#[no_mangle]
pub unsafe extern "C" fn ditsmpc_plant_destroy(p: *mut DitsmpcPlant) {
    if !p.is_null() {
        // SAFETY: made by `Box::into_raw` in `ditsmpc_plant_create`, not freed before.
        let b = unsafe { Box::from_raw(p) };
        let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
    }
}
