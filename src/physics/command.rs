//! The command path of one vehicle (docs/model.md §2, §7.1): the virtual command u_k = [δa, δe, δr]
//! (rad) that a controller sends at step k passes, in this order,
//! - the transport delay of d whole control steps (d ≤ [`MAX_DELAY_STEPS`]): the command applied
//!   over step k is the one sent at step k − d, and the fill command (the trim command of the
//!   reset, δa = δr = 0, δe = the trim, on the grid of normalised actions: [`on_action_grid`])
//!   over steps 0 … d − 1 ([`DelayLine`]);
//! - the mixing of §2 into the surface commands [δR, δL, δr] ([`crate::physics::actuator::surface_commands`]);
//! - a stuck surface's frozen command in the place of its own ([`crate::physics::fault::FaultState`]).
//!
//! The [`crate::simulator::Simulator`] holds the whole path (the delay line with the fault), so
//! that the env, its batch, the lanes and every copy of the plant a planner flies step the same
//! one. With d = 0 the applied command is the sent one itself, bit for bit.

use nalgebra::Vector3;

use crate::error::SimError;
use crate::physics::fault::MAX_DELAY_STEPS;
use crate::physics::vehicle::SURFACE_LIMIT_RAD;

/// Length of the ring of sent commands (the longest delay plus the current step).
pub const DELAY_RING: usize = MAX_DELAY_STEPS as usize + 1;

/// `command_rad` as the command of its normalised action, (u / 20°) · 20° (within one rounding
/// of `command_rad`): the fill command of a delay line, the one an env sends for its trim
/// action, so that a `Simulator` and an env given the same commands fly the same bits.
pub fn on_action_grid(command_rad: &Vector3<f64>) -> Vector3<f64> {
    (command_rad / SURFACE_LIMIT_RAD) * SURFACE_LIMIT_RAD
}

/// The transport delay line (docs/model.md §7.1): the last sent virtual commands (rad), command k
/// at `sent[k % DELAY_RING]`, and the fill command applied while the line fills.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DelayLine {
    sent: [Vector3<f64>; DELAY_RING],
    /// The virtual command (rad) applied over the steps k < d.
    fill_rad: Vector3<f64>,
}

impl DelayLine {
    /// An empty line that applies `fill_rad` until the first sent command arrives.
    pub fn new(fill_rad: Vector3<f64>) -> Self {
        Self {
            sent: [fill_rad; DELAY_RING],
            fill_rad,
        }
    }

    /// The virtual command (rad) applied over step `k` with a delay of `d` steps when `sent_rad`
    /// is sent at step k: `sent_rad` itself without delay, else the command sent at step k − d,
    /// or the fill command while k < d.
    pub fn applied(&self, d: u32, k: u64, sent_rad: &Vector3<f64>) -> Vector3<f64> {
        let d = u64::from(d);
        if d == 0 {
            *sent_rad
        } else if k < d {
            self.fill_rad
        } else {
            self.sent[((k - d) % DELAY_RING as u64) as usize]
        }
    }

    /// Records `sent_rad` as the command sent at step `k`.
    pub fn push(&mut self, k: u64, sent_rad: &Vector3<f64>) {
        self.sent[(k % DELAY_RING as u64) as usize] = *sent_rad;
    }

    /// Fills the line with `command_rad`, as if it had been sent at every past step (the fill
    /// command stays).
    pub fn hold(&mut self, command_rad: &Vector3<f64>) {
        self.sent = [*command_rad; DELAY_RING];
    }

    /// The fill command (rad).
    pub fn fill_rad(&self) -> Vector3<f64> {
        self.fill_rad
    }

    /// Every command of the line (rad): the sent ones, then the fill command.
    pub fn commands(&self) -> impl Iterator<Item = &Vector3<f64>> {
        self.sent.iter().chain(std::iter::once(&self.fill_rad))
    }

    /// `Ok` if every command of the line is finite.
    pub fn check_consistent(&self) -> Result<(), SimError> {
        if self
            .commands()
            .flat_map(|c| c.iter())
            .all(|v| v.is_finite())
        {
            Ok(())
        } else {
            Err(SimError::invalid(
                "delay",
                "the delay line's commands must be finite",
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_applies_the_command_of_step_k_minus_d_and_the_fill_before() {
        let fill = Vector3::new(0.0, 0.03, 0.0);
        for d in 0..=MAX_DELAY_STEPS {
            let mut line = DelayLine::new(fill);
            for k in 0..40u64 {
                let sent = Vector3::new(k as f64, -(k as f64), 0.5);
                let got = line.applied(d, k, &sent);
                let want = if d == 0 {
                    sent
                } else if k < u64::from(d) {
                    fill
                } else {
                    let j = (k - u64::from(d)) as f64;
                    Vector3::new(j, -j, 0.5)
                };
                assert_eq!(got, want, "d = {d}, k = {k}");
                line.push(k, &sent);
            }
        }
    }

    #[test]
    fn a_held_line_applies_the_held_command_until_new_ones_arrive() {
        let mut line = DelayLine::new(Vector3::zeros());
        let held = Vector3::new(0.1, 0.2, 0.3);
        line.hold(&held);
        let sent = Vector3::new(1.0, 1.0, 1.0);
        for k in 10..13u64 {
            assert_eq!(line.applied(3, k, &sent), held);
            line.push(k, &sent);
        }
        assert_eq!(line.applied(3, 13, &sent), sent);
        assert_eq!(line.fill_rad(), Vector3::zeros());
    }

    #[test]
    fn a_non_finite_command_is_inconsistent() {
        let mut line = DelayLine::new(Vector3::zeros());
        assert!(line.check_consistent().is_ok());
        line.push(4, &Vector3::new(f64::NAN, 0.0, 0.0));
        assert!(line.check_consistent().is_err());
    }
}
