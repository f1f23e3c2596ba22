//! Inverse kinematics (closed form) and forward kinematics (Newton–Raphson on the analytic
//! twist Jacobian with a multiplicative rotation update).

use nalgebra::{Matrix6, Vector3, Vector6};

use crate::model::lu6::{Factorisation, Inverse6, Lu6};
use crate::model::machine::{Geometry, STRUTS};
use crate::model::pose::Pose;

/// Why forward kinematics (or a reachability check) failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// Newton–Raphson ran out of iterations.
    #[error(
        "forward kinematics did not converge in {iterations} iterations (largest strut residual {residual_mm:.3e} mm)"
    )]
    NotConverged {
        /// Iterations spent.
        iterations: usize,
        /// Largest strut-length residual at the end, mm.
        residual_mm: f64,
    },
    /// The Jacobian is singular at the current estimate.
    #[error("the strut Jacobian is singular (the platform is at or near a singular pose)")]
    Singular,
    /// A strut is shorter or longer than its stroke allows.
    #[error(
        "strut {strut} would be {length_mm:.3} mm long, outside its stroke {min_mm}–{max_mm} mm"
    )]
    OutOfStroke {
        /// 1-based strut number.
        strut: usize,
        /// Required length, mm.
        length_mm: f64,
        /// Stroke minimum, mm.
        min_mm: f64,
        /// Stroke maximum, mm.
        max_mm: f64,
    },
    /// A joint would tilt past its limit.
    #[error("{joint} joint {strut} would tilt {angle_deg:.1}°, past its {limit_deg}° limit")]
    JointLimit {
        /// "base" or "platform".
        joint: &'static str,
        /// 1-based strut number.
        strut: usize,
        /// Tilt from the joint axis, degrees.
        angle_deg: f64,
        /// The limit, degrees.
        limit_deg: f64,
    },
    /// A pose outside the commandable workspace.
    #[error("pose outside the workspace: {0}")]
    OutsideWorkspace(String),
    /// A non-finite number in a pose or strut length.
    #[error("non-finite value in {0}")]
    NotFinite(&'static str),
}

/// Strut vectors `d_i = p + R·P_i − Q_i`.
#[inline]
pub fn strut_vectors(g: &Geometry, pose: &Pose) -> [Vector3<f64>; STRUTS] {
    let mut d = [Vector3::zeros(); STRUTS];
    for i in 0..STRUTS {
        d[i] = pose.position + pose.rotation * g.platform[i] - g.base[i];
    }
    d
}

/// Inverse kinematics `L = F(T)`: the six strut lengths, mm.
#[inline]
pub fn inverse(g: &Geometry, pose: &Pose) -> [f64; STRUTS] {
    strut_vectors(g, pose).map(|d| d.norm())
}

/// The strut Jacobian: row i is `[u_i, (R·P_i) × u_i]`, mapping a world-frame twist `(v, ω)`
/// at the tool tip to strut-length rates. Also returns the unit strut directions.
#[inline]
pub fn jacobian(
    g: &Geometry,
    pose: &Pose,
) -> (Matrix6<f64>, [Vector3<f64>; STRUTS], [f64; STRUTS]) {
    let mut j = Matrix6::zeros();
    let mut units = [Vector3::zeros(); STRUTS];
    let mut lengths = [0.0; STRUTS];
    for i in 0..STRUTS {
        let rp = pose.rotation * g.platform[i];
        let d = pose.position + rp - g.base[i];
        let l = d.norm();
        let u = d / l;
        let m = rp.cross(&u);
        j[(i, 0)] = u.x;
        j[(i, 1)] = u.y;
        j[(i, 2)] = u.z;
        j[(i, 3)] = m.x;
        j[(i, 4)] = m.y;
        j[(i, 5)] = m.z;
        units[i] = u;
        lengths[i] = l;
    }
    (j, units, lengths)
}

/// Largest strut residual (mm) above which a step is corrected for its curvature: below it
/// the second-order part (the residual squared over a strut length) is already at the
/// rounding level.
const CURVATURE_FROM_MM: f64 = 1e-6;

/// Largest strut residual (mm) up to which the correction is tried: beyond, far from the
/// solution, the expansion does not hold and backtracking takes over.
const CURVATURE_UP_TO_MM: f64 = 10.0;

/// Settings of the Newton–Raphson forward solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardOptions {
    /// Converged when every strut residual is at most this, mm.
    pub tolerance_mm: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl Default for ForwardOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-12,
            max_iterations: 60,
        }
    }
}

/// A converged forward solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardSolution {
    /// The pose that realises the strut lengths.
    pub pose: Pose,
    /// Newton iterations used (0 when the start already fitted).
    pub iterations: usize,
    /// Largest strut-length residual, mm.
    pub residual_mm: f64,
}

/// What [`forward_with_state`] leaves for a caller that differentiates the solution.
#[derive(Clone, Copy, Debug)]
pub struct SolvedState {
    /// Unit strut directions at the solution.
    pub units: [Vector3<f64>; STRUTS],
    /// Platform joints rotated into the world frame at the solution.
    pub rotated: [Vector3<f64>; STRUTS],
    /// Whether the factorisation the solve left in its slot was made at the solution itself
    /// (otherwise it comes from a nearby pose).
    pub exact: bool,
}

impl SolvedState {
    /// A place for [`forward_with_state`] to write a state into.
    pub const ZERO: Self = Self {
        units: [Vector3::new(0.0, 0.0, 0.0); STRUTS],
        rotated: [Vector3::new(0.0, 0.0, 0.0); STRUTS],
        exact: false,
    };

    /// The Jacobian at the solution.
    #[inline]
    pub fn jacobian(&self) -> Matrix6<f64> {
        jacobian_of(&self.units, &self.rotated)
    }

    /// Solves `Jᵀ·x = b` with the Jacobian at the solution, given the factorisation `lu` the
    /// solve left. One from a nearby pose is corrected by iterative refinement against the
    /// exact Jacobian (each round multiplies the error by the relative difference of the two)
    /// until a round changes it by at most 1e-13 relative, or replaced when too far off; `None` only
    /// when the Jacobian is singular. A replacement is left in `lu`: it belongs to the
    /// solution, which is where the next pass over the same sample starts from.
    #[inline]
    pub fn solve_transpose(&self, lu: &mut Inverse6, b: &Vector6<f64>) -> Option<Vector6<f64>> {
        let mut x = lu.solve_transpose(b);
        if self.exact {
            return Some(x);
        }
        let j = self.jacobian();
        for round in 0..3 {
            let dx = lu.solve_transpose(&(b - j.tr_mul(&x)));
            x += dx;
            let ratio = max_abs(&dx) / max_abs(&x);
            if ratio <= 1e-13 {
                return Some(x);
            }
            // A first correction this large means several more rounds: factorise instead.
            if round == 0 && ratio > 1e-5 {
                break;
            }
        }
        // In place, from the Jacobian made again (cheaper than copying it in).
        if !lu.invert_in_place(|a| jacobian_into(&self.units, &self.rotated, a)) {
            return None;
        }
        Some(lu.solve_transpose(b))
    }
}

/// Largest |v_i|, NaN when any is NaN (a plain compare chain: the NaN-aware `max` the library
/// uses costs more than the rest of a chord step).
#[inline]
fn max_abs(v: &Vector6<f64>) -> f64 {
    let mut m = 0.0f64;
    for x in v.iter() {
        let a = x.abs();
        if a > m || a.is_nan() {
            m = a;
        }
    }
    m
}

/// The Jacobian from unit strut directions and rotated platform joints.
#[inline]
fn jacobian_of(units: &[Vector3<f64>; STRUTS], rotated: &[Vector3<f64>; STRUTS]) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    jacobian_into(units, rotated, &mut j.data.0);
    j
}

/// [`jacobian_of`] written by column into `a` (`a[c][r]`, nalgebra's layout), where a
/// factorisation is made in place.
#[inline(always)]
fn jacobian_into(
    units: &[Vector3<f64>; STRUTS],
    rotated: &[Vector3<f64>; STRUTS],
    a: &mut [[f64; 6]; 6],
) {
    for i in 0..STRUTS {
        let u = units[i];
        let m = rotated[i].cross(&u);
        for k in 0..3 {
            a[k][i] = u[k];
            a[k + 3][i] = m[k];
        }
    }
}

/// Strut state at one pose: what both the residual and the Jacobian need, computed once.
#[derive(Clone, Copy)]
struct StrutState {
    /// Unit strut directions `u_i`.
    units: [Vector3<f64>; STRUTS],
    /// Platform joints rotated into the world frame, `R·P_i`.
    rotated: [Vector3<f64>; STRUTS],
    /// Strut-length residuals `|d_i| − L_i`, mm.
    residual: Vector6<f64>,
}

impl StrutState {
    const ZERO: Self = Self {
        units: [Vector3::new(0.0, 0.0, 0.0); STRUTS],
        rotated: [Vector3::new(0.0, 0.0, 0.0); STRUTS],
        residual: Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The state of the struts of `g` at `pose` against the target `lengths`.
    #[cfg(test)]
    fn at_pose(g: &Geometry, pose: &Pose, lengths: &[f64; STRUTS]) -> Self {
        let mut state = Self::ZERO;
        state.evaluate(g, pose, lengths);
        state
    }

    /// Evaluates the struts of `g` at `pose` against the target `lengths`, in place: the solve
    /// keeps two states and swaps them, since moving one (over 300 bytes) per trial step cost
    /// as much as computing it.
    #[inline(always)]
    fn evaluate(&mut self, g: &Geometry, pose: &Pose, lengths: &[f64; STRUTS]) {
        let r = pose.rotation.matrix();
        for i in 0..STRUTS {
            let rp = r * g.platform[i];
            let d = pose.position + rp - g.base[i];
            let l = d.norm();
            self.units[i] = d * (1.0 / l);
            self.rotated[i] = rp;
            self.residual[i] = l - lengths[i];
        }
    }

    /// `J·s`: the strut-length rates of the twist `s = (v, ω)`, `u_i·(v + ω × R·P_i)`, without
    /// forming `J`.
    #[inline(always)]
    fn rate(&self, s: &Vector6<f64>) -> Vector6<f64> {
        let v = Vector3::new(s[0], s[1], s[2]);
        let w = Vector3::new(s[3], s[4], s[5]);
        let mut out = Vector6::zeros();
        for i in 0..STRUTS {
            out[i] = self.units[i].dot(&(v + w.cross(&self.rotated[i])));
        }
        out
    }

    /// The second-order part `q` of the strut lengths' change under the twist `s = (v, ω)`
    /// (with the rotation `cay(ω) = I + Ω + Ω²/2 + …` of [`Pose::apply_twist`]):
    /// `|d_i + e_i + f_i| = l_i + u_i·e_i + q_i + O(s³)`, with `e_i = v + ω × R·P_i`,
    /// `f_i = ½ ω × (ω × R·P_i)` and `q_i = u_i·f_i + (|e_i|² − (u_i·e_i)²) / 2l_i`.
    #[inline(always)]
    fn curvature(&self, s: &Vector6<f64>, lengths: &[f64; STRUTS]) -> Vector6<f64> {
        let v = Vector3::new(s[0], s[1], s[2]);
        let w = Vector3::new(s[3], s[4], s[5]);
        let mut q = Vector6::zeros();
        for i in 0..STRUTS {
            let wr = w.cross(&self.rotated[i]);
            let e = v + wr;
            let f = w.cross(&wr) * 0.5;
            let ue = self.units[i].dot(&e);
            let l = lengths[i] + self.residual[i];
            q[i] = self.units[i].dot(&f) + (e.norm_squared() - ue * ue) / (2.0 * l);
        }
        q
    }

    /// Factorises the Jacobian at this pose in the place of `slot`'s (a factorisation moved
    /// by value is a few hundred bytes copied a sample); the slot is emptied when it is
    /// singular.
    #[inline(always)]
    fn factorise_into<'a, F: Factorisation>(
        &self,
        slot: &'a mut Option<F>,
    ) -> Result<&'a F, KinematicsError> {
        let fill = |a: &mut [[f64; 6]; 6]| jacobian_into(&self.units, &self.rotated, a);
        if !slot.get_or_insert(F::UNSET).factor_in_place(fill) {
            *slot = None;
            return Err(KinematicsError::Singular);
        }
        slot.as_ref().ok_or(KinematicsError::Singular)
    }

    /// Writes the interface form of the state at a solution into `out`.
    #[inline(always)]
    fn solved_into(&self, exact: bool, out: &mut SolvedState) {
        out.units = self.units;
        out.rotated = self.rotated;
        out.exact = exact;
    }
}

/// Forward kinematics `T = F⁻¹(L)` from the starting pose `start` (warm start: the previous
/// pose along a path; cold start: [`Machine::home`](crate::model::Machine::home)).
pub fn forward(
    g: &Geometry,
    lengths: &[f64; STRUTS],
    start: &Pose,
    options: &ForwardOptions,
) -> Result<ForwardSolution, KinematicsError> {
    solve::<Lu6>(g, lengths, start, &mut None, options, None)
}

/// [`forward`], also writing the strut state at the solution into `state`, so a caller that
/// needs the Jacobian there (the sensitivity) does not compute it again (written in place: a
/// state moved by value is a few hundred bytes copied a sample). `factor` holds, on entry, a
/// factorisation from a nearby pose to start from (the same sample in a previous pass, or the
/// previous sample) or `None`; on return, the factorisation in use at the end.
///
/// Newton–Raphson with a lazily refreshed Jacobian: a factorisation is reused for as long as
/// each step still cuts the residual a thousandfold (near the solution, where the Jacobian
/// barely changes), and refreshed otherwise, so cold starts keep their quadratic convergence
/// while a warm solve costs one factorisation or none.
pub fn forward_with_state(
    g: &Geometry,
    lengths: &[f64; STRUTS],
    start: &Pose,
    factor: &mut Option<Inverse6>,
    state: &mut SolvedState,
    options: &ForwardOptions,
) -> Result<ForwardSolution, KinematicsError> {
    solve(g, lengths, start, factor, options, Some(state))
}

/// The Newton–Raphson solve, writing the state at the solution into `state` when asked.
/// Inlined into both callers, so that [`forward`] neither builds nor moves a state it does not
/// return.
#[inline(always)]
fn solve<F: Factorisation>(
    g: &Geometry,
    lengths: &[f64; STRUTS],
    start: &Pose,
    factor: &mut Option<F>,
    options: &ForwardOptions,
    state: Option<&mut SolvedState>,
) -> Result<ForwardSolution, KinematicsError> {
    // One sum instead of six tests (it is not finite when any length is not).
    if !((lengths[0] + lengths[1]) + (lengths[2] + lengths[3]) + (lengths[4] + lengths[5]))
        .is_finite()
    {
        return Err(KinematicsError::NotFinite("strut lengths"));
    }
    let mut pose = *start;
    // The current state and the trial's, swapped when a trial is accepted.
    let mut current = StrutState::ZERO;
    current.evaluate(g, &pose, lengths);
    let mut trial_state = StrutState::ZERO;
    let mut worst = max_abs(&current.residual);
    // Below this, the residual is at the rounding level of a metre-long strut: stop if the step
    // no longer improves it instead of failing on round-off.
    // (Only wanted when a step fails, which a solve near its answer never does.)
    let rounding_floor =
        || 64.0 * f64::EPSILON * lengths.iter().fold(1.0f64, |m, l| m.max(l.abs()));
    // Whether the factorisation in the slot belongs to the current pose, and whether it may
    // be reused for the next step.
    let mut lu_here = false;
    let mut reuse = factor.is_some();
    let mut iterations = options.max_iterations;
    for iteration in 0..options.max_iterations {
        if !worst.is_finite() {
            return Err(KinematicsError::NotFinite("forward kinematics residual"));
        }
        if worst <= options.tolerance_mm {
            iterations = iteration;
            break;
        }
        let lu = match factor {
            Some(f) if reuse => &*f,
            _ => {
                lu_here = true;
                current.factorise_into(factor)?
            }
        };
        let mut step = lu.solve(&(-current.residual));
        if !lu_here {
            // A factorisation from another pose: one round of refinement against the
            // Jacobian here makes the step Newton's to second order in their difference
            // (a warm solve then ends a step sooner, for less than a step costs).
            let correction = lu.solve(&(-(current.residual + current.rate(&step))));
            step += correction;
        }
        if (CURVATURE_FROM_MM..CURVATURE_UP_TO_MM).contains(&worst) {
            // The step's own second-order change of the struts, taken out by one more solve:
            // the residual after it is of third order in the step instead of second, which
            // saves a step wherever the start is more than a micrometre off.
            let correction = lu.solve(&(-current.curvature(&step, lengths)));
            if max_abs(&correction) <= 0.5 * max_abs(&step) {
                step += correction;
            }
        }
        if !step.iter().all(|s| s.is_finite()) {
            return Err(KinematicsError::Singular);
        }
        // Backtracking keeps cold starts far from the solution on the way down; near the
        // solution the full step is always taken, so the convergence stays quadratic.
        let mut scale = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            let mut trial = pose;
            let v = Vector3::new(step[0], step[1], step[2]) * scale;
            let w = Vector3::new(step[3], step[4], step[5]) * scale;
            trial.apply_twist(&v, &w);
            trial_state.evaluate(g, &trial, lengths);
            let tw = max_abs(&trial_state.residual);
            if tw < worst || tw <= options.tolerance_mm {
                accepted = Some((trial, tw));
                break;
            }
            scale *= 0.5;
        }
        match accepted {
            Some((p, nw)) => {
                reuse = scale == 1.0 && nw <= 1e-3 * worst;
                lu_here = false;
                pose = p;
                std::mem::swap(&mut current, &mut trial_state);
                worst = nw;
            }
            // A stale factorisation may be what failed: refresh it before giving up.
            None if reuse => reuse = false,
            None if worst <= rounding_floor() => {
                iterations = iteration;
                break;
            }
            None => {
                return Err(KinematicsError::NotConverged {
                    iterations: iteration,
                    residual_mm: worst,
                });
            }
        }
    }
    if !(worst <= options.tolerance_mm || worst <= rounding_floor()) {
        return Err(KinematicsError::NotConverged {
            iterations: options.max_iterations,
            residual_mm: worst,
        });
    }
    if let Some(out) = state {
        let exact = match factor {
            Some(_) => lu_here,
            None => {
                current.factorise_into(factor)?;
                true
            }
        };
        current.solved_into(exact, out);
    }
    Ok(ForwardSolution {
        pose,
        iterations,
        residual_mm: worst,
    })
}

#[cfg(test)]
mod tests;
