//! The shared artefacts of the chapter-3 experiments, each computed once per config and cached
//! through [`ArtefactCache`]: the babbling recordings per tool, the autoencoder, the body model,
//! the body modulation (Ce or PB, per seed) and the test motions' trials (inferred codes,
//! generated motions, executions; [`super::trials`]).
//!
//! [`Ch3Config::full`] is the thesis's setting where it gives one (Table 3.1's 7,680 training
//! images and Hessian-free training, Table 3.2's network, 64 grasping motions per tool) and
//! babble's where it does not (iteration counts, learning rates). [`Ch3Config::quick`] is
//! CI-sized: a smaller autoencoder (768-100-15-100-768) trained by Adam on every fourth image,
//! and a few hundred BPTT iterations.

use std::path::Path;

use babble_nn::autoencoder::first_order::{AdamParams, train_adam};
use babble_nn::autoencoder::hessian_free::{self, HfParams};
use babble_nn::autoencoder::{self as ae, Autoencoder, AutoencoderConfig, Control, TrainReport};
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{self, MtrnnModel, MtrnnParams};
use babble_nn::optim::OptimiserConfig;
use babble_table::{Motion, ToolKind, WorldParams};
use serde::{Deserialize, Serialize};

use super::data::ToolData;
use super::generation::GenerationConfig;
use super::model::{
    Modulator, Record, TrainSettings, Trained, body_model, embed_body, modulation, twin_index,
};
use super::trials::{TargetImage, TrialInputs, TrialRecord, run_trials};
use crate::error::{Error, Result};
use crate::output::{read_json, write_json};
use crate::reproduce::{ArtefactCache, Event, Progress};

/// The tools of the teaching data (§3.3.2): the one definition of "trained tool".
pub const TRAINED_TOOLS: [ToolKind; 2] = [ToolKind::I, ToolKind::T];

/// The tools of Figure 3.12 in its order (every tool but the bare hand).
pub const TOOLS: [ToolKind; 7] =
    [ToolKind::I, ToolKind::T, ToolKind::L, ToolKind::ReverseL, ToolKind::J, ToolKind::SideBar, ToolKind::C];

/// Whether `tool` is in the teaching data ([`TRAINED_TOOLS`]).
pub fn is_trained(tool: ToolKind) -> bool {
    TRAINED_TOOLS.contains(&tool)
}

/// How the autoencoder is trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum AeTrainer {
    /// Hessian-free (the thesis's method, §3.2.1.1).
    HessianFree(HfParams),
    /// Adam (a faster stand-in for quick runs).
    Adam(AdamParams),
}

impl AeTrainer {
    /// Trains `net` on `images` (rows of pixels) by this method, `callback` seeing each
    /// progress report (and stopping the run with [`Control::Stop`]): the one way chapter 3,
    /// `babble features train` and the Python `babble.Autoencoder.fit` train an autoencoder.
    pub fn fit(
        &self,
        net: &mut Autoencoder,
        images: &Matrix,
        callback: impl FnMut(&ae::Progress, &Autoencoder) -> Control,
    ) -> Result<TrainReport> {
        Ok(match self {
            AeTrainer::HessianFree(p) => hessian_free::train(net, images, p, callback)?,
            AeTrainer::Adam(p) => train_adam(net, images, p, callback)?,
        })
    }
}

/// The autoencoder artefact's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeSettings {
    /// Network design. Full: Table 3.1.
    pub network: AutoencoderConfig,
    /// Trainer. Full: Hessian-free with babble's defaults.
    pub trainer: AeTrainer,
    /// Every `image_stride`-th training image is used. Full 1 (7,680 images, Table 3.1).
    pub image_stride: usize,
}

/// Everything the chapter-3 pipeline depends on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ch3Config {
    /// The tabletop world. Default: babble-table's (§3.3).
    pub world: WorldParams,
    /// Seed of the babbling recordings. Default 0. (The teaching data's tools are
    /// [`TRAINED_TOOLS`].)
    pub data_seed: u64,
    /// Autoencoder.
    pub autoencoder: AeSettings,
    /// Body-model training (§3.2.1).
    pub body: TrainSettings,
    /// Modulation training (§3.2.2).
    pub modulation: TrainSettings,
    /// Motion generation (§3.2.3).
    pub generation: GenerationConfig,
    /// Grasping test motions per tool (Figure 3.12). Full 64 (§3.4.5).
    pub test_motions: usize,
}

impl Default for Ch3Config {
    fn default() -> Self {
        Self::full()
    }
}

impl Ch3Config {
    /// Thesis-sized (module doc).
    pub fn full() -> Self {
        Self {
            world: WorldParams::default(),
            data_seed: 0,
            autoencoder: AeSettings {
                network: AutoencoderConfig::default(),
                trainer: AeTrainer::HessianFree(HfParams::default()),
                image_stride: 1,
            },
            body: TrainSettings { iterations: 50_000, ..TrainSettings::default() },
            modulation: TrainSettings { iterations: 20_000, record_every: 1_000, ..TrainSettings::default() },
            generation: GenerationConfig::default(),
            test_motions: 64,
        }
    }

    /// CI-sized (module doc).
    pub fn quick() -> Self {
        let fast =
            OptimiserConfig { learning_rate: 3e-3, init_learning_rate: 3e-2, ..OptimiserConfig::default() };
        Self {
            autoencoder: AeSettings {
                network: AutoencoderConfig {
                    layers: vec![768, 100, 15, 100, 768],
                    ..AutoencoderConfig::default()
                },
                trainer: AeTrainer::Adam(AdamParams { epochs: 10, batch_size: 50, ..AdamParams::default() }),
                image_stride: 4,
            },
            body: TrainSettings {
                iterations: 1500,
                optimiser: fast.clone(),
                record_every: 0,
                ..TrainSettings::default()
            },
            modulation: TrainSettings {
                iterations: 800,
                optimiser: fast,
                record_every: 100,
                ..TrainSettings::default()
            },
            generation: GenerationConfig { iterations: 60, candidates: 8, ..GenerationConfig::default() },
            test_motions: 8,
            ..Self::full()
        }
    }

    /// Indices (into [`Motion::all_for`]) of the grasping test motions: the first
    /// `test_motions` of the permutation `i -> 37 i mod 64` of the 64 grasping motions (all 64
    /// at full size; a subset that varies location, touch, stretch and finish otherwise).
    pub fn test_indices(&self) -> Vec<usize> {
        let n = self.test_motions.clamp(1, 64);
        (0..n).map(|i| 64 + (37 * i) % 64).collect()
    }

    /// The test pairs: [`Ch3Config::test_indices`] (grasping) followed by their non-grasping
    /// twins (the same indices − 64), the motion set of Figures 3.7-3.9 and 3.11.
    pub fn test_pairs(&self) -> Vec<usize> {
        let grasping = self.test_indices();
        grasping.iter().copied().chain(grasping.iter().map(|i| i - 64)).collect()
    }
}

/// A file-name-safe tool name.
pub(crate) fn tool_slug(tool: ToolKind) -> &'static str {
    if tool == ToolKind::SideBar { "sidebar" } else { tool.name() }
}

/// The teaching data: motions and sequences of the trained tools.
#[derive(Debug, Clone)]
pub struct Teaching {
    /// Every motion of the trained tools (I then T, Motion::all_for order each).
    pub motions: Vec<Motion>,
    /// Their sequences (`30 x 19`).
    pub sequences: Vec<Matrix>,
}

impl Teaching {
    /// The non-grasping motions and sequences (the body model's data).
    pub fn non_grasping(&self) -> (Vec<Motion>, Vec<Matrix>) {
        self.motions
            .iter()
            .zip(&self.sequences)
            .filter(|(m, _)| !m.grasp)
            .map(|(m, s)| (*m, s.clone()))
            .unzip()
    }
}

/// The cached pipeline of one config.
pub struct Pipeline<'a> {
    /// The config.
    pub config: Ch3Config,
    cache: &'a ArtefactCache,
    progress: &'a dyn Progress,
}

impl std::fmt::Debug for Pipeline<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pipeline").field("config", &self.config).finish_non_exhaustive()
    }
}

impl<'a> Pipeline<'a> {
    /// A pipeline over `cache`.
    pub fn new(config: Ch3Config, cache: &'a ArtefactCache, progress: &'a dyn Progress) -> Self {
        Self { config, cache, progress }
    }

    fn announce(&self, name: &str, cached: bool) {
        self.progress.event(Event::Artefact { name, cached });
    }

    fn report(&self, name: &str, fraction: f64, message: &str) {
        self.progress.event(Event::CellProgress { experiment: "ch3", cell: name, fraction, message });
    }

    /// The recordings of `indices` of `tool` (all 128 for a trained tool).
    pub fn tool_data(&self, tool: ToolKind, indices: &[usize]) -> Result<ToolData> {
        let c = &self.config;
        let name = format!("ch3-tabletop-{}", tool_slug(tool));
        let key = (&c.world, c.data_seed, tool.name(), indices);
        let (dir, cached) = self.cache.get_or_compute(&name, &key, |dir| {
            ToolData::generate(tool, indices, &c.world, c.data_seed)?.save(&dir.join("data.npz"))
        })?;
        self.announce(&name, cached);
        ToolData::load(tool, &dir.join("data.npz"))
    }

    /// Every motion of a trained tool.
    pub fn training_tool(&self, tool: ToolKind) -> Result<ToolData> {
        self.tool_data(tool, &(0..128).collect::<Vec<_>>())
    }

    /// The trained autoencoder with its feature scaling: the one autoencoder of a run, which
    /// every chapter-3 figure, Figure 3.13 and the SOM comparison included, uses.
    pub fn autoencoder(&self) -> Result<Autoencoder> {
        Ok(Autoencoder::load(&self.autoencoder_dir()?.join("model"))?)
    }

    /// The autoencoder's `training.json`: `seconds`, `images`, `iterations`, `mse` and the
    /// progress `history`.
    pub fn autoencoder_training(&self) -> Result<serde_json::Value> {
        read_json(&self.autoencoder_dir()?.join("training.json"))
    }

    /// The `ch3-autoencoder` artefact's folder, trained if missing.
    fn autoencoder_dir(&self) -> Result<std::path::PathBuf> {
        let c = &self.config;
        let key = (&c.world, c.data_seed, &TRAINED_TOOLS, &c.autoencoder);
        let (dir, cached) = self.cache.get_or_compute("ch3-autoencoder", &key, |dir| {
            let images = self.training_images()?;
            let mut net = Autoencoder::new(c.autoencoder.network.clone())?;
            let started = std::time::Instant::now();
            let report = self.train_autoencoder(&mut net, &images)?;
            net.fit_scaling(&images)?;
            net.save(&dir.join("model"))?;
            let info = serde_json::json!({"seconds": started.elapsed().as_secs_f64(), "images": images.rows(),
                "iterations": report.iterations, "mse": net.reconstruction_mse(&images)?, "history": report.history});
            write_json(&dir.join("training.json"), &info)
        })?;
        self.announce("ch3-autoencoder", cached);
        Ok(dir)
    }

    fn train_autoencoder(&self, net: &mut Autoencoder, images: &Matrix) -> Result<TrainReport> {
        let trainer = &self.config.autoencoder.trainer;
        trainer.fit(net, images, |pr, _| {
            let (fraction, message) = match trainer {
                AeTrainer::HessianFree(p) => {
                    (pr.iteration as f64 / p.max_iterations.max(1) as f64, format!("HF loss {:.3}", pr.loss))
                }
                AeTrainer::Adam(_) => (0.0, format!("Adam step {}, loss {:.3}", pr.iteration, pr.loss)),
            };
            self.report("autoencoder", fraction, &message);
            Control::Continue
        })
    }

    /// The autoencoder's training images: every `image_stride`-th image of the trained tools
    /// (Table 3.1's 7,680 at stride 1).
    pub fn training_images(&self) -> Result<Matrix> {
        let mut rows = Vec::new();
        for t in TRAINED_TOOLS {
            rows.push(self.tool_images(t)?);
        }
        let cols = rows.first().map_or(0, Matrix::cols);
        let data: Vec<f64> = rows.iter().flat_map(|m| m.as_slice().iter().copied()).collect();
        Matrix::from_vec(data.len() / cols.max(1), cols, data)
            .ok_or_else(|| Error::data("ch3 images", "ragged images"))
    }

    /// The camera images `tool`'s reconstructions are scored on, one per row: every motion of a
    /// trained tool, the test pairs ([`Ch3Config::test_pairs`]) of another (all 128 motions at
    /// full size), every `image_stride`-th image.
    pub fn tool_images(&self, tool: ToolKind) -> Result<Matrix> {
        let d = self.tool_images_data(tool)?;
        let stride = self.config.autoencoder.image_stride.max(1);
        let data: Vec<f64> = d.images.chunks(d.pixels).step_by(stride).flatten().copied().collect();
        Matrix::from_vec(data.len() / d.pixels.max(1), d.pixels, data)
            .ok_or_else(|| Error::data("ch3 images", "ragged images"))
    }

    /// The recordings [`Pipeline::tool_images`] takes `tool`'s images from: every motion of a
    /// trained tool, the test pairs of another. Image `i` of `tool_images` is sample
    /// `i * image_stride` of these, motion-major.
    pub fn tool_images_data(&self, tool: ToolKind) -> Result<ToolData> {
        if is_trained(tool) {
            self.training_tool(tool)
        } else {
            self.tool_data(tool, &self.config.test_pairs())
        }
    }

    /// The teaching sequences of the trained tools.
    pub fn teaching(&self, ae: &Autoencoder) -> Result<Teaching> {
        let (mut motions, mut sequences) = (Vec::new(), Vec::new());
        for t in TRAINED_TOOLS {
            let d = self.training_tool(t)?;
            let f = d.features(ae)?;
            motions.extend_from_slice(&d.motions);
            sequences.extend((0..d.len()).map(|k| d.sequence(k, &f)));
        }
        Ok(Teaching { motions, sequences })
    }

    /// The body model (§3.2.1) with the motions of its rows.
    pub fn body(&self, teaching: &Teaching) -> Result<(Trained, Vec<Motion>)> {
        let c = &self.config;
        let key = (&c.world, c.data_seed, &TRAINED_TOOLS, &c.autoencoder, &c.body);
        let (motions, seqs) = teaching.non_grasping();
        let (dir, cached) = self.cache.get_or_compute("ch3-body", &key, |dir| {
            let total = c.body.iterations.max(1) as f64;
            let t = body_model(&seqs, &c.body, &mut |it, mse| {
                self.report("body", it as f64 / total, &format!("iteration {it}, MSE {mse:.5}"));
            })?;
            save_trained(dir, &t)
        })?;
        self.announce("ch3-body", cached);
        Ok((load_trained(&dir)?, motions))
    }

    /// The body modulation with `modulator` and `seed` (§3.2.2, §3.5.2).
    pub fn modulated(&self, teaching: &Teaching, modulator: Modulator, seed: u64) -> Result<Trained> {
        let c = &self.config;
        let settings = TrainSettings { seed, ..c.modulation.clone() };
        let key = (&c.world, c.data_seed, &TRAINED_TOOLS, &c.autoencoder, &c.body, &settings, modulator);
        let name = format!("ch3-modulation-{}", modulator.group());
        let (body, body_motions) = self.body(teaching)?;
        let (dir, cached) = self.cache.get_or_compute(&name, &key, |dir| {
            let twin = twin_index(&body_motions, &teaching.motions)?;
            let (model, params) = embed_body(&body.model, &body.params, modulator, &twin, seed)?;
            let total = settings.iterations.max(1) as f64;
            let t = modulation(model, params, modulator, &teaching.sequences, &settings, &mut |it, mse| {
                self.report(&name, it as f64 / total, &format!("iteration {it}, MSE {mse:.5}"));
            })?;
            save_trained(dir, &t)
        })?;
        self.announce(&name, cached);
        load_trained(&dir)
    }

    /// The Ce-modulated network (seed 0) shown motions `indices` of `tool` with their target
    /// image at sample `st`: inferred codes, generated motions and their executions
    /// ([`super::trials`]), cached per tool, motion set, `st` and target image.
    pub fn trials(
        &self,
        tool: ToolKind,
        indices: &[usize],
        st: usize,
        target: TargetImage,
    ) -> Result<Vec<TrialRecord>> {
        let c = &self.config;
        let generation = GenerationConfig { st, ..c.generation.clone() };
        let name = format!("ch3-trials-{}", tool_slug(tool));
        let key = (
            (&c.world, c.data_seed, &TRAINED_TOOLS, &c.autoencoder, &c.body, &c.modulation),
            (&generation, tool.name(), indices, target),
        );
        let (dir, cached) = self.cache.get_or_compute(&name, &key, |dir| {
            let ae = self.autoencoder()?;
            let teaching = self.teaching(&ae)?;
            let net = self.modulated(&teaching, Modulator::Ce, 0)?;
            let data = self.tool_data(tool, indices)?;
            let table = babble_table::TableModel::new(c.world.clone())?;
            let inputs = TrialInputs {
                table: &table,
                ae: &ae,
                model: &net.model,
                params: &net.params,
                generation: &generation,
                target,
            };
            write_json(&dir.join("trials.json"), &run_trials(&inputs, &data)?)
        })?;
        self.announce(&name, cached);
        read_json(&dir.join("trials.json"))
    }
}

fn save_trained(dir: &Path, t: &Trained) -> Result<()> {
    mtrnn::io::save(&t.model, &t.params, &dir.join("weights.safetensors"), &dir.join("model.json"))?;
    write_json(&dir.join("records.json"), &t.records)
}

fn load_trained(dir: &Path) -> Result<Trained> {
    let (model, params): (MtrnnModel, MtrnnParams) =
        mtrnn::io::load(&dir.join("weights.safetensors"), &dir.join("model.json"))?;
    let records: Vec<Record> = read_json(&dir.join("records.json"))?;
    Ok(Trained { model, params, records })
}
