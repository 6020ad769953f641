//! On-disk checkpoints: one safetensors file of every array plus a JSON manifest.
//!
//! Layout of a checkpoint directory:
//! * `rl-state-<seq>.safetensors`: weights (online and target), Adam moments and the
//!   replay buffer;
//! * `rl-manifest.json`: policy name, format version, network shape, config, counters,
//!   RNG position, and the name, size and FNV-1a checksum of the state file.
//!
//! [`copy_without_replay`] makes the small copy that a results directory keeps of a
//! finished run: the same layout with the replay arrays empty, marked `replay_dropped`.
//!
//! The manifest is the commit point. A save writes a new state file under a fresh
//! sequence number, then replaces the manifest by an atomic rename, and only then deletes
//! the previous state file. A process killed at any moment therefore leaves either the
//! old or the new checkpoint intact, never a mix; the checksum catches later damage.
//! (Renaming a whole temporary directory over the old one is not atomic on POSIX when the
//! target exists, which is why the commit point is a file.)

use std::collections::BTreeMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use super::RlError;

/// File name of the manifest inside a checkpoint directory.
pub(crate) const MANIFEST: &str = "rl-manifest.json";
const FORMAT: &str = "skylane-rl-checkpoint";
const VERSION: u32 = 1;
const STATE_PREFIX: &str = "rl-state-";
const STATE_SUFFIX: &str = ".safetensors";
/// Name prefix of the replay buffer's arrays in the state file.
const REPLAY_PREFIX: &str = "replay.";

/// Training progress that a resumed run continues from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct Counters {
    /// Training episodes finished.
    pub episodes: u64,
    /// Training decision steps (drives ε).
    pub decisions: u64,
    /// Transitions pushed to the replay buffer.
    pub transitions: u64,
    /// Gradient updates (drives target sync and λ).
    pub updates: u64,
    /// Transitions since the last update, carried so the update cadence continues.
    pub since_learn: u64,
}

/// Serialisable position of a ChaCha8 stream.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct RngState {
    seed: String,
    stream: u64,
    /// u128 as decimal text: JSON numbers can't hold it.
    word_pos: String,
}

impl RngState {
    pub fn capture(rng: &ChaCha8Rng) -> RngState {
        RngState {
            seed: rng.get_seed().iter().map(|b| format!("{b:02x}")).collect(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    pub fn restore(&self) -> Option<ChaCha8Rng> {
        use rand::SeedableRng;
        if self.seed.len() != 64 || !self.seed.is_ascii() {
            return None;
        }
        let mut seed = [0u8; 32];
        for (i, byte) in seed.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&self.seed[2 * i..2 * i + 2], 16).ok()?;
        }
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos.parse().ok()?);
        Some(rng)
    }
}

/// Where the replay ring stood.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct ReplayMeta {
    pub capacity: usize,
    pub len: usize,
    pub head: usize,
}

/// The manifest, minus the state-file fields that [`write`] fills in.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Manifest {
    pub format: String,
    pub version: u32,
    pub policy: String,
    pub state_len: usize,
    pub action_count: usize,
    pub objectives: usize,
    /// Layer widths, input first.
    pub layers: Vec<usize>,
    pub config: serde_json::Value,
    pub counters: Counters,
    pub adam_step: u64,
    pub rng: RngState,
    pub replay: ReplayMeta,
    /// What the state vectors mean ([`crate::features::STATE_LAYOUT`]); absent (0) in
    /// checkpoints written before the layout was recorded, which fed layout 1.
    #[serde(default)]
    pub state_layout: u32,
    /// Set on a copy made by [`copy_without_replay`]: its replay ring is empty, so it
    /// serves evaluation but would restart training's replay from nothing. Absent (false)
    /// in every full checkpoint, which keeps their manifests as they were.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub replay_dropped: bool,
    #[serde(default)]
    pub state_file: String,
    #[serde(default)]
    pub state_bytes: u64,
    #[serde(default)]
    pub state_fnv1a64: String,
}

impl Manifest {
    /// A manifest for this crate's current format.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        policy: &str,
        state_len: usize,
        action_count: usize,
        objectives: usize,
        layers: Vec<usize>,
        config: serde_json::Value,
        counters: Counters,
        adam_step: u64,
        rng: RngState,
        replay: ReplayMeta,
    ) -> Manifest {
        Manifest {
            format: FORMAT.to_string(),
            version: VERSION,
            state_layout: crate::features::STATE_LAYOUT,
            policy: policy.to_string(),
            state_len,
            action_count,
            objectives,
            layers,
            config,
            counters,
            adam_step,
            rng,
            replay,
            replay_dropped: false,
            state_file: String::new(),
            state_bytes: 0,
            state_fnv1a64: String::new(),
        }
    }
}

/// One array to store.
pub(crate) enum Array<'a> {
    F32(&'a [f32]),
    U32(&'a [u32]),
    U8(&'a [u8]),
}

/// Named arrays with their shapes.
pub(crate) type Arrays<'a> = Vec<(String, Vec<usize>, Array<'a>)>;

/// 64-bit FNV-1a: dependency-free and stable across Rust versions, enough to catch
/// truncation and bit rot (not an adversary).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RlError + '_ {
    move |source| RlError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` so that `path` holds either its old content or all of
/// `bytes`: temporary file, fsync, rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RlError> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    {
        let mut f = fs::File::create(&tmp).map_err(io(&tmp))?;
        f.write_all(bytes).map_err(io(&tmp))?;
        f.sync_all().map_err(io(&tmp))?;
    }
    fs::rename(&tmp, path).map_err(io(path))
}

fn sequence_of(name: &str) -> Option<u64> {
    name.strip_prefix(STATE_PREFIX)?
        .strip_suffix(STATE_SUFFIX)?
        .parse()
        .ok()
}

/// One array as stored: name, element type, shape and little-endian bytes.
type Encoded = (String, Dtype, Vec<usize>, Vec<u8>);

/// Saves `arrays` and `manifest` into `dir` (created if needed), replacing any
/// checkpoint there atomically.
pub(crate) fn write(dir: &Path, manifest: Manifest, arrays: Arrays<'_>) -> Result<(), RlError> {
    let encoded: Vec<Encoded> = arrays
        .into_iter()
        .map(|(name, shape, array)| {
            let (dtype, bytes) = match array {
                Array::F32(v) => (Dtype::F32, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
                Array::U32(v) => (Dtype::U32, v.iter().flat_map(|x| x.to_le_bytes()).collect()),
                Array::U8(v) => (Dtype::U8, v.to_vec()),
            };
            (name, dtype, shape, bytes)
        })
        .collect();
    write_encoded(dir, manifest, &encoded)
}

/// Copies the checkpoint in `from` to `to` (replacing one there) with every array of
/// the replay buffer emptied: the networks, Adam moments, RNG position and counters stay,
/// which is all that evaluation reads, at a small fraction of the size. The copy is
/// marked `replay_dropped`, for training to refuse to resume from it.
pub(crate) fn copy_without_replay(from: &Path, to: &Path) -> Result<(), RlError> {
    let mut manifest = read_manifest(from)?;
    let file = StateFile::open(from, &manifest)?;
    let tensors = SafeTensors::deserialize(&file.bytes).map_err(|e| RlError::Corrupt {
        path: from.to_path_buf(),
        reason: format!("state file is not safetensors: {e}"),
    })?;
    let mut encoded: Vec<Encoded> = Vec::new();
    for (name, view) in tensors.tensors() {
        if name.starts_with(REPLAY_PREFIX) {
            let mut shape = view.shape().to_vec();
            shape[0] = 0; // every replay array is indexed by transition first
            encoded.push((name, view.dtype(), shape, Vec::new()));
        } else {
            encoded.push((
                name,
                view.dtype(),
                view.shape().to_vec(),
                view.data().to_vec(),
            ));
        }
    }
    encoded.sort_by(|a, b| a.0.cmp(&b.0));
    manifest.replay.len = 0;
    manifest.replay.head = 0;
    manifest.replay_dropped = true;
    write_encoded(to, manifest, &encoded)
}

/// The commit protocol of the module docs: a fresh state file, then the manifest.
fn write_encoded(dir: &Path, mut manifest: Manifest, encoded: &[Encoded]) -> Result<(), RlError> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let mut views = Vec::with_capacity(encoded.len());
    for (name, dtype, shape, bytes) in encoded {
        let view = TensorView::new(*dtype, shape.clone(), bytes).map_err(|e| RlError::Corrupt {
            path: dir.to_path_buf(),
            reason: format!("cannot encode array {name}: {e}"),
        })?;
        views.push((name.clone(), view));
    }
    let blob = safetensors::serialize(views, None).map_err(|e| RlError::Corrupt {
        path: dir.to_path_buf(),
        reason: format!("cannot encode state: {e}"),
    })?;

    let listing = fs::read_dir(dir).map_err(io(dir))?;
    let mut old_states = Vec::new();
    let mut next_seq = 0;
    for entry in listing.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if let Some(seq) = sequence_of(&name) {
            next_seq = next_seq.max(seq + 1);
            old_states.push(entry.path());
        } else if name.starts_with("rl-") && name.contains(".tmp-") {
            // Leftover temporaries of a killed save.
            let _ = fs::remove_file(entry.path());
        }
    }
    let state_file = format!("{STATE_PREFIX}{next_seq:06}{STATE_SUFFIX}");
    write_atomic(&dir.join(&state_file), &blob)?;

    manifest.state_file = state_file;
    manifest.state_bytes = blob.len() as u64;
    manifest.state_fnv1a64 = format!("{:016x}", fnv1a64(&blob));
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| RlError::Corrupt {
        path: dir.to_path_buf(),
        reason: format!("cannot encode manifest: {e}"),
    })?;
    write_atomic(&dir.join(MANIFEST), text.as_bytes())?;
    // Make the renames durable before the old state file goes away.
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    for old in old_states {
        let _ = fs::remove_file(old);
    }
    Ok(())
}

/// Whether `dir` holds a checkpoint manifest (not whether it is valid).
pub(crate) fn exists(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file()
}

/// Reads and parses the manifest of `dir`.
pub(crate) fn read_manifest(dir: &Path) -> Result<Manifest, RlError> {
    let path = dir.join(MANIFEST);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(RlError::NoCheckpoint(dir.to_path_buf()));
        }
        Err(e) => return Err(io(&path)(e)),
    };
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| RlError::Corrupt {
        path: dir.to_path_buf(),
        reason: format!("{MANIFEST} is not a valid manifest: {e}"),
    })?;
    if manifest.format != FORMAT || manifest.version != VERSION {
        return Err(RlError::Corrupt {
            path: dir.to_path_buf(),
            reason: format!(
                "unsupported format {} v{} (this build reads {FORMAT} v{VERSION})",
                manifest.format, manifest.version
            ),
        });
    }
    Ok(manifest)
}

/// The verified bytes of a checkpoint's state file.
pub(crate) struct StateFile {
    dir: PathBuf,
    bytes: Vec<u8>,
}

impl StateFile {
    /// Reads the state file that `manifest` names and checks its size and checksum.
    pub fn open(dir: &Path, manifest: &Manifest) -> Result<StateFile, RlError> {
        let corrupt = |reason: String| RlError::Corrupt {
            path: dir.to_path_buf(),
            reason,
        };
        if sequence_of(&manifest.state_file).is_none() {
            return Err(corrupt(format!(
                "bad state file name '{}'",
                manifest.state_file
            )));
        }
        let path = dir.join(&manifest.state_file);
        let bytes = fs::read(&path).map_err(|e| {
            corrupt(format!(
                "cannot read state file {}: {e}",
                manifest.state_file
            ))
        })?;
        if bytes.len() as u64 != manifest.state_bytes {
            return Err(corrupt(format!(
                "state file is {} bytes, manifest says {}",
                bytes.len(),
                manifest.state_bytes
            )));
        }
        let sum = format!("{:016x}", fnv1a64(&bytes));
        if sum != manifest.state_fnv1a64 {
            return Err(corrupt(format!(
                "state file checksum {sum} differs from the manifest's {}",
                manifest.state_fnv1a64
            )));
        }
        // Parse once up front so every later lookup can only fail on a missing name.
        SafeTensors::deserialize(&bytes)
            .map_err(|e| corrupt(format!("state file is not safetensors: {e}")))?;
        Ok(StateFile {
            dir: dir.to_path_buf(),
            bytes,
        })
    }

    fn view(&self, name: &str, dtype: Dtype, shape: &[usize]) -> Result<Vec<u8>, RlError> {
        let corrupt = |reason: String| RlError::Corrupt {
            path: self.dir.clone(),
            reason,
        };
        let st = SafeTensors::deserialize(&self.bytes)
            .map_err(|e| corrupt(format!("state file is not safetensors: {e}")))?;
        let view = st
            .tensor(name)
            .map_err(|_| corrupt(format!("array {name} is missing")))?;
        if view.dtype() != dtype || view.shape() != shape {
            return Err(corrupt(format!(
                "array {name} is {:?}{:?}, expected {dtype:?}{shape:?}",
                view.dtype(),
                view.shape()
            )));
        }
        Ok(view.data().to_vec())
    }

    /// An f32 array with exactly this shape.
    pub fn f32(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>, RlError> {
        let bytes = self.view(name, Dtype::F32, shape)?;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// A u32 array with exactly this shape.
    pub fn u32(&self, name: &str, shape: &[usize]) -> Result<Vec<u32>, RlError> {
        let bytes = self.view(name, Dtype::U32, shape)?;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// Whether the file holds an array of this name (arrays added later are optional).
    pub fn has(&self, name: &str) -> bool {
        SafeTensors::deserialize(&self.bytes).is_ok_and(|st| st.tensor(name).is_ok())
    }

    /// A u8 array with exactly this shape.
    pub fn u8(&self, name: &str, shape: &[usize]) -> Result<Vec<u8>, RlError> {
        self.view(name, Dtype::U8, shape)
    }
}

/// Compares the parts of two configs that a checkpoint does not need to agree on, and
/// names the differing keys (for a warning when a run resumes with edited settings).
pub(crate) fn config_differences(a: &serde_json::Value, b: &serde_json::Value) -> Vec<String> {
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
        return vec!["<whole config>".into()];
    };
    let keys: BTreeMap<&String, ()> = a.keys().chain(b.keys()).map(|k| (k, ())).collect();
    keys.into_keys()
        .filter(|k| a.get(*k) != b.get(*k))
        .cloned()
        .collect()
}
