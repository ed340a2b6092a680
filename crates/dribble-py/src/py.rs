//! The PyO3 bindings: module `dribble._dribble`. The Python half of the package
//! (`python/dribble`) builds the Gymnasium classes on these.

use std::path::PathBuf;
use std::sync::Arc;

use cmac_tiles::{Displacement, Group, Layout};
use dribble_task::{DribbleConfig, EpisodeSummary, Outcome, StartConfig};
use numpy::ndarray::{Array2, Array3};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::config::{merge, task_from_table, task_table_from_file, task_to_json};
use crate::kanerva::{activation_of, Kanerva, KanervaPyError, Spec};
use crate::policy::PolicyCore;
use crate::render;
use crate::task_env::{EnvError, EpisodeKind, ResetInfo, StepOut, TaskEnv, OBS_LEN};
use crate::tiles::{Tiles, TilesError};
use crate::vector::{VecCore, VecError};

create_exception!(
    _dribble,
    TableFull,
    PyRuntimeError,
    "A fixed tile table is full: the point was refused and nothing of it was inserted."
);

/// The bytes of a saved coder's file, or an `OSError` naming it.
fn read_saved(path: &std::path::Path) -> PyResult<Vec<u8>> {
    std::fs::read(path)
        .map_err(|e| PyOSError::new_err(format!("cannot read {}: {e}", path.display())))
}

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Gymnasium's exception `name` (from `gymnasium.error`) with `msg`.
fn gym_error(py: Python<'_>, name: &str, msg: String) -> PyErr {
    match py
        .import("gymnasium.error")
        .and_then(|m| m.getattr(name))
        .and_then(|c| c.call1((msg.clone(),)))
    {
        Ok(v) => PyErr::from_value(v),
        Err(_) => PyRuntimeError::new_err(msg),
    }
}

fn env_err(py: Python<'_>, e: &EnvError, msg: String) -> PyErr {
    match e {
        EnvError::NeedsReset | EnvError::Ended => gym_error(py, "ResetNeeded", msg),
        EnvError::BadAction { .. } | EnvError::ConfigIndex { .. } => PyValueError::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

fn vec_err(py: Python<'_>, e: VecError) -> PyErr {
    match &e {
        VecError::Env { source, .. } => env_err(py, source, e.to_string()),
        VecError::Length { .. } => value_err(e),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

fn kanerva_err(e: KanervaPyError) -> PyErr {
    value_err(e)
}

fn tiles_err(e: TilesError) -> PyErr {
    match e {
        TilesError::Full { .. } => TableFull::new_err(e.to_string()),
        e => value_err(e),
    }
}

// ---------------------------------------------------------------------------------------
// Task configuration from Python values.

/// A Python value as a TOML value; `key` names it in errors.
fn to_toml(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    let bad = |what: String| PyValueError::new_err(format!("task option `{key}`: {what}"));
    if v.is_none() {
        return Err(bad(
            "None is not a value (leave the key out for its default)".into(),
        ));
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| bad(format!("{v} does not fit a 64-bit integer")));
    }
    if let Ok(f) = v.cast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return dict_to_table(d, Some(key)).map(toml::Value::Table);
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            items.push(to_toml(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(items));
    }
    // numpy scalars and other number types.
    if let Ok(b) = v.extract::<bool>() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(bad(format!(
        "a value of type {} cannot be a task option",
        v.get_type().name()?
    )))
}

fn dict_to_table(d: &Bound<'_, PyDict>, prefix: Option<&str>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let Ok(k) = k.extract::<String>() else {
            return Err(PyValueError::new_err(format!(
                "task option names must be strings, got {}",
                k.repr()?
            )));
        };
        let path = match prefix {
            Some(p) => format!("{p}.{k}"),
            None => k.clone(),
        };
        t.insert(k, to_toml(&v, &path)?);
    }
    Ok(t)
}

/// The task from `config` (None, a dict of `[task]` keys, or a TOML file path) with
/// `overrides` (a dict) merged over it.
fn task_config(
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<DribbleConfig> {
    let mut table = match config {
        None => toml::Table::new(),
        Some(c) if c.is_none() => toml::Table::new(),
        Some(c) => {
            if let Ok(d) = c.cast::<PyDict>() {
                dict_to_table(d, None)?
            } else if let Ok(p) = c.extract::<PathBuf>() {
                task_table_from_file(&p).map_err(value_err)?
            } else {
                return Err(PyTypeError::new_err(format!(
                    "config must be a dict of the [task] table's keys, a TOML file path or None, got {}",
                    c.get_type().name()?
                )));
            }
        }
    };
    if let Some(o) = overrides {
        merge(&mut table, dict_to_table(o, None)?);
    }
    task_from_table(table).map_err(value_err)
}

/// `task_config` for Python: the task's full table as JSON (every key, defaults filled
/// in), or the error with the key named.
#[pyfunction]
#[pyo3(signature = (config=None, overrides=None))]
fn task_json(
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    Ok(task_to_json(&task_config(config, overrides)?))
}

// ---------------------------------------------------------------------------------------
// Start configurations.

/// A list of start configurations (`index,adv_x,adv_y,adv_body_deg,drib_x,drib_y,noise_seed`):
/// the 10,000 fixed test configurations, a CSV file, or generated ones.
#[pyclass(module = "dribble._dribble", name = "StartConfigs", frozen)]
#[derive(Clone)]
struct PyStartConfigs {
    configs: Arc<Vec<StartConfig>>,
}

fn config_dict<'py>(py: Python<'py>, c: &StartConfig) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", c.index)?;
    d.set_item("adv_x", c.adv_x)?;
    d.set_item("adv_y", c.adv_y)?;
    d.set_item("adv_body_deg", c.adv_body_deg)?;
    d.set_item("drib_x", c.drib_x)?;
    d.set_item("drib_y", c.drib_y)?;
    d.set_item("noise_seed", c.noise_seed)?;
    Ok(d)
}

#[pymethods]
impl PyStartConfigs {
    /// The committed 10,000 fixed test configurations of `dribble eval` (spec §2.5).
    #[staticmethod]
    fn test_v1() -> Self {
        PyStartConfigs { configs: test_v1() }
    }

    /// Reads a CSV file as `dribble eval --configs-file` does (rows checked).
    #[staticmethod]
    fn from_csv(path: PathBuf) -> PyResult<Self> {
        let f = std::fs::File::open(&path)
            .map_err(|e| PyOSError::new_err(format!("cannot open {}: {e}", path.display())))?;
        let configs = dribble_task::read_start_configs(f)
            .map_err(|e| value_err(format!("{}: {e}", path.display())))?;
        Ok(PyStartConfigs {
            configs: Arc::new(configs),
        })
    }

    /// `count` configurations drawn from `seed` as `dribble eval --config-seed` draws them.
    #[staticmethod]
    #[pyo3(signature = (seed, count, *, dribbler_jitter=false, adversary_min_distance_m=3.0, adversary_faces_ball=false))]
    fn generate(
        seed: u64,
        count: usize,
        dribbler_jitter: bool,
        adversary_min_distance_m: f64,
        adversary_faces_ball: bool,
    ) -> PyResult<Self> {
        if !(adversary_min_distance_m.is_finite()
            && (0.0..=8.0).contains(&adversary_min_distance_m))
        {
            return Err(value_err(format!(
                "adversary_min_distance_m = {adversary_min_distance_m} must be finite and in [0, 8]"
            )));
        }
        let placement = dribble_task::Placement {
            dribbler_jitter,
            min_distance_m: adversary_min_distance_m,
            faces_ball: adversary_faces_ball,
            ..Default::default()
        };
        Ok(PyStartConfigs {
            configs: Arc::new(dribble_task::generate_start_configs(
                seed, count, &placement,
            )),
        })
    }

    /// The first `n` configurations.
    fn head(&self, n: usize) -> Self {
        PyStartConfigs {
            configs: Arc::new(self.configs[..n.min(self.configs.len())].to_vec()),
        }
    }

    /// Writes the configurations as CSV (readable by `dribble eval --configs-file`).
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        let f = std::fs::File::create(&path)
            .map_err(|e| PyOSError::new_err(format!("cannot create {}: {e}", path.display())))?;
        dribble_task::write_start_configs(std::io::BufWriter::new(f), &self.configs)
            .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))
    }

    fn __len__(&self) -> usize {
        self.configs.len()
    }

    /// Configuration `i` as a dict.
    fn __getitem__<'py>(&self, py: Python<'py>, i: isize) -> PyResult<Bound<'py, PyDict>> {
        let n = self.configs.len() as isize;
        let j = if i < 0 { i + n } else { i };
        if !(0..n).contains(&j) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "configuration {i} is outside 0..{n}"
            )));
        }
        config_dict(py, &self.configs[j as usize])
    }

    fn __repr__(&self) -> String {
        format!("StartConfigs({} configurations)", self.configs.len())
    }
}

// ---------------------------------------------------------------------------------------
// The environment.

fn obs_array<'py>(py: Python<'py>, obs: &[f64; OBS_LEN]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, obs)
}

static UINT64: pyo3::sync::PyOnceLock<Py<PyAny>> = pyo3::sync::PyOnceLock::new();

/// `numpy.uint64(v)`: a seed in every Gymnasium info (a Python int above 2**63 does not fit
/// the int64 arrays that `SyncVectorEnv` gathers infos in).
fn uint64(py: Python<'_>, v: u64) -> PyResult<Bound<'_, PyAny>> {
    UINT64
        .get_or_try_init(py, || {
            py.import("numpy")?.getattr("uint64").map(Bound::unbind)
        })?
        .bind(py)
        .call1((v,))
}

fn reset_dict<'py>(py: Python<'py>, info: &ResetInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (episode, config) = match info.kind {
        EpisodeKind::Run { index } => (Some(index), None),
        EpisodeKind::Config { index } => (None, Some(index)),
    };
    d.set_item(intern!(py, "episode_index"), episode)?;
    d.set_item(intern!(py, "config_index"), config)?;
    d.set_item(
        intern!(py, "noise_seed"),
        uint64(py, info.start.noise_seed)?,
    )?;
    d.set_item(
        intern!(py, "tie_break_seed"),
        uint64(py, info.tie_break_seed())?,
    )?;
    d.set_item(intern!(py, "restored"), info.restored)?;
    d.set_item(intern!(py, "dribbler_stamina"), info.dribbler_stamina)?;
    d.set_item(intern!(py, "adversary_stamina"), info.adversary_stamina)?;
    Ok(d)
}

fn summary_items(py: Python<'_>, d: &Bound<'_, PyDict>, s: &EpisodeSummary) -> PyResult<()> {
    d.set_item(intern!(py, "action_counts"), s.action_counts.to_vec())?;
    d.set_item(
        intern!(py, "dribbler_start_stamina"),
        s.dribbler_start_stamina,
    )?;
    d.set_item(
        intern!(py, "adversary_start_stamina"),
        s.adversary_start_stamina,
    )?;
    Ok(())
}

/// `(obs, reward, terminated, truncated, info)` of one environment.
type StepTuple<'py> = (
    Bound<'py, PyArray1<f64>>,
    f64,
    bool,
    bool,
    Bound<'py, PyDict>,
);

/// The same for a vector environment, as arrays.
type VecStepTuple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

/// One key of a vector info: its name, its array and its mask (None: every environment).
type InfoItem<'py> = (&'static str, Bound<'py, PyAny>, Option<Vec<bool>>);

fn step_tuple<'py>(py: Python<'py>, s: &StepOut) -> PyResult<StepTuple<'py>> {
    let d = PyDict::new(py);
    d.set_item(intern!(py, "duration"), s.duration)?;
    d.set_item(intern!(py, "episode_cycles"), s.episode_cycles)?;
    d.set_item(intern!(py, "decision_points"), s.decision_points)?;
    d.set_item(intern!(py, "outcome"), s.outcome.map(Outcome::code))?;
    if let Some(sum) = &s.summary {
        summary_items(py, &d, sum)?;
    }
    Ok((
        obs_array(py, &s.obs),
        s.reward,
        s.terminated,
        s.truncated,
        d,
    ))
}

fn action_of(a: &Bound<'_, PyAny>) -> PyResult<i64> {
    a.extract::<i64>().map_err(|_| {
        let shown = a.repr().map(|r| r.to_string()).unwrap_or_default();
        PyValueError::new_err(format!(
            "action must be an integer index of the action space, got {shown}"
        ))
    })
}

fn image<'py>(py: Python<'py>, img: render::Image) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let a = Array3::from_shape_vec((img.height, img.width, 3), img.pixels).map_err(value_err)?;
    Ok(PyArray3::from_owned_array(py, a))
}

/// The 10,000 fixed test configurations, parsed once per process.
fn test_v1() -> Arc<Vec<StartConfig>> {
    static SET: std::sync::OnceLock<Arc<Vec<StartConfig>>> = std::sync::OnceLock::new();
    SET.get_or_init(|| Arc::new(dribble_task::test_configs_v1()))
        .clone()
}

fn configs_of(configs: Option<PyRef<'_, PyStartConfigs>>) -> Arc<Vec<StartConfig>> {
    configs.map_or_else(test_v1, |c| c.configs.clone())
}

/// One environment (the Rust half of `dribble.DribbleEnv`).
#[pyclass(module = "dribble._dribble", name = "CoreEnv")]
struct CoreEnv {
    env: TaskEnv,
    configs: Arc<Vec<StartConfig>>,
}

#[pymethods]
impl CoreEnv {
    #[new]
    #[pyo3(signature = (config=None, overrides=None, record=false, configs=None))]
    fn new(
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
        record: bool,
        configs: Option<PyRef<'_, PyStartConfigs>>,
    ) -> PyResult<Self> {
        let task = task_config(config, overrides)?;
        Ok(CoreEnv {
            env: TaskEnv::new(task, record).map_err(value_err)?,
            configs: configs_of(configs),
        })
    }

    /// Starts run `seed` (the next `reset_run` is its episode 0).
    fn seed(&mut self, seed: u64) {
        self.env.seed(seed);
    }

    /// The run's next episode.
    fn reset_run<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let (obs, info) = self
            .env
            .reset_run()
            .map_err(|e| env_err(py, &e, e.to_string()))?;
        Ok((obs_array(py, &obs), reset_dict(py, &info)?))
    }

    /// Test configuration `index`.
    fn reset_config<'py>(
        &mut self,
        py: Python<'py>,
        index: i64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let (obs, info) = self
            .env
            .reset_config(&self.configs, index)
            .map_err(|e| env_err(py, &e, e.to_string()))?;
        Ok((obs_array(py, &obs), reset_dict(py, &info)?))
    }

    /// Replaces the test set.
    fn set_configs(&mut self, configs: PyRef<'_, PyStartConfigs>) {
        self.configs = configs.configs.clone();
    }

    /// The test set.
    #[getter]
    fn configs(&self) -> PyStartConfigs {
        PyStartConfigs {
            configs: self.configs.clone(),
        }
    }

    /// One macro-action.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let a = action_of(action)?;
        let s = self
            .env
            .step(a)
            .map_err(|e| env_err(py, &e, e.to_string()))?;
        step_tuple(py, &s)
    }

    fn render_rgb<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        image(py, render::rgb(&self.env))
    }

    fn render_ansi(&self) -> String {
        render::ansi(&self.env)
    }

    /// The task as JSON (every key).
    #[getter]
    fn task_json(&self) -> String {
        task_to_json(self.env.config())
    }

    /// The names of the task's actions, in index order (the action space is
    /// `Discrete(len(action_names))`).
    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.env
            .actions()
            .actions()
            .iter()
            .map(|a| a.name())
            .collect()
    }

    #[getter]
    fn run_seed(&self) -> u64 {
        self.env.run_seed()
    }
}

// ---------------------------------------------------------------------------------------
// The vector environment.

/// N environments stepped in one call (the Rust half of `dribble.DribbleVectorEnv`).
#[pyclass(module = "dribble._dribble", name = "CoreVecEnv")]
struct CoreVecEnv {
    core: VecCore,
    configs: Arc<Vec<StartConfig>>,
}

fn with_masks<'py>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    items: Vec<InfoItem<'py>>,
    n: usize,
) -> PyResult<()> {
    for (k, v, mask) in items {
        d.set_item(k, v)?;
        let m = mask.unwrap_or_else(|| vec![true; n]);
        d.set_item(format!("_{k}"), PyArray1::from_vec(py, m))?;
    }
    Ok(())
}

fn vec_reset_info<'py>(py: Python<'py>, infos: &[ResetInfo]) -> PyResult<Bound<'py, PyDict>> {
    let n = infos.len();
    let d = PyDict::new(py);
    let run = |i: &ResetInfo| match i.kind {
        EpisodeKind::Run { index } => index as i64,
        EpisodeKind::Config { .. } => -1,
    };
    let cfg = |i: &ResetInfo| match i.kind {
        EpisodeKind::Config { index } => index as i64,
        EpisodeKind::Run { .. } => -1,
    };
    let u = |f: &dyn Fn(&ResetInfo) -> u64| -> Vec<u64> { infos.iter().map(f).collect() };
    with_masks(
        py,
        &d,
        vec![
            (
                "episode_index",
                PyArray1::from_vec(py, infos.iter().map(run).collect()).into_any(),
                Some(infos.iter().map(|i| run(i) >= 0).collect()),
            ),
            (
                "config_index",
                PyArray1::from_vec(py, infos.iter().map(cfg).collect()).into_any(),
                Some(infos.iter().map(|i| cfg(i) >= 0).collect()),
            ),
            (
                "noise_seed",
                PyArray1::from_vec(py, u(&|i| i.start.noise_seed)).into_any(),
                None,
            ),
            (
                "tie_break_seed",
                PyArray1::from_vec(py, u(&|i| i.tie_break_seed())).into_any(),
                None,
            ),
            (
                "restored",
                PyArray1::from_vec(py, infos.iter().map(|i| i.restored).collect()).into_any(),
                None,
            ),
        ],
        n,
    )?;
    Ok(d)
}

#[pymethods]
impl CoreVecEnv {
    #[new]
    #[pyo3(signature = (num_envs, threads=1, config=None, overrides=None, configs=None, record=false))]
    fn new(
        num_envs: usize,
        threads: usize,
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
        configs: Option<PyRef<'_, PyStartConfigs>>,
        record: bool,
    ) -> PyResult<Self> {
        let task = task_config(config, overrides)?;
        Ok(CoreVecEnv {
            core: VecCore::new(&task, num_envs, threads, record).map_err(value_err)?,
            configs: configs_of(configs),
        })
    }

    /// Replaces the test set.
    fn set_configs(&mut self, configs: PyRef<'_, PyStartConfigs>) {
        self.configs = configs.configs.clone();
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.core.len()
    }

    #[getter]
    fn threads(&self) -> usize {
        self.core.threads()
    }

    #[getter]
    fn task_json(&self) -> String {
        self.core
            .env(0)
            .map_or_else(String::new, |e| task_to_json(e.config()))
    }

    /// The names of the task's actions, in index order (every environment has the same).
    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.core.env(0).map_or_else(Vec::new, |e| {
            e.actions().actions().iter().map(|a| a.name()).collect()
        })
    }

    /// Resets every environment (`seeds`: one run seed each; `config_indices`: a test
    /// configuration each, or None for the run's next episode).
    #[pyo3(signature = (seeds=None, config_indices=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
        config_indices: Option<Vec<Option<i64>>>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
        let configs = self.configs.clone();
        let core = &mut self.core;
        let out = py
            .detach(|| core.reset(seeds.as_deref(), config_indices.as_deref(), &configs))
            .map_err(|e| vec_err(py, e))?;
        let mut obs = Vec::with_capacity(out.len() * OBS_LEN);
        let mut infos = Vec::with_capacity(out.len());
        for (o, i) in out {
            obs.extend_from_slice(&o);
            infos.push(i);
        }
        let obs = Array2::from_shape_vec((infos.len(), OBS_LEN), obs).map_err(value_err)?;
        Ok((
            PyArray2::from_owned_array(py, obs),
            vec_reset_info(py, &infos)?,
        ))
    }

    /// Steps every environment; the GIL is released while they run.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<VecStepTuple<'py>> {
        let a = actions.as_slice().map_err(value_err)?;
        let core = &mut self.core;
        let items = py.detach(|| core.step(a)).map_err(|e| vec_err(py, e))?;
        let n = items.len();
        let mut obs = Vec::with_capacity(n * OBS_LEN);
        for it in &items {
            obs.extend_from_slice(&it.step.obs);
        }
        let obs = Array2::from_shape_vec((n, OBS_LEN), obs).map_err(value_err)?;
        let col = |f: &dyn Fn(&StepOut) -> i64| -> Vec<i64> {
            items.iter().map(|i| f(&i.step)).collect()
        };
        let ended: Vec<bool> = items
            .iter()
            .map(|i| i.step.terminated || i.step.truncated)
            .collect();
        let d = PyDict::new(py);
        with_masks(
            py,
            &d,
            vec![
                (
                    "duration",
                    PyArray1::from_vec(py, col(&|s| i64::from(s.duration))).into_any(),
                    None,
                ),
                (
                    "episode_cycles",
                    PyArray1::from_vec(py, col(&|s| i64::from(s.episode_cycles))).into_any(),
                    None,
                ),
                (
                    "decision_points",
                    PyArray1::from_vec(py, col(&|s| i64::from(s.decision_points))).into_any(),
                    None,
                ),
                (
                    "outcome",
                    PyArray1::from_vec(
                        py,
                        items
                            .iter()
                            .map(|i| i.step.outcome.map_or(-1i8, |o| o.index() as i8))
                            .collect(),
                    )
                    .into_any(),
                    Some(ended.clone()),
                ),
                (
                    "autoreset",
                    PyArray1::from_vec(py, items.iter().map(|i| i.reset.is_some()).collect())
                        .into_any(),
                    None,
                ),
            ],
            n,
        )?;
        Ok((
            PyArray2::from_owned_array(py, obs),
            PyArray1::from_vec(py, items.iter().map(|i| i.step.reward).collect()),
            PyArray1::from_vec(py, items.iter().map(|i| i.step.terminated).collect()),
            PyArray1::from_vec(py, items.iter().map(|i| i.step.truncated).collect()),
            d,
        ))
    }

    fn render_rgb<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let env = self
            .core
            .env(i)
            .ok_or_else(|| value_err(format!("no environment {i}")))?;
        image(py, render::rgb(env))
    }

    fn render_ansi(&self, i: usize) -> PyResult<String> {
        let env = self
            .core
            .env(i)
            .ok_or_else(|| value_err(format!("no environment {i}")))?;
        Ok(render::ansi(env))
    }
}

// ---------------------------------------------------------------------------------------
// Kanerva coding.

/// A Kanerva coder (the Rust half of `dribble.KanervaCoder`).
#[pyclass(module = "dribble._dribble", name = "CoreKanerva")]
#[derive(Clone)]
struct CoreKanerva {
    k: Kanerva,
}

#[allow(clippy::too_many_arguments)]
fn kanerva_spec(
    low: Vec<f64>,
    high: Vec<f64>,
    wrap: Vec<bool>,
    prototypes: usize,
    k: Option<u32>,
    radius: Option<f64>,
    norm: &str,
    search: &str,
    state_memory: u32,
) -> PyResult<Spec> {
    Ok(Spec {
        low,
        high,
        wrap,
        prototypes,
        activation: activation_of(k, radius).map_err(kanerva_err)?,
        norm: norm.parse().map_err(value_err)?,
        search: search.parse().map_err(value_err)?,
        state_memory,
    })
}

fn split_rows<'py>(
    py: Python<'py>,
    out: Vec<u32>,
    offsets: Vec<u64>,
) -> (Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<u64>>) {
    (PyArray1::from_vec(py, out), PyArray1::from_vec(py, offsets))
}

#[pymethods]
impl CoreKanerva {
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn uniform(
        low: Vec<f64>,
        high: Vec<f64>,
        wrap: Vec<bool>,
        prototypes: usize,
        k: Option<u32>,
        radius: Option<f64>,
        norm: &str,
        search: &str,
        state_memory: u32,
        seed: u64,
    ) -> PyResult<Self> {
        let spec = kanerva_spec(
            low,
            high,
            wrap,
            prototypes,
            k,
            radius,
            norm,
            search,
            state_memory,
        )?;
        Ok(CoreKanerva {
            k: Kanerva::uniform(&spec, seed).map_err(kanerva_err)?,
        })
    }

    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn at_states(
        low: Vec<f64>,
        high: Vec<f64>,
        wrap: Vec<bool>,
        k: Option<u32>,
        radius: Option<f64>,
        norm: &str,
        search: &str,
        state_memory: u32,
        states: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let spec = kanerva_spec(low, high, wrap, 0, k, radius, norm, search, state_memory)?;
        Ok(CoreKanerva {
            k: Kanerva::at_states(&spec, states.as_slice().map_err(value_err)?)
                .map_err(kanerva_err)?,
        })
    }

    fn indices<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let a = self
            .k
            .indices(x.as_slice().map_err(value_err)?)
            .map_err(kanerva_err)?;
        Ok(PyArray1::from_slice(py, a))
    }

    fn visit<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let a = self
            .k
            .visit(x.as_slice().map_err(value_err)?)
            .map_err(kanerva_err)?;
        Ok(PyArray1::from_slice(py, a))
    }

    /// The rows' indices, concatenated, and the `n + 1` row offsets.
    #[allow(clippy::type_complexity)]
    fn batch<'py>(
        &mut self,
        py: Python<'py>,
        xs: PyReadonlyArray2<'py, f64>,
        visit: bool,
    ) -> PyResult<(Bound<'py, PyArray1<u32>>, Bound<'py, PyArray1<u64>>)> {
        let x = xs.as_slice().map_err(value_err)?;
        let (mut out, mut offsets) = (Vec::new(), Vec::new());
        let k = &mut self.k;
        py.detach(|| k.batch(x, visit, &mut out, &mut offsets))
            .map_err(kanerva_err)?;
        Ok(split_rows(py, out, offsets))
    }

    fn record_visits(&mut self, active: PyReadonlyArray1<'_, u32>) -> PyResult<()> {
        self.k
            .record_visits(active.as_slice().map_err(value_err)?)
            .map_err(kanerva_err)
    }

    fn reset_visits(&mut self) {
        self.k.reset_visits();
    }

    /// The moved prototypes, how many went to uncovered states and how many split dense ones.
    fn adapt<'py>(
        &mut self,
        py: Python<'py>,
        rare_visits: u64,
        max_fraction: f64,
        to_states_fraction: f64,
        spread: f64,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray1<u32>>, u32, u32)> {
        let config = kanerva::AdaptConfig {
            rare_visits,
            max_fraction,
            to_states_fraction,
            spread,
        };
        let r = self.k.adapt(&config, seed).map_err(kanerva_err)?;
        Ok((PyArray1::from_vec(py, r.moved), r.to_states, r.splits))
    }

    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.k.to_bytes())
    }

    #[staticmethod]
    fn from_bytes(bytes: &[u8]) -> PyResult<Self> {
        Ok(CoreKanerva {
            k: Kanerva::from_bytes(bytes).map_err(kanerva_err)?,
        })
    }

    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.k
            .save(&path)
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }

    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let bytes = read_saved(&path)?;
        Ok(CoreKanerva {
            k: Kanerva::from_bytes(&bytes)
                .map_err(|e| value_err(format!("{}: {e}", path.display())))?,
        })
    }

    #[getter]
    fn dims(&self) -> usize {
        self.k.dims()
    }

    #[getter]
    fn num_prototypes(&self) -> usize {
        self.k.num_prototypes()
    }

    #[getter]
    fn k(&self) -> Option<u32> {
        match self.k.coder().activation() {
            kanerva::Activation::Nearest { k } | kanerva::Activation::NearestWithin { k, .. } => {
                Some(k)
            }
            kanerva::Activation::Radius { .. } => None,
        }
    }

    #[getter]
    fn radius(&self) -> Option<f64> {
        match self.k.coder().activation() {
            kanerva::Activation::Radius { radius }
            | kanerva::Activation::NearestWithin { radius, .. } => Some(radius),
            kanerva::Activation::Nearest { .. } => None,
        }
    }

    #[getter]
    fn norm(&self) -> &'static str {
        self.k.coder().norm().name()
    }

    #[getter]
    fn search(&self) -> &'static str {
        self.k.coder().search().name()
    }

    #[getter]
    fn effective_search(&self) -> &'static str {
        self.k.coder().effective_search().name()
    }

    #[getter]
    fn seed(&self) -> Option<u64> {
        self.k.seed()
    }

    #[getter]
    fn low(&self) -> Vec<f64> {
        self.k.coder().dimensions().iter().map(|d| d.lo()).collect()
    }

    #[getter]
    fn high(&self) -> Vec<f64> {
        self.k
            .coder()
            .dimensions()
            .iter()
            .map(|d| d.lo() + d.span())
            .collect()
    }

    #[getter]
    fn wrap(&self) -> Vec<bool> {
        self.k
            .coder()
            .dimensions()
            .iter()
            .map(|d| d.is_periodic())
            .collect()
    }

    #[getter]
    fn unit_prototypes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let c = self.k.coder();
        let (n, d) = (c.num_prototypes(), self.k.dims());
        let flat: Vec<f32> = (0..n)
            .flat_map(|i| c.prototype_unit(i).unwrap_or(&[]).to_vec())
            .collect();
        let a = Array2::from_shape_vec((n, d), flat).map_err(value_err)?;
        Ok(PyArray2::from_owned_array(py, a))
    }

    #[getter]
    fn prototypes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let c = self.k.coder();
        let (n, d) = (c.num_prototypes(), self.k.dims());
        let flat: Vec<f64> = (0..n)
            .flat_map(|i| c.prototype(i).unwrap_or_default())
            .collect();
        let a = Array2::from_shape_vec((n, d), flat).map_err(value_err)?;
        Ok(PyArray2::from_owned_array(py, a))
    }

    #[getter]
    fn visit_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, self.k.coder().visit_counts())
    }

    #[getter]
    fn remembered_states(&self) -> usize {
        self.k.coder().remembered_states()
    }
}

// ---------------------------------------------------------------------------------------
// Tile coding.

fn displacement_of(offsets: &Bound<'_, PyAny>) -> PyResult<Displacement> {
    if let Ok(s) = offsets.extract::<String>() {
        return match s.as_str() {
            "uniform" => Ok(Displacement::Uniform),
            "odd" => Ok(Displacement::OddIntegers),
            _ => Err(value_err(format!(
                "offsets must be \"uniform\", \"odd\" or a list of integers, got {s:?}"
            ))),
        };
    }
    offsets
        .extract::<Vec<i32>>()
        .map(Displacement::Explicit)
        .map_err(|_| value_err("offsets must be \"uniform\", \"odd\" or a list of integers"))
}

fn layout_of(layout: &Bound<'_, PyAny>) -> PyResult<Layout> {
    if let Ok(s) = layout.extract::<String>() {
        return match s.as_str() {
            "joint" => Ok(Layout::Joint),
            "per_variable" => Ok(Layout::PerVariable),
            _ => Err(value_err(format!(
                "layout must be \"joint\", \"per_variable\" or a list of (continuous, ints) pairs, got {s:?}"
            ))),
        };
    }
    let bad = || {
        value_err(
            "layout must be \"joint\", \"per_variable\" or a list of (continuous, ints) pairs of index lists",
        )
    };
    let groups: Vec<Vec<Vec<u32>>> = layout.extract().map_err(|_| bad())?;
    let mut out = Vec::with_capacity(groups.len());
    for g in &groups {
        match g.as_slice() {
            [c, i] => out.push(Group::new(c, i)),
            _ => return Err(bad()),
        }
    }
    Ok(Layout::Groups(out))
}

/// A tile coder and its index table (the Rust half of `dribble.TileCoder`).
#[pyclass(module = "dribble._dribble", name = "CoreTiles")]
#[derive(Clone)]
struct CoreTiles {
    t: Tiles,
}

#[pymethods]
impl CoreTiles {
    #[staticmethod]
    fn study(
        one_d: bool,
        odd: bool,
        tilings: u32,
        wrap_angles: bool,
        capacity: Option<u32>,
    ) -> PyResult<Self> {
        Ok(CoreTiles {
            t: Tiles::study(one_d, odd, tilings, wrap_angles, capacity).map_err(tiles_err)?,
        })
    }

    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    fn generic(
        widths: Vec<f64>,
        tilings: u32,
        offsets: &Bound<'_, PyAny>,
        wrap: Vec<Option<u32>>,
        ints: u32,
        layout: &Bound<'_, PyAny>,
        capacity: Option<u32>,
    ) -> PyResult<Self> {
        Ok(CoreTiles {
            t: Tiles::generic(
                &widths,
                tilings,
                displacement_of(offsets)?,
                &wrap,
                ints,
                layout_of(layout)?,
                capacity,
            )
            .map_err(tiles_err)?,
        })
    }

    #[pyo3(signature = (x, ints, readonly))]
    fn indices<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray1<'py, f64>,
        ints: Option<PyReadonlyArray1<'py, i32>>,
        readonly: bool,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let mut out = vec![0u32; self.t.num_active()];
        let i = match &ints {
            Some(i) => i.as_slice().map_err(value_err)?,
            None => &[],
        };
        self.t
            .encode(x.as_slice().map_err(value_err)?, i, readonly, &mut out)
            .map_err(tiles_err)?;
        Ok(PyArray1::from_vec(py, out))
    }

    fn batch<'py>(
        &mut self,
        py: Python<'py>,
        xs: PyReadonlyArray2<'py, f64>,
        ints: PyReadonlyArray2<'py, i32>,
        readonly: bool,
    ) -> PyResult<Bound<'py, PyArray2<u32>>> {
        let n = xs.shape()[0];
        let k = self.t.num_active();
        let x = xs.as_slice().map_err(value_err)?;
        let i = ints.as_slice().map_err(value_err)?;
        let mut out = vec![0u32; n * k];
        let t = &mut self.t;
        py.detach(|| t.encode_batch(x, i, readonly, &mut out))
            .map_err(tiles_err)?;
        let a = Array2::from_shape_vec((n, k), out).map_err(value_err)?;
        Ok(PyArray2::from_owned_array(py, a))
    }

    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.t.to_bytes())
    }

    #[staticmethod]
    fn from_bytes(bytes: &[u8]) -> PyResult<Self> {
        Ok(CoreTiles {
            t: Tiles::from_bytes(bytes).map_err(tiles_err)?,
        })
    }

    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.t
            .save(&path)
            .map_err(|e| PyOSError::new_err(e.to_string()))
    }

    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let bytes = read_saved(&path)?;
        Ok(CoreTiles {
            t: Tiles::from_bytes(&bytes)
                .map_err(|e| value_err(format!("{}: {e}", path.display())))?,
        })
    }

    fn clear(&mut self) {
        self.t.clear();
    }

    #[getter]
    fn dims(&self) -> usize {
        self.t.dims()
    }

    #[getter]
    fn num_ints(&self) -> usize {
        self.t.num_ints()
    }

    #[getter]
    fn num_active(&self) -> usize {
        self.t.num_active()
    }

    #[getter]
    fn tilings(&self) -> u32 {
        self.t.tilings()
    }

    #[getter]
    fn size(&self) -> u32 {
        self.t.len()
    }

    #[getter]
    fn capacity(&self) -> Option<u32> {
        self.t.capacity()
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.t.kind()
    }
}

// ---------------------------------------------------------------------------------------
// Policies.

/// A trained greedy policy (the Rust half of `dribble.Policy`).
#[pyclass(module = "dribble._dribble", name = "CorePolicy")]
struct CorePolicy {
    core: PolicyCore,
}

fn summaries_dict<'py>(py: Python<'py>, s: &[EpisodeSummary]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "outcome",
        s.iter().map(|e| e.outcome.code()).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "cycles",
        PyArray1::from_vec(py, s.iter().map(|e| i64::from(e.cycles)).collect()),
    )?;
    d.set_item(
        "decision_points",
        PyArray1::from_vec(py, s.iter().map(|e| i64::from(e.decision_points)).collect()),
    )?;
    Ok(d)
}

#[pymethods]
impl CorePolicy {
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(CorePolicy {
            core: PolicyCore::load(&path).map_err(value_err)?,
        })
    }

    fn seed(&mut self, seed: u64) {
        self.core.seed(seed);
    }

    fn q_values<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self
            .core
            .q_values(obs.as_slice().map_err(value_err)?)
            .map_err(value_err)?;
        Ok(PyArray1::from_slice(py, &q))
    }

    fn act(&mut self, obs: PyReadonlyArray1<'_, f64>) -> PyResult<usize> {
        self.core
            .act(obs.as_slice().map_err(value_err)?)
            .map_err(value_err)
    }

    /// `dribble eval`'s episodes of `configs`, one by one, on the policy's task (or
    /// `config`/`overrides`).
    #[pyo3(signature = (configs, config=None, overrides=None))]
    fn episodes<'py>(
        &self,
        py: Python<'py>,
        configs: PyRef<'py, PyStartConfigs>,
        config: Option<&Bound<'py, PyAny>>,
        overrides: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let task = if config.is_some() || overrides.is_some() {
            task_config(config, overrides)?
        } else {
            self.core.policy().task().clone()
        };
        let c = configs.configs.clone();
        let core = &self.core;
        let s = py.detach(|| core.episodes(&c, &task)).map_err(value_err)?;
        summaries_dict(py, &s)
    }

    /// `dribble eval` (`Policy::evaluate`): its `EvalResult` as JSON (episodes, wins,
    /// outcomes, mean_cycles, complete).
    #[pyo3(signature = (configs, restore_every_episode=false, threads=1))]
    fn evaluate(
        &self,
        py: Python<'_>,
        configs: PyRef<'_, PyStartConfigs>,
        restore_every_episode: bool,
        threads: usize,
    ) -> PyResult<String> {
        let c = configs.configs.as_ref().clone();
        let core = &self.core;
        let r = py
            .detach(|| core.evaluate(c, None, restore_every_episode, threads))
            .map_err(value_err)?;
        serde_json::to_string(&r).map_err(value_err)
    }

    #[getter]
    fn task_json(&self) -> String {
        task_to_json(self.core.policy().task())
    }

    #[getter]
    fn variant(&self) -> &'static str {
        match self.core.policy().feature_config().map(|f| f.layout) {
            Some(dribble_task::features::FeatureLayout::Joint5D) => "5d",
            Some(dribble_task::features::FeatureLayout::OneD) => "1d",
            None => self.core.policy().coder_kind().code(),
        }
    }

    #[getter]
    fn tiles(&self) -> u32 {
        self.core.policy().tiles()
    }
}

/// `dribble eval`'s tie-break seed of a configuration with this noise seed.
#[pyfunction]
fn tie_break_seed(noise_seed: u64) -> u64 {
    crate::task_env::tie_break_seed(noise_seed)
}

/// Benchmark helper: `actions` in one environment of the default task from run `seed`
/// (reset after every end), entirely in Rust, the GIL released. Returns (macro-steps,
/// episodes started, seconds): the Rust step that `bench/bench.py` compares
/// `DribbleEnv.step` with, on the same trajectories.
#[pyfunction]
fn bench_rust_steps(
    py: Python<'_>,
    seed: u64,
    actions: PyReadonlyArray1<'_, i64>,
) -> PyResult<(usize, usize, f64)> {
    let a = actions.as_slice().map_err(value_err)?;
    let mut env = TaskEnv::new(DribbleConfig::default(), false).map_err(value_err)?;
    py.detach(|| {
        let start = std::time::Instant::now();
        env.seed(seed);
        env.reset_run()?;
        let mut episodes = 1;
        for &x in a {
            let s = env.step(x)?;
            if s.terminated || s.truncated {
                env.reset_run()?;
                episodes += 1;
            }
        }
        Ok::<_, EnvError>((a.len(), episodes, start.elapsed().as_secs_f64()))
    })
    .map_err(value_err)
}

/// The Rust half of the `dribble` package.
#[pymodule]
#[pyo3(name = "_dribble")]
fn dribble_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<CoreEnv>()?;
    m.add_class::<CoreVecEnv>()?;
    m.add_class::<CoreTiles>()?;
    m.add_class::<CoreKanerva>()?;
    m.add_class::<CorePolicy>()?;
    m.add_class::<PyStartConfigs>()?;
    m.add_function(wrap_pyfunction!(task_json, m)?)?;
    m.add_function(wrap_pyfunction!(tie_break_seed, m)?)?;
    m.add_function(wrap_pyfunction!(bench_rust_steps, m)?)?;
    m.add("TableFull", m.py().get_type::<TableFull>())?;
    m.add(
        "OUTCOMES",
        Outcome::ALL.iter().map(|o| o.code()).collect::<Vec<_>>(),
    )?;
    m.add(
        "ACTIONS",
        dribble_task::DribbleAction::ALL
            .iter()
            .map(|a| a.name())
            .collect::<Vec<_>>(),
    )?;
    m.add(
        "KANERVA_NORMS",
        kanerva::Norm::ALL.map(kanerva::Norm::name).to_vec(),
    )?;
    m.add(
        "KANERVA_SEARCHES",
        kanerva::Search::ALL.map(kanerva::Search::name).to_vec(),
    )?;
    Ok(())
}
