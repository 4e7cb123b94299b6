//! The `--hil` link names of issue 12 §2: `udp://HOST:PORT` (127.0.0.1:9870 by default),
//! `serial:///dev/ttyACM0?baud=921600`, `ros`. Parsing only.

use super::serial::DEFAULT_BAUD;
use super::udp::DEFAULT_UDP;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::str::FromStr;

/// Which link a board talks over.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkSpec {
    /// Bind this address; replies go to the sender of the last valid frame.
    Udp(SocketAddr),
    /// A tty, COBS-framed.
    Serial { path: PathBuf, baud: u32 },
    /// `~/drive` in, `~/sensors` out (the node's ROS link).
    Ros,
}

impl FromStr for LinkSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = |why: &str| {
            format!(
                "--hil `{s}`: {why} (udp://127.0.0.1:9870, serial:///dev/ttyACM0?baud=921600, ros)"
            )
        };
        if s == "ros" {
            return Ok(Self::Ros);
        }
        if s == "udp" {
            return Ok(Self::Udp(DEFAULT_UDP.parse().map_err(|_| bad("default"))?));
        }
        if let Some(rest) = s.strip_prefix("udp://") {
            let rest = rest.trim_end_matches('/');
            let (host, port) = rest.rsplit_once(':').ok_or_else(|| bad("give HOST:PORT"))?;
            let port: u16 = port.parse().map_err(|_| bad("the port is not a number"))?;
            let host = host.trim_start_matches('[').trim_end_matches(']');
            let ip: IpAddr = match host {
                "" | "localhost" => IpAddr::V4(Ipv4Addr::LOCALHOST),
                h => h
                    .parse()
                    .map_err(|_| bad("the host is not an IP address"))?,
            };
            return Ok(Self::Udp(SocketAddr::new(ip, port)));
        }
        if let Some(rest) = s.strip_prefix("serial://") {
            let (path, query) = match rest.split_once('?') {
                Some((p, q)) => (p, Some(q)),
                None => (rest, None),
            };
            if !path.starts_with('/') {
                return Err(bad("the tty path must be absolute"));
            }
            let mut baud = DEFAULT_BAUD;
            for kv in query.into_iter().flat_map(|q| q.split('&')) {
                match kv.split_once('=') {
                    Some(("baud", v)) => {
                        baud = v.parse().map_err(|_| bad("baud is not a number"))?;
                        super::serial::speed(baud).map_err(|e| bad(&e.to_string()))?;
                    }
                    _ => return Err(bad("the only option is baud=N")),
                }
            }
            return Ok(Self::Serial {
                path: path.into(),
                baud,
            });
        }
        Err(bad("unknown link"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_spellings_parse() {
        assert_eq!(
            "udp://127.0.0.1:9870".parse(),
            Ok(LinkSpec::Udp("127.0.0.1:9870".parse().unwrap()))
        );
        assert_eq!(
            "udp".parse(),
            Ok(LinkSpec::Udp("127.0.0.1:9870".parse().unwrap()))
        );
        assert_eq!(
            "udp://:9999".parse(),
            Ok(LinkSpec::Udp("127.0.0.1:9999".parse().unwrap()))
        );
        assert_eq!(
            "udp://[::1]:9870".parse(),
            Ok(LinkSpec::Udp("[::1]:9870".parse().unwrap()))
        );
        assert_eq!(
            "serial:///dev/ttyACM0?baud=921600".parse(),
            Ok(LinkSpec::Serial {
                path: "/dev/ttyACM0".into(),
                baud: 921_600
            })
        );
        assert_eq!(
            "serial:///dev/ttyUSB1".parse(),
            Ok(LinkSpec::Serial {
                path: "/dev/ttyUSB1".into(),
                baud: DEFAULT_BAUD
            })
        );
        assert_eq!("ros".parse(), Ok(LinkSpec::Ros));
        for bad in [
            "tcp://1.2.3.4:5",
            "udp://host:5",
            "udp://1.2.3.4",
            "udp://1.2.3.4:x",
            "serial://dev/tty",
            "serial:///dev/tty?speed=9600",
            "serial:///dev/tty?baud=12345",
            "",
        ] {
            assert!(bad.parse::<LinkSpec>().is_err(), "{bad}");
        }
    }
}
