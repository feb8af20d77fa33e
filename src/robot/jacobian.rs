//! The geometric Jacobian of a [`Chain`] in the `from` frame: 6×n, linear velocity
//! rows then angular velocity rows. For joint `i` with unit axis `z_i` (times the
//! direction of travel `s_i`) at origin `p_i`, both in the `from` frame, and tip
//! position `p_e` (Siciliano et al. 2009, eq. 3.30):
//! - rotation: `J_i = [z_i × (p_e − p_i); z_i]`,
//! - translation: `J_i = [z_i; 0]`.

use super::chain::{Chain, MotionKind};
use super::fk::joint_motion;
use super::RobotError;
use nalgebra::{Isometry3, Matrix6xX, Vector3};

impl Chain {
    /// The 6×n geometric Jacobian at `q` (linear rows 0–2, angular rows 3–5).
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, RobotError> {
        self.check_joints(q)?;
        let mut jac = Matrix6xX::zeros(self.dof());
        self.jacobian_into(q, &mut jac);
        Ok(jac)
    }

    /// Write the Jacobian at `q` into `jac` (which must be 6×[`Chain::dof`]) and
    /// return the tip pose. Allocation-free; `q` is not checked.
    pub fn jacobian_into(&self, q: &[f64], jac: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        debug_assert_eq!(jac.ncols(), self.dof());
        let mut t = self.prefix;
        for (i, j) in self.joints.iter().enumerate() {
            let qi = q.get(i).copied().unwrap_or(0.0);
            let z = t.rotation * (j.axis.into_inner() * j.sign);
            let p = t.translation.vector;
            let mut col = jac.column_mut(i);
            // Rows 0–2 temporarily hold p_i; rows 3–5 hold z_i.
            col.fixed_rows_mut::<3>(0).copy_from(&p);
            col.fixed_rows_mut::<3>(3).copy_from(&z);
            t = t * joint_motion(j, qi) * j.after;
        }
        let pe = t.translation.vector;
        for (i, j) in self.joints.iter().enumerate() {
            let mut col = jac.column_mut(i);
            let p: Vector3<f64> = col.fixed_rows::<3>(0).into_owned();
            let z: Vector3<f64> = col.fixed_rows::<3>(3).into_owned();
            match j.motion {
                MotionKind::Rotation => {
                    col.fixed_rows_mut::<3>(0).copy_from(&z.cross(&(pe - p)));
                }
                MotionKind::Translation => {
                    col.fixed_rows_mut::<3>(0).copy_from(&z);
                    col.fixed_rows_mut::<3>(3).fill(0.0);
                }
            }
        }
        t
    }
}
