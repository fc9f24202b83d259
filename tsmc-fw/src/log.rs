//! Logging for real boards: with the `defmt` feature, the start, each accepted
//! handshake and each fault go out through defmt over RTT (a debug probe reads them);
//! without it, nothing is compiled in. Called on changes only, never once a period.

#[cfg(feature = "defmt")]
use tsmc_proto::FaultCode;

/// The firmware has started its loop.
pub fn started() {
    #[cfg(feature = "defmt")]
    defmt::info!("tsmc-fw: node loop started");
}

/// The node's handshake (its period, µs) or latched fault changed (a build without
/// `defmt` does not look: [`crate::control`] compares the state only to log it).
#[cfg(feature = "defmt")]
pub fn state(period_us: Option<u32>, fault: Option<FaultCode>) {
    match (period_us, fault) {
        (_, Some(code)) => defmt::warn!("tsmc-fw: fault latched: {}", code as u8),
        (Some(us), None) => defmt::info!("tsmc-fw: handshake accepted, period {} us", us),
        (None, None) => defmt::info!("tsmc-fw: waiting for a Hello"),
    }
}
