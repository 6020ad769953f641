//! Helpers shared by the RL tests.

use agents::{Observation, UavOutcome};

/// One outcome per UAV of `o`, in observation order.
pub fn outcomes(
    o: &Observation,
    transport: &[f64],
    telecom: &[f64],
    collided: &[bool],
) -> Vec<UavOutcome> {
    o.uavs
        .iter()
        .zip(transport)
        .zip(telecom)
        .zip(collided)
        .map(
            |(((u, &transport_reward), &telecom_reward), &collided)| UavOutcome {
                key: u.key,
                transport_reward,
                telecom_reward,
                collided,
            },
        )
        .collect()
}
