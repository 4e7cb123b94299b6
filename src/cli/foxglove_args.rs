//! `--foxglove [ADDR:PORT]` and `--foxglove-queue`, the same two flags on `node` and `replay`.

use anyhow::{Result, bail};
use clap::Args as ClapArgs;
use flapwing::foxglove::ServerConfig;

#[derive(ClapArgs, Debug)]
pub struct FoxgloveArgs {
    /// Serve Foxglove's WebSocket protocol (default address 127.0.0.1:8765, the one Foxglove's
    /// "Open connection" proposes; another only when given). `node`: every topic, the 3D scene,
    /// the Parameters panel, client publish of WingCommand and the services, beside DDS;
    /// `replay`: the recording, instead of DDS.
    #[arg(
        long,
        value_name = "ADDR:PORT",
        num_args = 0..=1,
        default_missing_value = flapwing::foxglove::DEFAULT_ADDR
    )]
    pub foxglove: Option<String>,
    /// With --foxglove: each client's queue, in messages; a client that falls further behind
    /// loses its oldest ones (its own, nobody else's).
    #[arg(long, requires = "foxglove", value_name = "MESSAGES", default_value_t = flapwing::foxglove::server::DEFAULT_QUEUE)]
    pub foxglove_queue: usize,
}

impl FoxgloveArgs {
    /// The server to run, or None without --foxglove.
    pub fn server(&self) -> Result<Option<ServerConfig>> {
        let Some(addr) = &self.foxglove else {
            return Ok(None);
        };
        if self.foxglove_queue == 0 {
            bail!("--foxglove-queue must be at least 1");
        }
        Ok(Some(ServerConfig {
            addr: flapwing::foxglove::parse_addr(addr)?,
            queue: self.foxglove_queue,
            ..ServerConfig::default()
        }))
    }
}
