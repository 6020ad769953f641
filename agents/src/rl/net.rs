//! The Q-network (a ReLU MLP of candle-nn `Linear` layers) and its Adam optimiser.
//!
//! Adam is written here rather than taken from candle-nn because candle-nn's `AdamW`
//! keeps its moments private, and a resumed run must continue with the same moments
//! and step count to follow the same learning curve.

use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor, Var};
use candle_nn::{Linear, Module};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::RlError;
use super::config::AdamParams;

/// Where every tensor lives: one place to change for a GPU build.
pub(crate) const DEVICE: Device = Device::Cpu;

/// A multilayer perceptron with ReLU between layers and a linear output.
pub(crate) struct Mlp {
    sizes: Vec<usize>,
    /// Weight and bias of each layer in order: the checkpoint layout.
    params: Vec<Var>,
    layers: Vec<Linear>,
}

impl Mlp {
    /// A network `input -> hidden... -> output` with PyTorch's default uniform init
    /// (±1/√fan_in for weights and biases), drawn from `rng` so a seed fixes it.
    pub fn new(
        input: usize,
        hidden: &[usize],
        output: usize,
        rng: &mut ChaCha8Rng,
    ) -> Result<Mlp, RlError> {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        let mut params = Vec::new();
        for pair in sizes.windows(2) {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let bound = 1.0 / (fan_in as f32).sqrt();
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n).map(|_| rng.random_range(-bound..bound)).collect()
            };
            let w = draw(fan_in * fan_out);
            let b = draw(fan_out);
            params.push(Var::from_vec(w, (fan_out, fan_in), &DEVICE)?);
            params.push(Var::from_vec(b, fan_out, &DEVICE)?);
        }
        // Linear holds clones of the Vars' tensors, which share storage, so in-place
        // updates through `Var::set` are seen by the layers.
        let layers = params
            .chunks(2)
            .map(|wb| Linear::new(wb[0].as_tensor().clone(), Some(wb[1].as_tensor().clone())))
            .collect();
        Ok(Mlp {
            sizes,
            params,
            layers,
        })
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Q-values for a `(rows, input)` batch.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor, RlError> {
        let mut h = x.clone();
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(&h)?;
            if i < last {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    /// Checkpoint names of the parameters, in `params` order.
    pub fn param_names(&self) -> Vec<String> {
        (0..self.layers.len())
            .flat_map(|i| [format!("l{i}.weight"), format!("l{i}.bias")])
            .collect()
    }

    /// Shapes of the parameters, in `params` order.
    pub fn param_shapes(&self) -> Vec<Vec<usize>> {
        self.params.iter().map(|p| p.dims().to_vec()).collect()
    }

    /// The parameters' values, flattened, in `params` order.
    pub fn export(&self) -> Result<Vec<Vec<f32>>, RlError> {
        self.params
            .iter()
            .map(|p| Ok(p.as_tensor().flatten_all()?.to_vec1::<f32>()?))
            .collect()
    }

    /// Overwrites the parameters; `values` must match [`Mlp::param_shapes`].
    pub fn import(&self, values: &[Vec<f32>]) -> Result<(), RlError> {
        for (p, v) in self.params.iter().zip(values) {
            p.set(&Tensor::from_slice(v, p.dims(), &DEVICE)?)?;
        }
        Ok(())
    }

    /// Makes this network an exact copy of `other` (target-network sync).
    pub fn copy_from(&self, other: &Mlp) -> Result<(), RlError> {
        for (dst, src) in self.params.iter().zip(&other.params) {
            dst.set(src.as_tensor())?;
        }
        Ok(())
    }
}

/// Adam (Kingma & Ba) with global gradient-norm clipping, state kept in plain vectors.
pub(crate) struct Adam {
    hp: AdamParams,
    /// First moments, one flattened vector per parameter.
    pub m: Vec<Vec<f32>>,
    /// Second moments.
    pub v: Vec<Vec<f32>>,
    /// Updates taken; drives the bias correction.
    pub step: u64,
}

impl Adam {
    /// Zero moments for the parameters of `net`.
    pub fn new(hp: AdamParams, net: &Mlp) -> Adam {
        let zeros: Vec<Vec<f32>> = net
            .param_shapes()
            .iter()
            .map(|s| vec![0.0; s.iter().product()])
            .collect();
        Adam {
            hp,
            m: zeros.clone(),
            v: zeros,
            step: 0,
        }
    }

    /// One Adam step on `net` from `grads`, after scaling the gradients so their global L2
    /// norm is at most `max_norm` (0 = no clipping). Returns the norm before clipping.
    pub fn step(&mut self, net: &Mlp, grads: &GradStore, max_norm: f64) -> Result<f64, RlError> {
        let mut flat = Vec::with_capacity(net.params.len());
        for p in &net.params {
            let g = match grads.get(p.as_tensor()) {
                Some(g) => g.flatten_all()?.to_vec1::<f32>()?,
                None => vec![0.0; p.elem_count()],
            };
            flat.push(g);
        }
        let norm = flat
            .iter()
            .flatten()
            .map(|&g| f64::from(g) * f64::from(g))
            .sum::<f64>()
            .sqrt();
        let scale = if max_norm > 0.0 && norm > max_norm {
            (max_norm / norm) as f32
        } else {
            1.0
        };
        self.step += 1;
        let AdamParams {
            lr,
            beta1,
            beta2,
            eps,
        } = self.hp;
        let t = self.step as f64;
        let bc1 = (1.0 - beta1.powf(t)) as f32;
        let bc2 = (1.0 - beta2.powf(t)) as f32;
        let (b1, b2, lr, eps) = (beta1 as f32, beta2 as f32, lr as f32, eps as f32);
        for (i, p) in net.params.iter().enumerate() {
            let mut value = p.as_tensor().flatten_all()?.to_vec1::<f32>()?;
            let (m, v) = (&mut self.m[i], &mut self.v[i]);
            for (k, x) in value.iter_mut().enumerate() {
                let g = flat[i][k] * scale;
                m[k] = b1 * m[k] + (1.0 - b1) * g;
                v[k] = b2 * v[k] + (1.0 - b2) * g * g;
                *x -= lr * (m[k] / bc1) / ((v[k] / bc2).sqrt() + eps);
            }
            p.set(&Tensor::from_vec(value, p.dims(), &DEVICE)?)?;
        }
        Ok(norm)
    }
}
