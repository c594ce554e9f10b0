//! `monte_carlo` for Python: the batch runs on worker threads with the GIL released, while
//! the calling thread wakes as soon as it finishes, and every 10 ms to check for Ctrl-C and to
//! report progress.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use super::controller::PyController;
use super::convert::{to_array1, IntoPyResult};
use super::simulate::run_dict;
use crate::error::Error;
use crate::lanes::Path;
use crate::metrics::METRICS;
use crate::monte_carlo::{default_lanes, BatchControl};
use crate::scenario::Scenario;

/// How often the calling thread checks for Ctrl-C while the work runs.
const POLL: Duration = Duration::from_millis(10);

/// Sets `done` and unparks a thread when dropped (at the end of the work, or when it panics).
struct Wake<'a> {
    thread: std::thread::Thread,
    done: &'a AtomicBool,
}

impl Drop for Wake<'_> {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
        self.thread.unpark();
    }
}

/// Runs `work` on a worker thread with the GIL released. The calling thread wakes when the
/// work ends, and every `POLL` to check for Ctrl-C and to call `tick`; on a signal or an error
/// of `tick` it sets `cancel`, waits for the worker (which checks `cancel` every few thousand
/// steps) and returns that error. Cancellation by the flag alone is `Error::Cancelled`.
pub fn interruptible<'py, T: Send>(
    py: Python<'py>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> crate::error::Result<T> + Send,
    mut tick: impl FnMut() -> PyResult<()>,
) -> PyResult<T> {
    // Not `is_finished()`: the thread counts as finished only after its closure returned, a
    // moment after the wake-up, which would cost one more `POLL`.
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| -> PyResult<T> {
        let wake = Wake {
            thread: std::thread::current(),
            done: &done,
        };
        let worker = scope.spawn(move || {
            let _wake = wake;
            work()
        });
        loop {
            if !done.load(Ordering::Acquire) {
                py.detach(|| std::thread::park_timeout(POLL));
            }
            let finished = done.load(Ordering::Acquire);
            if let Err(err) = py.check_signals().and_then(|()| tick()) {
                cancel.store(true, Ordering::Relaxed);
                let _ = py.detach(|| worker.join());
                return Err(err);
            }
            if finished {
                break;
            }
        }
        match worker.join() {
            Ok(r) => r.py(),
            Err(_) => Err(pyo3::exceptions::PyRuntimeError::new_err(
                "a worker thread panicked",
            )),
        }
    })
}

/// The lane path a batch may take, by name: `"auto"` (`monte_carlo::default_lanes`), `"off"`
/// (one seed at a time), or a path (`lanes::Path::name`) this CPU can run.
fn lane_path(lanes: &str) -> PyResult<Option<Path>> {
    match lanes {
        "auto" => Ok(default_lanes()),
        "off" => Ok(None),
        // Not "best": `Path::from_name` takes it, but a batch names its path or says "auto".
        name => match Path::ALL
            .into_iter()
            .find(|p| p.name() == name && p.available())
        {
            Some(p) => Ok(Some(p)),
            None => {
                let here: Vec<String> = Path::ALL
                    .into_iter()
                    .filter(|p| p.available())
                    .map(|p| format!("\"{}\"", p.name()))
                    .collect();
                Err(Error::parameter(
                    "lanes",
                    format!(
                        "expected \"auto\", \"off\" or a path this CPU runs ({}), got {name:?}",
                        here.join(", ")
                    ),
                ))
                .py()
            }
        },
    }
}

/// The path a `lanes` argument asks for (`"off"`: none), or a `ParameterError` naming `lanes`:
/// Python checks the argument with it before a batch is split or stored.
#[pyfunction]
#[pyo3(name = "_lane_path")]
pub fn lanes_taken_for(lanes: &str) -> PyResult<&'static str> {
    Ok(lane_path(lanes)?.map_or("off", Path::name))
}

/// The number of seeds one lane group of the path `lanes` holds (as `_lane_path` takes it;
/// `"off"`: 1, one seed at a time). A batch takes its lane path only when every thread gets
/// a full group. Private: for the tests, which would otherwise repeat the widths.
#[pyfunction]
#[pyo3(name = "_lane_width")]
pub fn lane_width(lanes: &str) -> PyResult<usize> {
    Ok(lane_path(lanes)?.map_or(1, Path::lanes))
}

/// Per-seed metrics of `controller` on `scenario` (JSON) for every seed, in order.
/// `progress`, if given, is called with the number of seeds done (from the calling thread).
/// With `record`, `trajectories` holds one dict of time series per seed. `lanes` picks the
/// lane path (`lane_path`); `"lanes"` in the result is the one taken (`"off"`: one seed at a
/// time).
#[pyfunction]
#[pyo3(signature = (controller, scenario, seeds, n_threads=None, progress=None, record=false, lanes="auto"))]
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyController>,
    scenario: &str,
    seeds: Vec<u64>,
    n_threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
    record: bool,
    lanes: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let path = lane_path(lanes)?;
    let sc = Scenario::from_json(scenario).py()?;
    // A copy taken under a short borrow, so other threads may step the controller meanwhile.
    let ctrl = controller.borrow().inner.clone();
    let n = ctrl.n_joints();
    let control = BatchControl::default();
    let mut reported = 0;
    let rows = interruptible(
        py,
        &control.cancel,
        || ctrl.monte_carlo(&sc, &seeds, n_threads, record, &control, path),
        || {
            let done = control.done.load(Ordering::Relaxed);
            if done == reported {
                return Ok(());
            }
            reported = done;
            match &progress {
                Some(cb) => cb.call1((done,)).map(|_| ()),
                None => Ok(()),
            }
        },
    )?;
    let out = PyDict::new(py);
    let taken = control.path.get().copied().flatten();
    out.set_item("lanes", taken.map_or("off", Path::name))?;
    out.set_item("seed", rows.iter().map(|r| r.seed).collect::<Vec<u64>>())?;
    let values: Vec<_> = rows.iter().map(|r| r.metrics.values()).collect();
    for (i, (name, _)) in METRICS.iter().enumerate() {
        out.set_item(*name, to_array1(py, values.iter().map(|v| v[i]).collect()))?;
    }
    out.set_item(
        "estimate_error",
        to_array1(py, rows.iter().map(|r| r.estimate_error).collect()),
    )?;
    out.set_item(
        "steps",
        rows.iter().map(|r| r.metrics.steps).collect::<Vec<usize>>(),
    )?;
    out.set_item(
        "success",
        rows.iter().map(|r| r.success).collect::<Vec<bool>>(),
    )?;
    out.set_item(
        "failed_step",
        rows.iter()
            .map(|r| r.failed_step.map_or(-1, |k| k as i64))
            .collect::<Vec<i64>>(),
    )?;
    out.set_item(
        "message",
        rows.iter()
            .map(|r| r.message.as_str())
            .collect::<Vec<&str>>(),
    )?;
    if record {
        let list = pyo3::types::PyList::empty(py);
        for row in rows {
            list.append(run_dict(py, row, n, sc.ts)?)?;
        }
        out.set_item("trajectories", list)?;
    }
    Ok(out)
}
