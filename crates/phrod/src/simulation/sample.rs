//! One trajectory sample of a simulation and its row of `trajectory.csv` (units in the column
//! names).

/// One trajectory sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Tip position, m.
    pub tip: [f64; 3],
    /// Stored energy H, J.
    pub stored: f64,
    /// Dissipated energy so far, J.
    pub dissipated: f64,
    /// Energy supplied so far (all ports), J.
    pub supplied: f64,
    /// H(t) - H(0) + D(t) - S(t), J.
    pub balance_error: f64,
    /// Newton iterations of the last step.
    pub newton_iterations: usize,
    /// Piezo position and velocity (x, y, vx, vy), m and m/s, when the clamp is driven.
    pub piezo: Option<[f64; 4]>,
    /// Applied voltages over the last step (x, y), V, when the clamp is driven.
    pub voltage: Option<[f64; 2]>,
    /// Tip reference at the sample's time (x, y), m, in a controlled run.
    pub reference: Option<[f64; 2]>,
    /// Closed-loop energy H_cl of paper eq. 42, J, in a controlled run.
    pub closed_loop_energy: Option<f64>,
}

impl Sample {
    /// The columns of `trajectory.csv` (units in the names) for a run with or without the
    /// piezo drive and the controller: the names of [`Sample::row`]'s values.
    pub fn columns(driven: bool, controlled: bool) -> Vec<&'static str> {
        let mut c = vec![
            "time_s",
            "tip_x_m",
            "tip_y_m",
            "tip_z_m",
            "tip_dx_m",
            "tip_dy_m",
            "tip_dz_m",
            "energy_stored_j",
            "energy_dissipated_j",
            "energy_supplied_j",
            "energy_balance_error_j",
            "newton_iterations",
        ];
        if driven {
            c.extend([
                "piezo_x_m",
                "piezo_y_m",
                "piezo_vx_m_s",
                "piezo_vy_m_s",
                "voltage_x_v",
                "voltage_y_v",
            ]);
        }
        if controlled {
            c.extend(["reference_x_m", "reference_y_m", "closed_loop_energy_j"]);
        }
        c
    }

    /// The values of this sample in the order of [`Sample::columns`]; tip displacements are
    /// measured from `rest_tip`.
    pub fn row(&self, rest_tip: [f64; 3]) -> Vec<f64> {
        let mut row = vec![self.time];
        row.extend(self.tip);
        row.extend((0..3).map(|c| self.tip[c] - rest_tip[c]));
        row.extend([
            self.stored,
            self.dissipated,
            self.supplied,
            self.balance_error,
            self.newton_iterations as f64,
        ]);
        if let (Some(p), Some(v)) = (self.piezo, self.voltage) {
            row.extend(p);
            row.extend(v);
        }
        if let (Some(r), Some(h)) = (self.reference, self.closed_loop_energy) {
            row.extend(r);
            row.push(h);
        }
        row
    }
}
