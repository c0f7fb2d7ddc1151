//! Recordings as joint trajectories and poses, and back: forward and
//! inverse kinematics over the rows.

use super::*;

impl Recording {
    pub(super) fn arm_columns(&self, arm: usize) -> Result<&ArmColumns> {
        self.arms.get(arm).ok_or_else(|| Error::InvalidSetting {
            name: "arm",
            reason: format!(
                "recording has {} arm(s), asked for arm {arm}",
                self.arms.len()
            ),
        })
    }

    /// The joint trajectory of arm `arm` (time in s from the first row,
    /// gripper from `gripper_position` when present). A file with
    /// `gripper_force` but no `gripper_position` (every position NaN) has no
    /// gripper trajectory, rather than a NaN one.
    pub fn joint_trajectory(&self, arm: usize) -> Result<JointTrajectory> {
        let cols = self.arm_columns(arm)?;
        let has_position = cols.has_gripper
            && self
                .samples
                .iter()
                .any(|s| !s.arms[arm].gripper_position.is_nan());
        let t0 = self.samples.first().map_or(0.0, |s| s.time_ms);
        let points = self
            .samples
            .iter()
            .map(|s| TrajPoint {
                time: (s.time_ms - t0) / 1000.0,
                positions: s.arms[arm].joints.clone(),
                gripper: has_position.then_some(s.arms[arm].gripper_position),
            })
            .collect();
        Ok(JointTrajectory {
            joint_names: cols.joint_names.clone(),
            points,
        })
    }

    /// The poses of arm `arm`, one per row.
    pub fn poses(&self, arm: usize) -> Result<Vec<Pose>> {
        let cols = self.arm_columns(arm)?;
        if !cols.has_pose {
            return Err(Error::InvalidTrajectory {
                reason: format!("arm {arm} has no pose columns"),
            });
        }
        Ok(self
            .samples
            .iter()
            .map(|s| Pose::from_array(s.arms[arm].pose))
            .collect())
    }

    /// A recording of one arm executing `traj`: pose columns from FK, the
    /// gripper from the points (0 when absent), force 0, ROS time from 0.
    pub fn from_trajectory(arm: &Arm, traj: &JointTrajectory) -> Result<Recording> {
        Recording::from_trajectories(&[(arm, traj)])
    }

    /// A recording of several arms (both Baxter arms) executing
    /// trajectories with the same times.
    pub fn from_trajectories(arms: &[(&Arm, &JointTrajectory)]) -> Result<Recording> {
        let Some((_, first)) = arms.first() else {
            return Err(Error::InvalidTrajectory {
                reason: "no arm".into(),
            });
        };
        let n = first.points.len();
        let mut cols = Vec::new();
        for (arm, tr) in arms {
            if tr.points.len() != n
                || tr
                    .points
                    .iter()
                    .zip(&first.points)
                    .any(|(a, b)| a.time != b.time)
            {
                return Err(Error::InvalidTrajectory {
                    reason: "the arms' trajectories have different times".into(),
                });
            }
            cols.push(ArmColumns {
                joint_names: arm.joint_names().to_vec(),
                has_pose: true,
                has_gripper: true,
            });
        }
        let t0 = first.points.first().map_or(0.0, |p| p.time);
        let mut samples = Vec::with_capacity(n);
        for i in 0..n {
            let t = first.points[i].time - t0;
            let mut arm_samples = Vec::with_capacity(arms.len());
            for (arm, tr) in arms {
                let p = &tr.points[i];
                let pose = arm.fk(&p.positions)?;
                arm_samples.push(ArmSample {
                    pose: pose.to_array(),
                    gripper_position: p.gripper.unwrap_or(0.0),
                    gripper_force: 0.0,
                    joints: p.positions.clone(),
                });
            }
            let ns = (t * 1e9).round() as i64;
            samples.push(Sample {
                time_ms: t * 1000.0,
                ros_secs: ns.div_euclid(1_000_000_000),
                ros_nsecs: ns.rem_euclid(1_000_000_000),
                arms: arm_samples,
            });
        }
        Ok(Recording {
            arms: cols,
            samples,
            lines: Vec::new(),
        })
    }

    /// One arm's joint states read from a robot, as rows (see
    /// [`Sample::joint_state`]), with the pose and gripper columns (the ROS
    /// bridges' recordings).
    pub(crate) fn of_joint_states(arm: &Arm, samples: Vec<Sample>) -> Recording {
        Recording {
            arms: vec![ArmColumns {
                joint_names: arm.joint_names().to_vec(),
                has_pose: true,
                has_gripper: true,
            }],
            samples,
            lines: Vec::new(),
        }
    }

    /// The index of the recording's arm whose joint columns are those of
    /// `arm`, if any.
    pub fn find_arm(&self, arm: &Arm) -> Option<usize> {
        self.arms
            .iter()
            .position(|c| c.joint_names == arm.joint_names())
    }

    /// Fills the pose columns of arm `index` from its joints by FK with the
    /// model `arm` (whose joints the columns must be).
    pub fn compute_arm_poses(&mut self, index: usize, arm: &Arm) -> Result<()> {
        let cols = self.arm_columns(index)?;
        if cols.joint_names != arm.joint_names() {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "arm {index} has joints [{}], not those of {} [{}]",
                    cols.joint_names.join(", "),
                    arm,
                    arm.joint_names().join(", ")
                ),
            });
        }
        for (row, s) in self.samples.iter_mut().enumerate() {
            let q = &s.arms[index].joints;
            if q.iter().any(|v| !v.is_finite()) {
                return Err(Error::InvalidTrajectory {
                    reason: format!("row {} of arm {index}: joint value not finite", row + 1),
                });
            }
            s.arms[index].pose = arm.fk(q)?.to_array();
        }
        self.arms[index].has_pose = true;
        Ok(())
    }

    /// Fills the joint columns of arm `index` from its pose columns by IK
    /// with the model `arm`, the first row seeded from `seed`, each later
    /// row from the previous solution. The joint columns become `arm`'s.
    pub fn compute_arm_joints(
        &mut self,
        index: usize,
        arm: &Arm,
        seed: &[f64],
        settings: &IkConfig,
    ) -> Result<()> {
        let poses = self.poses(index)?;
        let qs = arm.ik_path(&poses, seed, settings)?;
        for (s, q) in self.samples.iter_mut().zip(qs) {
            s.arms[index].joints = q;
        }
        self.arms[index].joint_names = arm.joint_names().to_vec();
        Ok(())
    }

    /// Fills the pose columns of every arm from its joints by FK (`arms`:
    /// the model of each arm, in order).
    pub fn compute_poses(&mut self, arms: &[&Arm]) -> Result<()> {
        self.check_models(arms)?;
        for s in &mut self.samples {
            for (v, arm) in s.arms.iter_mut().zip(arms) {
                v.pose = arm.fk(&v.joints)?.to_array();
            }
        }
        for c in &mut self.arms {
            c.has_pose = true;
        }
        Ok(())
    }

    /// Fills the joint columns of every arm from its pose columns by IK,
    /// each row seeded from the previous one (the first from the arm's home).
    pub fn compute_joints(&mut self, arms: &[&Arm], settings: &IkConfig) -> Result<()> {
        if arms.len() != self.arms.len() {
            return Err(Error::DimensionMismatch {
                expected: self.arms.len(),
                found: arms.len(),
                what: "arm models for the recording's arms",
            });
        }
        for (k, arm) in arms.iter().enumerate() {
            let poses = self.poses(k)?;
            let qs = arm.ik_path(&poses, arm.home(), settings)?;
            for (s, q) in self.samples.iter_mut().zip(qs) {
                s.arms[k].joints = q;
            }
            self.arms[k].joint_names = arm.joint_names().to_vec();
        }
        Ok(())
    }

    pub(super) fn check_models(&self, arms: &[&Arm]) -> Result<()> {
        if arms.len() != self.arms.len() {
            return Err(Error::DimensionMismatch {
                expected: self.arms.len(),
                found: arms.len(),
                what: "arm models for the recording's arms",
            });
        }
        for (c, a) in self.arms.iter().zip(arms) {
            if let Some(reason) = a.joints_mismatch(&c.joint_names) {
                return Err(Error::InvalidTrajectory { reason });
            }
        }
        Ok(())
    }
}

impl Sample {
    /// A joint state of `arm` read at ROS time `ros_secs`.`ros_nsecs`,
    /// `since_first_ns` after the first one read: the pose by FK, gripper
    /// position and force 0.
    pub(crate) fn joint_state(
        arm: &Arm,
        since_first_ns: i64,
        ros_secs: i64,
        ros_nsecs: i64,
        joints: Vec<f64>,
    ) -> Result<Sample> {
        Ok(Sample {
            time_ms: since_first_ns as f64 / 1e6,
            ros_secs,
            ros_nsecs,
            arms: vec![ArmSample {
                pose: arm.fk(&joints)?.to_array(),
                gripper_position: 0.0,
                gripper_force: 0.0,
                joints,
            }],
        })
    }
}
