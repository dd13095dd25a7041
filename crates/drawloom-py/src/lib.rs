//! drawloom from Python: the `drawloom._drawloom` extension module under the `drawloom`
//! package (`python/drawloom`).
//!
//! - `Draft.read(path)` / `Draft.from_str(text)`: a WIF draft, with the reader's warnings, its
//!   sett (the implausible placeholder replaced, as the CLI does), and numpy arrays of its
//!   threading, tie-up, treadling or lift plan, drawdown and thread colours; `to_wif()` writes
//!   it back.
//! - `WeaveMaps(draft)`: every level of every map, as arrays.
//! - `Cloth(draft, **params)`: the cloth BSDF, batched over `N` directions. `eval`, `pdf`,
//!   `sample` and `pass_through` release the GIL and run on rayon's threads. Coordinates are
//!   those of `drawloom bsdf eval`:
//!   - `uv` is fabric millimetres, `x` across the ends and `y` across the picks;
//!   - directions are in the local frame, `z` out of the front, `x` along the warp;
//!   - a `wo` below the cloth (`z < 0`) is seen from the back, on the back's maps.
//! - `render(scene, **overrides)`: a scene file or a dict of the same tables, rendered to a
//!   float32 `[height, width, 3]` array of linear radiance.
//!
//! Errors are Python exceptions that carry drawloom's message, file and line included:
//! `WifError` for drafts, `SceneError` for scenes, `ParamError` for cloth parameters. All three
//! derive from `ValueError`.

use std::path::PathBuf;
use std::sync::Arc;

use drawloom_cloth::{ClothMaterial, ClothParams, Footprint, Side};
use drawloom_weave::{SettOverrides, Weave, WeaveMaps};
use drawloom_wif::{Draft, Lifting, Limits};
use glam::Vec3;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

pyo3::create_exception!(
    _drawloom,
    WifError,
    PyValueError,
    "A WIF file drawloom cannot read."
);
pyo3::create_exception!(
    _drawloom,
    SceneError,
    PyValueError,
    "A scene drawloom cannot load."
);
pyo3::create_exception!(
    _drawloom,
    ParamError,
    PyValueError,
    "A cloth parameter out of range."
);

/// A weaving draft read from WIF.
#[pyclass(module = "drawloom", name = "Draft", frozen)]
struct PyDraft {
    draft: Draft,
    warnings: Vec<String>,
    sett: drawloom_weave::Sett,
    /// The draft woven at `sett`: built once, for every array and every map or cloth made
    /// from it.
    weave: Weave,
}

fn from_read(read: drawloom_wif::ReadDraft, name: &str) -> PyDraft {
    let sett = drawloom_weave::sett(&read.draft, &SettOverrides::default());
    let mut warnings: Vec<String> = read
        .warnings
        .iter()
        .map(|w| format!("{name}: {w}"))
        .collect();
    warnings.extend(sett.warnings.iter().cloned());
    let weave = Weave::from_draft(&read.draft, &sett.options);
    PyDraft {
        draft: read.draft,
        warnings,
        sett,
        weave,
    }
}

/// A `[rows, cols]` boolean array, true where `on(row, col)`.
fn bools(rows: usize, cols: usize, on: impl Fn(usize, usize) -> bool) -> Array2<bool> {
    Array2::from_shape_fn((rows, cols), |(r, c)| on(r, c))
}

/// A draft section of sets (each row lists members from 1) as `bool[rows, members]`.
fn membership<'py>(
    py: Python<'py>,
    sets: &drawloom_wif::Rows,
    rows: usize,
    members: usize,
) -> Bound<'py, PyArray2<bool>> {
    bools(rows, members, |r, m| {
        sets.get(r).is_some_and(|s| s.contains(&(m as u32 + 1)))
    })
    .into_pyarray(py)
}

#[pymethods]
impl PyDraft {
    /// Read a WIF file.
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<PyDraft> {
        let name = path.display().to_string();
        drawloom_wif::read_file(&path, &Limits::default())
            .map(|r| from_read(r, &name))
            .map_err(|e| WifError::new_err(format!("{name}: {e}")))
    }

    /// Read a WIF draft from its text.
    #[staticmethod]
    fn from_str(text: &str) -> PyResult<PyDraft> {
        drawloom_wif::read_str(text, &Limits::default())
            .map(|r| from_read(r, "<string>"))
            .map_err(|e| WifError::new_err(format!("<string>: {e}")))
    }

    /// The reader's repairs and the sett's, one line each, with the file's line.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    #[getter]
    fn title(&self) -> Option<String> {
        self.draft.text.title.clone()
    }

    #[getter]
    fn ends(&self) -> usize {
        self.draft.ends()
    }

    #[getter]
    fn picks(&self) -> usize {
        self.draft.picks()
    }

    #[getter]
    fn shafts(&self) -> u32 {
        self.draft.shafts
    }

    #[getter]
    fn treadles(&self) -> u32 {
        self.draft.treadles
    }

    /// Whether the draft's tie-up names the shafts that rise.
    #[getter]
    fn rising_shed(&self) -> bool {
        self.draft.rising_shed
    }

    /// The sett in use: `{"epi", "ppi", "ends_per_cm", "picks_per_cm"}`.
    #[getter]
    fn sett<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("epi", self.sett.epi)?;
        d.set_item("ppi", self.sett.ppi)?;
        d.set_item("ends_per_cm", self.sett.epi / 2.54)?;
        d.set_item("picks_per_cm", self.sett.ppi / 2.54)?;
        Ok(d)
    }

    /// `bool[ends, shafts]`: true where the end is threaded on the shaft (shaft 1 first).
    #[getter]
    fn threading<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let d = &self.draft;
        membership(py, &d.threading, d.ends(), d.shafts as usize)
    }

    /// `bool[treadles, shafts]`: true where the treadle is tied to the shaft.
    #[getter]
    fn tieup<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let d = &self.draft;
        membership(py, &d.tieup, d.treadles as usize, d.shafts as usize)
    }

    /// `bool[picks, treadles]`, or `None` for a lift-plan draft.
    #[getter]
    fn treadling<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<bool>>> {
        let d = &self.draft;
        let rows = d
            .treadling
            .as_ref()
            .filter(|_| d.lifting == Lifting::TieupTreadling)?;
        Some(membership(py, rows, d.picks(), d.treadles as usize))
    }

    /// `bool[picks, shafts]`, or `None` for a tie-up-and-treadling draft.
    #[getter]
    fn liftplan<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<bool>>> {
        let d = &self.draft;
        let rows = d
            .liftplan
            .as_ref()
            .filter(|_| d.lifting == Lifting::Liftplan)?;
        Some(membership(py, rows, d.picks(), d.shafts as usize))
    }

    /// `bool[picks, ends]`: true where the warp is up, on the front.
    #[getter]
    fn drawdown<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let weave = &self.weave;
        bools(weave.picks(), weave.ends(), |j, i| {
            weave.warp_on_top(Side::Front, i, j)
        })
        .into_pyarray(py)
    }

    /// `uint8[ends, 3]`: each end's sRGB colour.
    #[getter]
    fn warp_colors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        let weave = &self.weave;
        Array2::from_shape_fn((weave.ends(), 3), |(i, k)| weave.warp[i].rgb8.0[k]).into_pyarray(py)
    }

    /// `uint8[picks, 3]`: each pick's sRGB colour.
    #[getter]
    fn weft_colors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        let weave = &self.weave;
        Array2::from_shape_fn((weave.picks(), 3), |(j, k)| weave.weft[j].rgb8.0[k]).into_pyarray(py)
    }

    /// The draft written back as WIF 1.1 text.
    fn to_wif(&self) -> String {
        drawloom_wif::write_wif(&self.draft)
    }

    fn __repr__(&self) -> String {
        format!(
            "Draft({:?}, {} ends × {} picks, {} shafts)",
            self.draft.text.title.as_deref().unwrap_or(""),
            self.draft.ends(),
            self.draft.picks(),
            self.draft.shafts
        )
    }
}

/// The weave maps of a draft: colour (front and back), grammar and gaps, at every mip level.
#[pyclass(module = "drawloom", name = "WeaveMaps", frozen)]
struct PyMaps {
    maps: WeaveMaps,
}

#[pymethods]
impl PyMaps {
    #[new]
    fn new(draft: &PyDraft) -> PyMaps {
        PyMaps {
            maps: WeaveMaps::new(&draft.weave),
        }
    }

    /// Every level, finest first: a dict of `front` and `back` (float32 `[rows, cols, 3]`,
    /// linear RGB), `grammar` and `gap` (float32 `[rows, cols]`), and `col_width_mm`,
    /// `row_height_mm`.
    fn levels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for l in self.maps.levels() {
            let d = PyDict::new(py);
            for (name, side) in [("front", Side::Front), ("back", Side::Back)] {
                let a = Array3::from_shape_fn((l.height, l.width, 3), |(r, c, k)| {
                    l.texel(side, c, r).color()[k]
                });
                d.set_item(name, a.into_pyarray(py))?;
            }
            let grammar = Array2::from_shape_fn((l.height, l.width), |(r, c)| {
                l.texel(Side::Front, c, r).grammar()
            });
            let gap =
                Array2::from_shape_fn((l.height, l.width), |(r, c)| l.texel(Side::Front, c, r).gap);
            d.set_item("grammar", grammar.into_pyarray(py))?;
            d.set_item("gap", gap.into_pyarray(py))?;
            d.set_item("col_width_mm", PyArray1::from_slice(py, &l.col_width))?;
            d.set_item("row_height_mm", PyArray1::from_slice(py, &l.row_height))?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// Width and height of one repeat, mm.
    #[getter]
    fn size_mm(&self) -> (f32, f32) {
        (self.maps.width_mm(), self.maps.height_mm())
    }
}

/// What `sample` returns: the directions drawn, their values and their densities.
type Drawn<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f32>>,
);

/// The cloth BSDF of a draft.
#[pyclass(module = "drawloom", name = "Cloth", frozen)]
struct PyCloth {
    material: Arc<ClothMaterial>,
}

/// `N × K` rows of an array, checked.
fn rows<const K: usize>(a: &PyReadonlyArray2<f32>, what: &str) -> PyResult<Vec<[f32; K]>> {
    let v = a.as_array();
    if v.ncols() != K {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape (N, {K}), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| std::array::from_fn(|k| r[k]))
        .collect())
}

/// The footprint radius for each of `n` directions: one number for all, or one each.
fn footprints(f: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f32>> {
    if let Ok(x) = f.extract::<f32>() {
        return Ok(vec![x.max(0.0); n]);
    }
    let a: PyReadonlyArray1<f32> = f.extract().map_err(|_| {
        PyValueError::new_err("footprint: a number, or a float32 array of one per direction")
    })?;
    let v = a.as_array();
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "footprint: {} values for {n} directions",
            v.len()
        )));
    }
    Ok(v.iter().map(|x| x.max(0.0)).collect())
}

/// The face `wo` sees and the directions in that face's frame (as `drawloom bsdf eval`).
fn facing(wo: Vec3, wi: Vec3) -> (Side, Vec3, Vec3) {
    let flip = |w: Vec3| Vec3::new(w.x, -w.y, -w.z);
    if wo.z < 0.0 {
        (Side::Back, flip(wo), flip(wi))
    } else {
        (Side::Front, wo, wi)
    }
}

fn to_array2<const K: usize>(py: Python<'_>, v: Vec<[f32; K]>) -> Bound<'_, PyArray2<f32>> {
    let n = v.len();
    Array2::from_shape_vec((n, K), v.into_iter().flatten().collect())
        .expect("N × K values")
        .into_pyarray(py)
}

#[pymethods]
impl PyCloth {
    /// The cloth of `draft`, with any cloth parameter as a keyword (`drawloom params` lists
    /// them): `Cloth(draft, tau=0.5, warp="silk")`.
    #[new]
    #[pyo3(signature = (draft, **params))]
    fn new(draft: &PyDraft, params: Option<&Bound<'_, PyDict>>) -> PyResult<PyCloth> {
        let mut p = ClothParams::default();
        if let Some(params) = params {
            for (k, v) in params.iter() {
                let key: String = k.extract()?;
                let value = match v.extract::<bool>() {
                    Ok(b) => b.to_string(),
                    Err(_) => v.str()?.to_string(),
                };
                p.set(&key, &value)
                    .map_err(|e| ParamError::new_err(format!("{key}={value}: {e}")))?;
            }
        }
        p.validate()
            .map_err(|e| ParamError::new_err(e.to_string()))?;
        let material =
            ClothMaterial::new(&draft.weave, p).map_err(|e| ParamError::new_err(e.to_string()))?;
        Ok(PyCloth {
            material: Arc::new(material),
        })
    }

    /// `f(wo, wi)` (without the cosine) at fabric points `uv` (mm): float32 `[N, 3]`.
    #[pyo3(signature = (uv, wi, wo, footprint = None))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<f32>,
        wi: PyReadonlyArray2<f32>,
        wo: PyReadonlyArray2<f32>,
        footprint: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let out = self.pairs(py, &uv, &wi, &wo, footprint, |b, o, i| {
            b.eval(o, i).to_array()
        })?;
        Ok(to_array2(py, out))
    }

    /// The density `sample` draws `wi` with: float32 `[N]`.
    #[pyo3(signature = (uv, wi, wo, footprint = None))]
    fn pdf<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<f32>,
        wi: PyReadonlyArray2<f32>,
        wo: PyReadonlyArray2<f32>,
        footprint: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let out = self.pairs(py, &uv, &wi, &wo, footprint, |b, o, i| b.pdf(o, i))?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Draw `wi` for each `wo` from three uniform numbers `u` (`[N, 3]`: the lobe, then two
    /// for the direction): `(wi [N, 3], f [N, 3], pdf [N])`, zeros where nothing is drawn.
    #[pyo3(signature = (uv, wo, u, footprint = None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<f32>,
        wo: PyReadonlyArray2<f32>,
        u: PyReadonlyArray2<f32>,
        footprint: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Drawn<'py>> {
        let (uv, wo, u) = (
            rows::<2>(&uv, "uv")?,
            rows::<3>(&wo, "wo")?,
            rows::<3>(&u, "u")?,
        );
        same_length(&[uv.len(), wo.len(), u.len()])?;
        let fp = self.footprint_of(footprint, uv.len())?;
        let m = &self.material;
        let out: Vec<([f32; 3], [f32; 3], f32)> = py.allow_threads(|| {
            (0..uv.len())
                .into_par_iter()
                .map(|k| {
                    let (side, o, _) = facing(Vec3::from(wo[k]), Vec3::Z);
                    let b = m.bsdf(side, uv[k][0], uv[k][1], Footprint::round(fp[k]));
                    match b.sample(o, u[k][0], [u[k][1], u[k][2]]) {
                        Some(s) => {
                            // Back in the caller's frame.
                            let wi = if side == Side::Back {
                                Vec3::new(s.wi.x, -s.wi.y, -s.wi.z)
                            } else {
                                s.wi
                            };
                            (wi.to_array(), s.f.to_array(), s.pdf)
                        }
                        None => ([0.0; 3], [0.0; 3], 0.0),
                    }
                })
                .collect()
        });
        let wi = to_array2(py, out.iter().map(|o| o.0).collect());
        let f = to_array2(py, out.iter().map(|o| o.1).collect());
        let pdf = PyArray1::from_vec(py, out.iter().map(|o| o.2).collect());
        Ok((wi, f, pdf))
    }

    /// What passes straight through the gaps seen along `wo` (Mitsuba's null lobe, stochastic
    /// alpha): float32 `[N, 3]`.
    #[pyo3(signature = (uv, wo, footprint = None))]
    fn pass_through<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<f32>,
        wo: PyReadonlyArray2<f32>,
        footprint: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (uv, wo) = (rows::<2>(&uv, "uv")?, rows::<3>(&wo, "wo")?);
        same_length(&[uv.len(), wo.len()])?;
        let fp = self.footprint_of(footprint, uv.len())?;
        let m = &self.material;
        let out: Vec<[f32; 3]> = py.allow_threads(|| {
            (0..uv.len())
                .into_par_iter()
                .map(|k| {
                    let (side, o, _) = facing(Vec3::from(wo[k]), Vec3::Z);
                    m.bsdf(side, uv[k][0], uv[k][1], Footprint::round(fp[k]))
                        .pass_through(o)
                        .to_array()
                })
                .collect()
        });
        Ok(to_array2(py, out))
    }

    /// Width and height of one repeat, mm.
    #[getter]
    fn repeat_mm(&self) -> (f32, f32) {
        (
            self.material.maps().width_mm(),
            self.material.maps().height_mm(),
        )
    }
}

impl PyCloth {
    /// `f(bsdf, wo, wi)` for each row, in each `wo`'s face and frame, on rayon's threads with
    /// the GIL released.
    fn pairs<T: Send>(
        &self,
        py: Python<'_>,
        uv: &PyReadonlyArray2<f32>,
        wi: &PyReadonlyArray2<f32>,
        wo: &PyReadonlyArray2<f32>,
        footprint: Option<&Bound<'_, PyAny>>,
        f: impl Fn(&drawloom_cloth::Bsdf<'_>, Vec3, Vec3) -> T + Sync,
    ) -> PyResult<Vec<T>> {
        let (uv, wi, wo) = (
            rows::<2>(uv, "uv")?,
            rows::<3>(wi, "wi")?,
            rows::<3>(wo, "wo")?,
        );
        same_length(&[uv.len(), wi.len(), wo.len()])?;
        let fp = self.footprint_of(footprint, uv.len())?;
        let m = &self.material;
        Ok(py.allow_threads(|| {
            (0..uv.len())
                .into_par_iter()
                .map(|k| {
                    let (side, o, i) = facing(Vec3::from(wo[k]), Vec3::from(wi[k]));
                    f(
                        &m.bsdf(side, uv[k][0], uv[k][1], Footprint::round(fp[k])),
                        o,
                        i,
                    )
                })
                .collect()
        }))
    }

    fn footprint_of(&self, f: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<f32>> {
        match f {
            Some(f) => footprints(f, n),
            None => Ok(vec![0.0; n]),
        }
    }
}

fn same_length(lens: &[usize]) -> PyResult<()> {
    if lens.windows(2).any(|w| w[0] != w[1]) {
        return Err(PyValueError::new_err(format!(
            "the arrays have different numbers of rows: {lens:?}"
        )));
    }
    Ok(())
}

/// A Python value as TOML: dicts, lists, strings, booleans, integers and floats.
fn to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, x) in d.iter() {
            t.insert(k.extract::<String>()?, to_toml(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(l) = v.downcast::<PyList>() {
        return Ok(toml::Value::Array(
            l.iter().map(|x| to_toml(&x)).collect::<PyResult<_>>()?,
        ));
    }
    if let Ok(b) = v.extract::<bool>() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(t) = v.downcast::<pyo3::types::PyTuple>() {
        return Ok(toml::Value::Array(
            t.iter().map(|x| to_toml(&x)).collect::<PyResult<_>>()?,
        ));
    }
    Err(SceneError::new_err(format!(
        "a scene value drawloom cannot read: {v}"
    )))
}

/// Render a scene: a path to a scene file, or a dict of its tables (paths in it relative to
/// the working folder). `width`, `height`, `spp`, `max_depth` and `seed` override the scene's.
/// Returns float32 `[height, width, 3]`, linear radiance.
#[pyfunction]
#[pyo3(signature = (scene, width = None, height = None, spp = None, max_depth = None, seed = None))]
fn render<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    width: Option<usize>,
    height: Option<usize>,
    spp: Option<usize>,
    max_depth: Option<usize>,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let loaded = if let Ok(path) = scene.extract::<PathBuf>() {
        drawloom_render::load_scene(&path)
            .map_err(|e| SceneError::new_err(format!("{}: {e}", path.display())))?
    } else {
        let text = toml::to_string(&to_toml(scene)?)
            .map_err(|e| SceneError::new_err(format!("the scene dict: {e}")))?;
        let here = std::env::current_dir()
            .unwrap_or_default()
            .join("<dict>.toml");
        drawloom_render::parse_scene(&text, &here)
            .map_err(|e| SceneError::new_err(format!("the scene dict: {e}")))?
    };
    let mut settings = loaded.settings;
    settings.width = width.unwrap_or(settings.width);
    settings.height = height.unwrap_or(settings.height);
    settings.spp = spp.unwrap_or(settings.spp);
    settings.max_depth = max_depth.unwrap_or(settings.max_depth);
    settings.seed = seed.unwrap_or(settings.seed);
    let (w, h) = (settings.width, settings.height);
    drawloom_render::limits::IMAGE_PIXELS
        .check((w * h) as u64)
        .map_err(|e| SceneError::new_err(e.to_string()))?;
    let camera = loaded.camera.with_aspect(w as f32 / h as f32);
    let pixels: Vec<f32> = py.allow_threads(|| {
        let tracer = drawloom_render::PathTracer::new(&loaded.scene, camera, settings);
        let mut acc = drawloom_render::Accumulator::unguided(w, h);
        tracer.add_samples(&mut acc, settings.spp.max(1) as u32, &|| {});
        acc.film()
            .pixels
            .iter()
            .flat_map(|p| p.to_array())
            .collect()
    });
    Ok(Array3::from_shape_vec((h, w, 3), pixels)
        .expect("h × w × 3 values")
        .into_pyarray(py))
}

#[pymodule]
fn _drawloom(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDraft>()?;
    m.add_class::<PyMaps>()?;
    m.add_class::<PyCloth>()?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add("WifError", m.py().get_type::<WifError>())?;
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("ParamError", m.py().get_type::<ParamError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
