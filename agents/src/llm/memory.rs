//! Experience memory: (state, action, reward, outcome) tuples, split into good and bad, with
//! k-nearest retrieval by Euclidean distance and JSON Lines persistence.
//!
//! Retrieval is an exact flat scan per class with a k-sized sorted buffer, over a compact
//! copy of the states that halves the bytes read (see `Pool`). On 16- to 38-dimensional
//! states a KD-tree is no faster (measured); `examples/llm_bench.rs memory` compares layouts.

use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::ActionMask;

/// How experiences are classified and recalled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MemoryConfig {
    /// Neighbours recalled per class (the paper uses 5 good and 5 bad).
    pub k: usize,
    /// An experience is good when it did not collide and its reward is at least this.
    pub good_min_reward: f64,
    /// Lines longer than this are rejected on load without being parsed.
    pub max_line_bytes: usize,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        Self {
            k: 5,
            good_min_reward: 0.0,
            max_line_bytes: 64 * 1024,
        }
    }
}

impl MemoryConfig {
    /// Classifies an outcome: a collision is always bad, whatever the reward.
    pub fn verdict(&self, reward: f64, collided: bool) -> Verdict {
        if !collided && reward >= self.good_min_reward {
            Verdict::Good
        } else {
            Verdict::Bad
        }
    }
}

/// Whether an experience is a precedent to follow or to avoid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// High reward and no collision.
    Good,
    /// Low reward or a collision.
    Bad,
}

/// One stored step: the line format of the JSON Lines file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experience<A> {
    /// State vector the decision was taken in.
    pub state: Vec<f32>,
    /// The action taken.
    pub action: A,
    /// Reward received for it.
    pub reward: f64,
    /// Whether the step ended in a collision.
    #[serde(default)]
    pub collided: bool,
    /// The transport actions a safety shield allowed at that step; absent without one,
    /// so memories written without a shield read and write exactly as before.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allowed: Option<ActionMask>,
}

/// A recalled experience and its distance to the query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour<'a, A> {
    /// The stored state.
    pub state: &'a [f32],
    /// The action taken in it.
    pub action: &'a A,
    /// Its reward.
    pub reward: f64,
    /// Whether it collided.
    pub collided: bool,
    /// Euclidean distance to the query state.
    pub distance: f32,
}

/// The nearest good and bad experiences, nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Recalled<'a, A> {
    /// Nearest good experiences.
    pub good: Vec<Neighbour<'a, A>>,
    /// Nearest bad experiences.
    pub bad: Vec<Neighbour<'a, A>>,
}

/// Failure to store or persist an experience.
#[derive(Debug, thiserror::Error)]
pub enum MemoryError {
    /// The state's dimension differs from the memory's.
    #[error("state has {got} dimensions, the memory holds {want}")]
    Dimension {
        /// Dimension of the rejected state.
        got: usize,
        /// Dimension of the stored states.
        want: usize,
    },
    /// The state or reward is NaN or infinite, which distances cannot rank.
    #[error("state or reward is not finite")]
    NotFinite,
    /// The state is empty.
    #[error("state is empty")]
    Empty,
    /// Reading or appending the memory file failed.
    #[error("memory file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
}

/// A line of the memory file that was skipped on load.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RejectedLine {
    /// 1-based line number.
    pub line: usize,
    /// Why it was skipped.
    pub reason: String,
}

/// What loading a memory file found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// The file read.
    pub path: PathBuf,
    /// Experiences loaded.
    pub loaded: usize,
    /// Lines skipped, each with a reason.
    pub rejected: Vec<RejectedLine>,
}

/// Rows per coarse block. Eight f32 lanes fill two SSE2 (or one AVX) registers, so the
/// distance loop over a block vectorises without horizontal sums or scalar tails.
const BLOCK: usize = 8;

/// Relative margin on the coarse test, far above the f32 rounding of a 100-term sum, so
/// rounding can never make the filter drop a true neighbour.
const FILTER_MARGIN: f32 = 1e-4;

/// The experiences of one class.
///
/// At 100k states of 22-38 floats (9-15 MB) a flat scan is bound by memory bandwidth, so the
/// scan reads a bfloat16 copy (half the bytes), laid out in dimension-major blocks of
/// [`BLOCK`] rows so eight distances are computed at once. bfloat16 only filters: each row
/// keeps `slack = |x - bf16(x)|`, and by the triangle inequality a row whose coarse distance
/// exceeds `best + slack` cannot be among the nearest; the survivors (a few dozen per query)
/// are ranked on the exact f32 rows. The result is exactly a brute-force scan's.
#[derive(Debug, Clone)]
struct Pool<A> {
    dim: usize,
    /// Row-major f32 states: exact ranking and the rows handed out.
    exact: Vec<f32>,
    /// bfloat16 states, blocks of `BLOCK` rows, each block `[dim][BLOCK]`.
    coarse: Vec<u16>,
    /// Per row (padded to whole blocks): distance between the state and its bfloat16 copy.
    slack: Vec<f32>,
    meta: Vec<(A, f64, bool)>,
}

/// bfloat16 by truncation: the top half of the f32 bits, exact for small integers.
fn to_bf16(x: f32) -> u16 {
    (x.to_bits() >> 16) as u16
}

fn from_bf16(h: u16) -> f32 {
    f32::from_bits(u32::from(h) << 16)
}

/// Squared Euclidean distance with 8 independent accumulators; a plain iterator sum is
/// sequential in floating point and does not vectorise.
fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    const LANES: usize = 8;
    let mut acc = [0.0f32; LANES];
    let split = a.len() - a.len() % LANES;
    for (x, y) in a[..split]
        .chunks_exact(LANES)
        .zip(b[..split].chunks_exact(LANES))
    {
        for l in 0..LANES {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let mut tail = 0.0;
    for (x, y) in a[split..].iter().zip(&b[split..]) {
        let d = x - y;
        tail += d * d;
    }
    acc.iter().sum::<f32>() + tail
}

impl<A> Pool<A> {
    fn new(dim: usize) -> Self {
        Self {
            dim,
            exact: Vec::new(),
            coarse: Vec::new(),
            slack: Vec::new(),
            meta: Vec::new(),
        }
    }

    fn push(&mut self, state: &[f32], meta: (A, f64, bool)) {
        let i = self.meta.len();
        if i.is_multiple_of(BLOCK) {
            self.coarse.resize(self.coarse.len() + self.dim * BLOCK, 0);
            self.slack.resize(self.slack.len() + BLOCK, 0.0);
        }
        let block = (i / BLOCK) * self.dim * BLOCK;
        let mut err2 = 0.0f64;
        for (d, &v) in state.iter().enumerate() {
            let h = to_bf16(v);
            self.coarse[block + d * BLOCK + i % BLOCK] = h;
            err2 += (f64::from(v) - f64::from(from_bf16(h))).powi(2);
        }
        // Rounded up so the bound stays a bound after conversion to f32.
        self.slack[i] = (err2.sqrt() * (1.0 + 1e-6)) as f32;
        self.exact.extend_from_slice(state);
        self.meta.push(meta);
    }

    fn row(&self, i: usize) -> &[f32] {
        &self.exact[i * self.dim..(i + 1) * self.dim]
    }

    /// The `k` rows nearest to `query` as (squared distance, row), nearest first. Equal
    /// distances rank the newer (higher) row first, so fresh experience is not shadowed
    /// forever by identical old states.
    fn nearest_rows(&self, query: &[f32], k: usize) -> Vec<(f32, usize)> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the running CPU has AVX2, the only feature the function enables.
            return unsafe { self.nearest_rows_avx2(query, k) };
        }
        self.scan(query, k)
    }

    /// The scan compiled for AVX2, which halves the instructions of the coarse pass; the
    /// portable build targets SSE2 only. Exact ranking is the same code, so results match.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn nearest_rows_avx2(&self, query: &[f32], k: usize) -> Vec<(f32, usize)> {
        self.scan(query, k)
    }

    #[inline(always)]
    fn scan(&self, query: &[f32], k: usize) -> Vec<(f32, usize)> {
        let mut best: Vec<(f32, usize)> = Vec::with_capacity(k + 1);
        if k == 0 || self.dim == 0 {
            return best;
        }
        let n = self.meta.len();
        // Distance of the current k-th best; infinite until k rows are ranked.
        let mut worst = f32::INFINITY;
        let blocks = self.coarse.chunks_exact(self.dim * BLOCK);
        for (b, (block, slack)) in blocks.zip(self.slack.chunks_exact(BLOCK)).enumerate() {
            let mut acc = [0.0f32; BLOCK];
            for (column, &q) in block.chunks_exact(BLOCK).zip(query) {
                for l in 0..BLOCK {
                    let d = from_bf16(column[l]) - q;
                    acc[l] += d * d;
                }
            }
            let mut keep = [false; BLOCK];
            for l in 0..BLOCK {
                let bound = worst + slack[l];
                keep[l] = acc[l] <= bound * bound * (1.0 + FILTER_MARGIN);
            }
            if !keep.contains(&true) {
                continue;
            }
            // The last block may be padding beyond `n`.
            for l in (0..BLOCK.min(n - b * BLOCK)).filter(|&l| keep[l]) {
                let i = b * BLOCK + l;
                let d2 = squared_distance(self.row(i), query);
                if best.len() == k {
                    // `<=`: a later row wins ties against the current worst.
                    if d2 > best[k - 1].0 {
                        continue;
                    }
                    best.pop();
                }
                let at = best.partition_point(|&(d, _)| d < d2);
                best.insert(at, (d2, i));
                if best.len() == k {
                    worst = best[k - 1].0.sqrt();
                }
            }
        }
        best
    }

    fn nearest(&self, query: &[f32], k: usize) -> Vec<Neighbour<'_, A>> {
        self.nearest_rows(query, k)
            .into_iter()
            .map(|(d2, i)| {
                let (action, reward, collided) = &self.meta[i];
                Neighbour {
                    state: self.row(i),
                    action,
                    reward: *reward,
                    collided: *collided,
                    distance: d2.sqrt(),
                }
            })
            .collect()
    }
}

/// Good and bad experiences with nearest-neighbour recall, optionally backed by a file.
#[derive(Debug)]
pub struct ExperienceMemory<A> {
    cfg: MemoryConfig,
    dim: Option<usize>,
    good: Pool<A>,
    bad: Pool<A>,
    file: Option<(PathBuf, BufWriter<File>)>,
}

impl<A> ExperienceMemory<A>
where
    A: Serialize + DeserializeOwned,
{
    /// An empty memory that lives only in RAM.
    pub fn in_memory(cfg: MemoryConfig) -> Self {
        Self {
            cfg,
            dim: None,
            good: Pool::new(0),
            bad: Pool::new(0),
            file: None,
        }
    }

    /// Loads `path` (creating it if absent) and appends every later experience to it.
    /// Corrupt lines are skipped with a warning naming the file and line; the rest is kept.
    pub fn open(
        path: impl AsRef<Path>,
        cfg: MemoryConfig,
    ) -> Result<(Self, LoadReport), MemoryError> {
        let path = path.as_ref().to_path_buf();
        let io_err = |source| MemoryError::Io {
            path: path.clone(),
            source,
        };
        let mut mem = Self::in_memory(cfg);
        let mut report = LoadReport {
            path: path.clone(),
            ..LoadReport::default()
        };
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(&path)
            .map_err(io_err)?;
        mem.load_lines(&mut BufReader::new(&file), &mut report)
            .map_err(io_err)?;
        for r in &report.rejected {
            tracing::warn!(
                "{}:{}: skipped corrupt experience: {}",
                path.display(),
                r.line,
                r.reason
            );
        }
        // A crash mid-write leaves a partial last line; without a newline the next record
        // would be glued to it and lost too.
        let len = file.metadata().map_err(io_err)?.len();
        if len > 0 {
            let mut last = [0u8; 1];
            file.seek(SeekFrom::Start(len - 1)).map_err(io_err)?;
            file.read_exact(&mut last).map_err(io_err)?;
            if last[0] != b'\n' {
                file.write_all(b"\n").map_err(io_err)?;
            }
        }
        mem.file = Some((path, BufWriter::new(file)));
        Ok((mem, report))
    }

    fn load_lines(&mut self, reader: &mut impl BufRead, report: &mut LoadReport) -> io::Result<()> {
        let mut buf = Vec::new();
        let mut line_no = 0;
        loop {
            buf.clear();
            // Bounded read: a corrupt file with no newlines must not be slurped whole.
            let limit = self.cfg.max_line_bytes as u64 + 1;
            let n = reader.by_ref().take(limit).read_until(b'\n', &mut buf)?;
            if n == 0 {
                break;
            }
            line_no += 1;
            let ended = buf.last() == Some(&b'\n');
            if !ended && n as u64 == limit {
                // Skip the rest of the overlong line.
                let mut sink = Vec::new();
                reader.read_until(b'\n', &mut sink)?;
                report.rejected.push(RejectedLine {
                    line: line_no,
                    reason: format!("longer than {} bytes", self.cfg.max_line_bytes),
                });
                continue;
            }
            let text = match std::str::from_utf8(&buf) {
                Ok(t) => t.trim(),
                Err(_) => {
                    report.rejected.push(RejectedLine {
                        line: line_no,
                        reason: "not UTF-8".into(),
                    });
                    continue;
                }
            };
            if text.is_empty() {
                continue;
            }
            let result = serde_json::from_str::<Experience<A>>(text)
                .map_err(|e| e.to_string())
                .and_then(|exp| self.insert(exp).map_err(|e| e.to_string()));
            match result {
                Ok(_) => report.loaded += 1,
                Err(reason) => report.rejected.push(RejectedLine {
                    line: line_no,
                    reason,
                }),
            }
        }
        Ok(())
    }

    /// Stores an experience (and appends it to the file, if any); returns its class.
    pub fn push(&mut self, exp: Experience<A>) -> Result<Verdict, MemoryError> {
        self.validate(&exp)?;
        if let Some((path, w)) = &mut self.file {
            let io_err = |source| MemoryError::Io {
                path: path.clone(),
                source,
            };
            let mut line = serde_json::to_vec(&exp).map_err(|e| io_err(e.into()))?;
            line.push(b'\n');
            // One write per line and a flush: a crash loses at most the line in progress.
            w.write_all(&line).map_err(io_err)?;
            w.flush().map_err(io_err)?;
        }
        self.insert(exp)
    }

    fn validate(&self, exp: &Experience<A>) -> Result<(), MemoryError> {
        if exp.state.is_empty() {
            return Err(MemoryError::Empty);
        }
        if let Some(want) = self.dim
            && want != exp.state.len()
        {
            return Err(MemoryError::Dimension {
                got: exp.state.len(),
                want,
            });
        }
        if !exp.reward.is_finite() || exp.state.iter().any(|v| !v.is_finite()) {
            return Err(MemoryError::NotFinite);
        }
        Ok(())
    }

    fn insert(&mut self, exp: Experience<A>) -> Result<Verdict, MemoryError> {
        self.validate(&exp)?;
        if self.dim.is_none() {
            self.dim = Some(exp.state.len());
            self.good = Pool::new(exp.state.len());
            self.bad = Pool::new(exp.state.len());
        }
        let verdict = self.cfg.verdict(exp.reward, exp.collided);
        let pool = match verdict {
            Verdict::Good => &mut self.good,
            Verdict::Bad => &mut self.bad,
        };
        pool.push(&exp.state, (exp.action, exp.reward, exp.collided));
        Ok(verdict)
    }
}

impl<A> ExperienceMemory<A> {
    /// The `k` nearest good and the `k` nearest bad experiences to `state` (k from the
    /// configuration). A state of the wrong dimension recalls nothing.
    pub fn recall(&self, state: &[f32]) -> Recalled<'_, A> {
        self.recall_k(state, self.cfg.k)
    }

    /// As [`Self::recall`] with an explicit `k`.
    pub fn recall_k(&self, state: &[f32], k: usize) -> Recalled<'_, A> {
        if self.dim != Some(state.len()) {
            return Recalled {
                good: Vec::new(),
                bad: Vec::new(),
            };
        }
        Recalled {
            good: self.good.nearest(state, k),
            bad: self.bad.nearest(state, k),
        }
    }

    /// Number of stored experiences.
    pub fn len(&self) -> usize {
        self.good.meta.len() + self.bad.meta.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of good experiences.
    pub fn good_len(&self) -> usize {
        self.good.meta.len()
    }

    /// Number of bad experiences.
    pub fn bad_len(&self) -> usize {
        self.bad.meta.len()
    }

    /// Dimension of the stored states, once the first is stored.
    pub fn dim(&self) -> Option<usize> {
        self.dim
    }

    /// The configuration.
    pub fn config(&self) -> &MemoryConfig {
        &self.cfg
    }

    /// The backing file, if any.
    pub fn path(&self) -> Option<&Path> {
        self.file.as_ref().map(|(p, _)| p.as_path())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_filter_keeps_exact_neighbours_of_non_integer_states() {
        // Values bfloat16 cannot hold exactly, packed closely: the filter must not drop any.
        let mut pool = Pool::new(4);
        let rows: Vec<[f32; 4]> = (0..200)
            .map(|i| {
                let x = 1.0 + i as f32 * 1e-3;
                [x, x * 1.001, -x, 0.3333 + x * 1e-4]
            })
            .collect();
        for r in &rows {
            pool.push(r, ((), 0.0, false));
        }
        let q = [1.1004f32, 1.1015, -1.1004, 0.3334];
        let mut brute: Vec<(f32, usize)> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| (squared_distance(r, &q), i))
            .collect();
        brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
        brute.truncate(5);
        assert_eq!(pool.nearest_rows(&q, 5), brute);
        // The portable path too, whichever one this CPU dispatches to.
        assert_eq!(pool.scan(&q, 5), brute);
    }

    #[test]
    fn block_storage_round_trips_and_never_yields_padding() {
        let mut pool = Pool::new(3);
        for i in 0..11 {
            pool.push(&[i as f32, -(i as f32), 0.5], ((), 0.0, false));
        }
        assert_eq!(pool.row(9), &[9.0, -9.0, 0.5]);
        // More neighbours asked for than stored: exactly the 11 real rows, nearest first.
        let got = pool.nearest_rows(&[0.0, 0.0, 0.0], 20);
        assert_eq!(got.len(), 11);
        assert_eq!(got[0].1, 0);
        assert!(got.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn collisions_are_bad_whatever_the_reward() {
        let cfg = MemoryConfig::default();
        assert_eq!(cfg.verdict(5.0, true), Verdict::Bad);
        assert_eq!(cfg.verdict(0.0, false), Verdict::Good);
        assert_eq!(cfg.verdict(-0.1, false), Verdict::Bad);
    }
}
