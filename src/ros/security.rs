//! DDS Security for the node: which SROS2 enclave directory it uses, from `--enclave DIR` or
//! the ROS variables, with their ROS meaning (rcl's `security.c`):
//!
//! - `ROS_SECURITY_ENABLE=true` turns security on (any other value, or none, leaves it off);
//! - `ROS_SECURITY_KEYSTORE`: the keystore; the enclave is `<keystore>/enclaves/<enclave>`;
//! - `ROS_SECURITY_ENCLAVE_OVERRIDE`: the enclave name instead of the node's (`/flapwing`);
//! - `ROS_SECURITY_STRATEGY=Enforce`: no start without valid files; anything else is
//!   Permissive: without them the node starts unsecured, with a warning.
//!
//! `--enclave DIR` names the enclave directory itself and always enforces. The six files are
//! checked here (present, readable, of the right kind) so that the error names the file;
//! RustDDS then verifies the signatures and the chain when it creates the participant.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// The node's enclave unless `ROS_SECURITY_ENCLAVE_OVERRIDE` names another.
pub const DEFAULT_ENCLAVE: &str = "/flapwing";

/// The files of an SROS2 enclave (rmw_dds_common's names), with what each must hold.
pub const ENCLAVE_FILES: [(&str, Kind); 6] = [
    ("identity_ca.cert.pem", Kind::Certificate),
    ("cert.pem", Kind::Certificate),
    ("key.pem", Kind::PrivateKey),
    ("permissions_ca.cert.pem", Kind::Certificate),
    ("governance.p7s", Kind::Signed),
    ("permissions.p7s", Kind::Signed),
];

/// What an enclave file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A PEM X.509 certificate.
    Certificate,
    /// A PEM private key (PKCS#8 or SEC1), unencrypted as sros2 writes them.
    PrivateKey,
    /// An S/MIME signed document (governance or permissions).
    Signed,
}

impl Kind {
    fn describe(self) -> &'static str {
        match self {
            Kind::Certificate => "a PEM certificate (-----BEGIN CERTIFICATE-----)",
            Kind::PrivateKey => {
                "an unencrypted PEM private key (-----BEGIN PRIVATE KEY----- or EC PRIVATE KEY)"
            }
            Kind::Signed => "an S/MIME signed document (MIME-Version, multipart/signed)",
        }
    }

    fn matches(self, text: &str) -> bool {
        match self {
            Kind::Certificate => text.contains("-----BEGIN CERTIFICATE-----"),
            Kind::PrivateKey => {
                text.contains("-----BEGIN PRIVATE KEY-----")
                    || text.contains("-----BEGIN EC PRIVATE KEY-----")
            }
            Kind::Signed => text.contains("MIME-Version") && text.contains("multipart/signed"),
        }
    }
}

/// ROS_SECURITY_STRATEGY.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    Enforce,
    Permissive,
}

/// What the node does about security.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Security {
    /// Not asked for: a plain participant.
    Off,
    /// Asked for under Permissive but not possible: a plain participant, and this warning.
    Unsecured { warning: String },
    /// A secure participant with the enclave in this directory (its files checked).
    Enclave(PathBuf),
}

/// Why the node refuses to start (Enforce, or `--enclave`).
#[derive(Debug, Error)]
pub enum SecurityError {
    #[error(
        "ROS_SECURITY_ENABLE=true and ROS_SECURITY_STRATEGY=Enforce, but ROS_SECURITY_KEYSTORE is not set"
    )]
    NoKeystore,
    #[error("enclave `{enclave}`: no directory {dir}")]
    NoEnclave { enclave: String, dir: PathBuf },
    #[error("enclave name `{0}` must be absolute (start with /) and hold no `..`")]
    BadEnclaveName(String),
    #[error("security file {file} is missing")]
    Missing { file: PathBuf },
    #[error("security file {file} cannot be read")]
    Unreadable {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("security file {file} is invalid: it should be {expected}")]
    Invalid {
        file: PathBuf,
        expected: &'static str,
    },
    #[error(
        "this flapwing was built without the `security` feature (cargo build --features security)"
    )]
    NotBuilt,
    /// RustDDS refused the files (a signature, the chain, the permissions' subject or validity).
    #[error("DDS Security refused the enclave {dir}: {reason}")]
    Refused { dir: PathBuf, reason: String },
}

/// The node's security from `--enclave` (`enclave_dir`) and the variables `env` gives (a
/// lookup, `std::env::var` in the binary). `compiled` says whether the `security` feature is
/// built in.
pub fn resolve(
    enclave_dir: Option<&Path>,
    env: impl Fn(&str) -> Option<String>,
    compiled: bool,
) -> Result<Security, SecurityError> {
    if let Some(dir) = enclave_dir {
        if !compiled {
            return Err(SecurityError::NotBuilt);
        }
        check_enclave(dir)?;
        return Ok(Security::Enclave(dir.to_path_buf()));
    }
    if env("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
        return Ok(Security::Off);
    }
    let strategy = match env("ROS_SECURITY_STRATEGY").as_deref() {
        Some("Enforce") => Strategy::Enforce,
        _ => Strategy::Permissive,
    };
    let found = enclave_from_keystore(&env, compiled);
    match (found, strategy) {
        (Ok(dir), _) => Ok(Security::Enclave(dir)),
        (Err(e), Strategy::Enforce) => Err(e),
        (Err(e), Strategy::Permissive) => Ok(Security::Unsecured {
            warning: format!(
                "ROS_SECURITY_ENABLE=true but {e}; ROS_SECURITY_STRATEGY is Permissive: running WITHOUT DDS security"
            ),
        }),
    }
}

/// `<ROS_SECURITY_KEYSTORE>/enclaves/<enclave>`, its files checked.
fn enclave_from_keystore(
    env: &impl Fn(&str) -> Option<String>,
    compiled: bool,
) -> Result<PathBuf, SecurityError> {
    if !compiled {
        return Err(SecurityError::NotBuilt);
    }
    let keystore = env("ROS_SECURITY_KEYSTORE")
        .filter(|k| !k.is_empty())
        .ok_or(SecurityError::NoKeystore)?;
    let enclave = env("ROS_SECURITY_ENCLAVE_OVERRIDE")
        .filter(|e| !e.is_empty())
        .unwrap_or_else(|| DEFAULT_ENCLAVE.to_string());
    let dir = enclave_dir(Path::new(&keystore), &enclave)?;
    if !dir.is_dir() {
        return Err(SecurityError::NoEnclave { enclave, dir });
    }
    check_enclave(&dir)?;
    Ok(dir)
}

/// `keystore/enclaves/a/b` for the enclave `/a/b`.
pub fn enclave_dir(keystore: &Path, enclave: &str) -> Result<PathBuf, SecurityError> {
    let rel = enclave
        .strip_prefix('/')
        .filter(|r| r.split('/').all(|c| c != ".." && c != "."))
        .ok_or_else(|| SecurityError::BadEnclaveName(enclave.to_string()))?;
    let mut dir = keystore.join("enclaves");
    for c in rel.split('/').filter(|c| !c.is_empty()) {
        dir.push(c);
    }
    Ok(dir)
}

/// Each of [`ENCLAVE_FILES`] present, readable and of its kind; the first that is not is named.
pub fn check_enclave(dir: &Path) -> Result<(), SecurityError> {
    if !dir.is_dir() {
        return Err(SecurityError::Missing {
            file: dir.to_path_buf(),
        });
    }
    for (name, kind) in ENCLAVE_FILES {
        let file = dir.join(name);
        if !file.exists() {
            return Err(SecurityError::Missing { file });
        }
        let bytes = std::fs::read(&file).map_err(|source| SecurityError::Unreadable {
            file: file.clone(),
            source,
        })?;
        if !kind.matches(&String::from_utf8_lossy(&bytes)) {
            return Err(SecurityError::Invalid {
                file,
                expected: kind.describe(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    /// A directory with the six files, each holding what its kind needs.
    fn fake_enclave(dir: &Path) {
        std::fs::create_dir_all(dir).unwrap();
        for (name, kind) in ENCLAVE_FILES {
            let text = match kind {
                Kind::Certificate => {
                    "-----BEGIN CERTIFICATE-----\nMII\n-----END CERTIFICATE-----\n"
                }
                Kind::PrivateKey => "-----BEGIN PRIVATE KEY-----\nMII\n-----END PRIVATE KEY-----\n",
                Kind::Signed => "MIME-Version: 1.0\nContent-Type: multipart/signed; x\n",
            };
            std::fs::write(dir.join(name), text).unwrap();
        }
    }

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flapwing-sec-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn off_unless_enable_is_exactly_true() {
        for v in [
            &[][..],
            &[("ROS_SECURITY_ENABLE", "1")],
            &[("ROS_SECURITY_ENABLE", "TRUE")],
        ] {
            assert_eq!(resolve(None, env(v), true).unwrap(), Security::Off);
        }
    }

    #[test]
    fn enclave_names_map_under_enclaves() {
        let k = Path::new("/ks");
        assert_eq!(
            enclave_dir(k, "/flapwing").unwrap(),
            k.join("enclaves/flapwing")
        );
        assert_eq!(
            enclave_dir(k, "/lab/wing").unwrap(),
            k.join("enclaves/lab/wing")
        );
        assert!(enclave_dir(k, "flapwing").is_err());
        assert!(enclave_dir(k, "/../etc").is_err());
    }

    #[test]
    fn keystore_default_and_override_enclaves() {
        let ks = tmp("ks");
        fake_enclave(&ks.join("enclaves/flapwing"));
        fake_enclave(&ks.join("enclaves/lab/other"));
        let k = ks.to_str().unwrap();
        let on = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", k),
        ];
        assert_eq!(
            resolve(None, env(&on), true).unwrap(),
            Security::Enclave(ks.join("enclaves/flapwing"))
        );
        let mut over = on.to_vec();
        over.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", "/lab/other"));
        assert_eq!(
            resolve(None, env(&over), true).unwrap(),
            Security::Enclave(ks.join("enclaves/lab/other"))
        );
        std::fs::remove_dir_all(&ks).unwrap();
    }

    #[test]
    fn enforce_refuses_and_names_the_missing_or_invalid_file() {
        let ks = tmp("enforce");
        let dir = ks.join("enclaves/flapwing");
        fake_enclave(&dir);
        let k = ks.to_str().unwrap();
        let vars = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", k),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ];
        std::fs::remove_file(dir.join("permissions.p7s")).unwrap();
        let e = resolve(None, env(&vars), true).unwrap_err();
        assert!(
            matches!(&e, SecurityError::Missing { file } if *file == dir.join("permissions.p7s")),
            "{e}"
        );
        assert!(e.to_string().contains("permissions.p7s"));
        std::fs::write(dir.join("permissions.p7s"), "MIME-Version: 1.0\n").unwrap();
        std::fs::write(dir.join("cert.pem"), "not a certificate").unwrap();
        let e = resolve(None, env(&vars), true).unwrap_err();
        assert!(
            matches!(&e, SecurityError::Invalid { file, .. } if *file == dir.join("cert.pem")),
            "{e}"
        );
        let mut other = vars.to_vec();
        other.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", "/nobody"));
        let e = resolve(None, env(&other), true).unwrap_err();
        assert!(matches!(e, SecurityError::NoEnclave { .. }), "{e}");
        let e = resolve(None, env(&vars[..1]), true);
        assert!(matches!(e, Ok(Security::Unsecured { .. })), "{e:?}");
        let enforce_no_ks = [vars[0], vars[2]];
        let e = resolve(None, env(&enforce_no_ks), true).unwrap_err();
        assert!(matches!(e, SecurityError::NoKeystore), "{e}");
        std::fs::remove_dir_all(&ks).unwrap();
    }

    #[test]
    fn permissive_runs_unsecured_with_a_warning() {
        let vars = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", "/no/such/keystore"),
            ("ROS_SECURITY_STRATEGY", "Permissive"),
        ];
        match resolve(None, env(&vars), true).unwrap() {
            Security::Unsecured { warning } => {
                assert!(
                    warning.contains("/no/such/keystore/enclaves/flapwing"),
                    "{warning}"
                );
                assert!(warning.contains("WITHOUT DDS security"), "{warning}");
            }
            s => panic!("{s:?}"),
        }
        // A build without the feature is the same case: Permissive warns, Enforce refuses.
        let on = [("ROS_SECURITY_ENABLE", "true")];
        assert!(matches!(
            resolve(None, env(&on), false).unwrap(),
            Security::Unsecured { .. }
        ));
        let enforce = [on[0], ("ROS_SECURITY_STRATEGY", "Enforce")];
        assert!(matches!(
            resolve(None, env(&enforce), false),
            Err(SecurityError::NotBuilt)
        ));
    }

    #[test]
    fn enclave_flag_always_enforces() {
        let dir = tmp("flag");
        let e = resolve(Some(&dir), env(&[]), true).unwrap_err();
        assert!(matches!(e, SecurityError::Missing { .. }), "{e}");
        fake_enclave(&dir);
        std::fs::write(dir.join("key.pem"), "-----BEGIN ENCRYPTED PRIVATE KEY-----").unwrap();
        let e = resolve(
            Some(&dir),
            env(&[("ROS_SECURITY_STRATEGY", "Permissive")]),
            true,
        )
        .unwrap_err();
        assert!(
            matches!(&e, SecurityError::Invalid { file, .. } if *file == dir.join("key.pem")),
            "{e}"
        );
        fake_enclave(&dir);
        assert_eq!(
            resolve(Some(&dir), env(&[]), true).unwrap(),
            Security::Enclave(dir.clone())
        );
        assert!(matches!(
            resolve(Some(&dir), env(&[]), false),
            Err(SecurityError::NotBuilt)
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
