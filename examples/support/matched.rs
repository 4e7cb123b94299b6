//! Waiting for a RustDDS writer to match a reader, shared by the examples that start DDS.

use ros2_client::dds::rustdds::{
    DataWriterStatus, StatusEvented,
    no_key::{DataWriter, SerializerAdapter},
};
use std::time::{Duration, Instant};

/// Waits (up to `patience`) until `w` has matched a reader. A volatile writer never sends what
/// it wrote before a reader matched (it sends that reader a GAP), so writing before the match
/// loses samples that are acknowledged all the same. A fixed sleep after discovery was not
/// enough on a loaded machine.
pub fn matched<D, SA: SerializerAdapter<D>>(
    w: &DataWriter<D, SA>,
    what: &str,
    patience: Duration,
) -> Result<(), String> {
    let t0 = Instant::now();
    loop {
        while let Some(status) = w.try_recv_status() {
            if let DataWriterStatus::PublicationMatched { current, .. } = status
                && current.count() > 0
            {
                return Ok(());
            }
        }
        if t0.elapsed() > patience {
            return Err(format!(
                "{what}: no reader matched in {} s",
                patience.as_secs()
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
