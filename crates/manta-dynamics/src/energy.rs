//! Energy audit of a time history.
//!
//! With `Π(u, t)` the problem's total potential at time `t` (strain energy `U` plus the
//! potential `Ω = Π - U` of the loads) and `T = v^T M v / 2`:
//!
//! * work of the loads `W = -(Ω(t) - Ω(0)) + Σ_steps [Π(u, t_{n+1}) - Π(u, t_n)]`: the first
//!   term is the work of the loads on the motion, the second the work of their change in time
//!   at fixed `u` (for the energy-consistent scheme split exactly at the mid-step, otherwise the
//!   trapezoidal average of the change at `u_n` and at `u_{n+1}`, exact for loads linear in
//!   their amplitude: pressures, forces);
//! * viscous dissipation `D = Σ h v_{n+1/2}^T C v_{n+1/2}` with `v_{n+1/2} = (v_n + v_{n+1})/2`;
//! * balance `B = T + U + D - T_0 - U_0 - W`: exactly 0 in continuous time; for the
//!   energy-consistent scheme 0 to the Newton tolerance; otherwise `-B` is the energy removed
//!   by the scheme itself (numerical dissipation) plus its truncation error.
//!
//! `relative_error = |B| / max(max_t |W|, max_t (T + U), T_0 + U_0)` ("relative to the work
//! done"; for free vibration the initial energy is the scale).

use serde::Serialize;

/// Energies at one time (mJ = N mm).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct EnergyRecord {
    pub time: f64,
    pub kinetic: f64,
    pub strain: f64,
    /// Work done by the loads since t = 0.
    pub external_work: f64,
    /// Energy dissipated by damping since t = 0.
    pub dissipated: f64,
    /// `B = T + U + D - T0 - U0 - W`.
    pub balance: f64,
}

/// Running audit.
#[derive(Clone, Debug, Default, Serialize)]
pub struct EnergyAudit {
    pub initial: EnergyRecord,
    pub current: EnergyRecord,
    /// `Ω` at t = 0 (potential of the loads).
    load_potential0: f64,
    time_work: f64,
    /// Largest `|W|` and `T + U` seen.
    pub max_work: f64,
    pub max_mechanical: f64,
    /// Largest `|B|` seen.
    pub max_balance: f64,
}

impl EnergyAudit {
    /// `potential = Π(u0, t0)`, `strain = U(u0)` (use `potential` when the problem gives no
    /// split).
    pub fn new(time: f64, kinetic: f64, potential: f64, strain: f64) -> Self {
        let rec = EnergyRecord {
            time,
            kinetic,
            strain,
            ..Default::default()
        };
        EnergyAudit {
            initial: rec,
            current: rec,
            load_potential0: potential - strain,
            time_work: 0.0,
            max_work: 0.0,
            max_mechanical: kinetic + strain,
            max_balance: 0.0,
        }
    }

    /// Records an accepted step: energies at its end and the step's time work and
    /// dissipation.
    pub fn record(
        &mut self,
        time: f64,
        kinetic: f64,
        potential: f64,
        strain: f64,
        step_time_work: f64,
        step_dissipation: f64,
    ) -> EnergyRecord {
        self.time_work += step_time_work;
        let omega = potential - strain;
        let work = -(omega - self.load_potential0) + self.time_work;
        let dissipated = self.current.dissipated + step_dissipation;
        let balance =
            kinetic + strain + dissipated - self.initial.kinetic - self.initial.strain - work;
        self.current = EnergyRecord {
            time,
            kinetic,
            strain,
            external_work: work,
            dissipated,
            balance,
        };
        self.max_work = self.max_work.max(work.abs());
        self.max_mechanical = self.max_mechanical.max(kinetic + strain);
        self.max_balance = self.max_balance.max(balance.abs());
        self.current
    }

    /// Scale of the balance: `max(max |W|, max (T + U), T0 + U0)`.
    pub fn scale(&self) -> f64 {
        self.max_work
            .max(self.max_mechanical)
            .max(self.initial.kinetic + self.initial.strain)
            .max(f64::MIN_POSITIVE)
    }

    /// `|B| / scale` now.
    pub fn relative_error(&self) -> f64 {
        self.current.balance.abs() / self.scale()
    }

    /// `max_t |B| / scale`.
    pub fn max_relative_error(&self) -> f64 {
        self.max_balance / self.scale()
    }
}
