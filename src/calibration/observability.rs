//! Which parameter directions the tests can see: singular values of the sensitivity matrix on
//! the free parameters, the rank, the blind directions named in parameter terms, and the usual
//! observability indices.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::calibration::normal::NormalMatrix;
use crate::model::params::{PARAM_COUNT, ParamSet, ParamVector, dq_index, param_name};
use crate::model::{Machine, STRUTS};

/// A direction in parameter space that the tests cannot see, held at its prior value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlindDirection {
    /// What it is, in parameter terms.
    pub name: String,
    /// Its singular value, mm/mm (zero up to round-off for a true blind direction).
    pub singular_value: f64,
    /// Unit vector over the 24 parameters, `(name, component)` for components above 1e-6.
    pub components: Vec<(String, f64)>,
}

/// Result of the rank analysis at the start of the iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observability {
    /// Free parameters.
    pub free: usize,
    /// Rank of the sensitivity matrix on the free parameters.
    pub rank: usize,
    /// Singular values of the sensitivity matrix, descending.
    pub singular_values: Vec<f64>,
    /// Relative threshold below which a direction counts as blind.
    pub relative_threshold: f64,
    /// The blind directions.
    pub blind_directions: Vec<BlindDirection>,
    /// σ_max / σ_min over the observable directions.
    pub condition_number: f64,
    /// Smallest observable singular value.
    pub min_singular_value: f64,
    /// σ_min² / σ_max (noise amplification index).
    pub noise_amplification: f64,
    /// Orthonormal basis of the observable directions (24 × rank, column-major).
    #[serde(skip)]
    pub basis: Vec<ParamVector>,
}

/// Named candidate directions: rigid motions of the whole base.
fn candidates(machine: &Machine) -> Vec<(String, ParamVector)> {
    let mut out = Vec::new();
    for (axis, label) in ["X", "Y", "Z"].iter().enumerate() {
        let mut v = ParamVector::zeros();
        for i in 0..STRUTS {
            v[dq_index(i, axis)] = 1.0;
        }
        let c = label.to_lowercase();
        out.push((
            format!("common {label} shift of all six base joints (dQ1.{c} = … = dQ6.{c})"),
            v,
        ));
    }
    for (axis, label) in ["X", "Y", "Z"].iter().enumerate() {
        let mut e = nalgebra::Vector3::zeros();
        e[axis] = 1.0;
        let mut v = ParamVector::zeros();
        for i in 0..STRUTS {
            let d = e.cross(&machine.base_joints[i]);
            for k in 0..3 {
                v[dq_index(i, k)] = d[k];
            }
        }
        out.push((
            format!(
                "rigid rotation of the base about {label} (dQi = ω{c} × Qi)",
                c = label.to_lowercase()
            ),
            v,
        ));
    }
    out
}

/// Analyses the normal matrix `AᵀA` on the free parameters.
pub fn analyse(
    normal: &NormalMatrix,
    free: &ParamSet,
    machine: &Machine,
    relative_threshold: f64,
) -> Observability {
    let idx = free.indices();
    let m = idx.len();
    let sub = DMatrix::from_fn(m, m, |i, j| normal[(idx[i], idx[j])]);
    let eig = SymmetricEigen::new(sub);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let sigma: Vec<f64> = order
        .iter()
        .map(|&k| eig.eigenvalues[k].max(0.0).sqrt())
        .collect();
    let smax = sigma.first().copied().unwrap_or(0.0);
    let embed = |col: usize| -> ParamVector {
        let mut v = ParamVector::zeros();
        for (r, &p) in idx.iter().enumerate() {
            v[p] = eig.eigenvectors[(r, col)];
        }
        v
    };
    let mut basis = Vec::new();
    let mut null = Vec::new();
    for (rank_pos, &k) in order.iter().enumerate() {
        if smax > 0.0 && sigma[rank_pos] >= relative_threshold * smax {
            basis.push(embed(k));
        } else {
            null.push(embed(k));
        }
    }
    let rank = basis.len();
    let smin = if rank > 0 { sigma[rank - 1] } else { 0.0 };
    let blind_directions = name_blind(&null, normal, free, machine);
    Observability {
        free: m,
        rank,
        singular_values: sigma,
        relative_threshold,
        blind_directions,
        condition_number: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
        min_singular_value: smin,
        noise_amplification: if smax > 0.0 { smin * smin / smax } else { 0.0 },
        basis,
    }
}

/// Expresses the null space through named rigid-base motions where they lie in it, and through
/// their largest components otherwise.
fn name_blind(
    null: &[ParamVector],
    normal: &NormalMatrix,
    free: &ParamSet,
    machine: &Machine,
) -> Vec<BlindDirection> {
    let project = |v: &ParamVector| -> ParamVector {
        let mut p = ParamVector::zeros();
        for z in null {
            p += z * z.dot(v);
        }
        p
    };
    let mut chosen: Vec<(String, ParamVector)> = Vec::new();
    for (name, mut c) in candidates(machine) {
        for i in 0..PARAM_COUNT {
            if !free.free[i] {
                c[i] = 0.0;
            }
        }
        let Some(c) = c.try_normalize(1e-12) else {
            continue;
        };
        if (project(&c) - c).norm() > 1e-6 {
            continue;
        }
        // Orthogonalise against the directions already named.
        let mut v = c;
        for (_, u) in &chosen {
            v -= u * u.dot(&v);
        }
        if let Some(v) = v.try_normalize(1e-6) {
            chosen.push((name, v));
        }
    }
    // Whatever the names do not cover.
    let mut rest: Vec<ParamVector> = Vec::new();
    for z in null {
        let mut v = *z;
        for (_, u) in &chosen {
            v -= u * u.dot(&v);
        }
        for u in &rest {
            v -= u * u.dot(&v);
        }
        if let Some(v) = v.try_normalize(1e-6) {
            rest.push(v);
        }
    }
    let mut out: Vec<BlindDirection> = chosen
        .into_iter()
        .map(|(name, v)| blind(name, &v, normal))
        .collect();
    for v in rest.into_iter().take(null.len().saturating_sub(out.len())) {
        let mut comps: Vec<(usize, f64)> = (0..PARAM_COUNT).map(|i| (i, v[i])).collect();
        comps.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let name = comps
            .iter()
            .take(4)
            .filter(|c| c.1.abs() > 1e-3)
            .map(|(i, c)| format!("{c:+.2}·{}", param_name(*i)))
            .collect::<Vec<_>>()
            .join(" ");
        out.push(blind(format!("combination {name} …"), &v, normal));
    }
    out
}

fn blind(name: String, v: &ParamVector, normal: &NormalMatrix) -> BlindDirection {
    let sv = (v.transpose() * normal * v)[(0, 0)].max(0.0).sqrt();
    BlindDirection {
        name,
        singular_value: sv,
        components: (0..PARAM_COUNT)
            .filter(|&i| v[i].abs() > 1e-6)
            .map(|i| (param_name(i), v[i]))
            .collect(),
    }
}

/// Solves `(Vᵀ N V + λ·diag) δ = Vᵀ g` on the observable basis `V` and returns `V δ`.
pub fn reduced_step(
    basis: &[ParamVector],
    normal: &NormalMatrix,
    gradient: &ParamVector,
    damping: f64,
) -> Option<ParamVector> {
    let r = basis.len();
    if r == 0 {
        return Some(ParamVector::zeros());
    }
    let v = DMatrix::from_fn(PARAM_COUNT, r, |i, j| basis[j][i]);
    let nd = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| normal[(i, j)]);
    let mut reduced = v.transpose() * &nd * &v;
    for k in 0..r {
        let d = reduced[(k, k)];
        reduced[(k, k)] = d + damping * d;
    }
    let g = v.transpose() * DVector::from_column_slice(gradient.as_slice());
    let delta = reduced.cholesky()?.solve(&g);
    let step = &v * delta;
    Some(ParamVector::from_column_slice(step.as_slice()))
}

/// `V (VᵀNV)⁻¹ Vᵀ`: the covariance shape on the observable subspace.
pub fn reduced_inverse(basis: &[ParamVector], normal: &NormalMatrix) -> Option<NormalMatrix> {
    let r = basis.len();
    if r == 0 {
        return Some(NormalMatrix::zeros());
    }
    let v = DMatrix::from_fn(PARAM_COUNT, r, |i, j| basis[j][i]);
    let nd = DMatrix::from_fn(PARAM_COUNT, PARAM_COUNT, |i, j| normal[(i, j)]);
    let inv = (v.transpose() * &nd * &v).cholesky()?.inverse();
    let full = &v * inv * v.transpose();
    Some(NormalMatrix::from_fn(|i, j| full[(i, j)]))
}
