//! Helpers shared by the integration tests: running the `flapwing` binary, and the thesis cases.
#![allow(dead_code)]

pub mod definitions;
pub mod hummingbird;
pub mod scratch;

use std::process::{Command, Output};

/// Runs `flapwing ARGS` from the repository root.
pub fn flapwing(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flapwing"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run flapwing")
}

/// Exit code 2, nothing on stdout, and a message on stderr that contains every `needle`.
pub fn assert_rejected(out: &Output, needles: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines().any(|l| !l.trim().is_empty()),
        "no error message"
    );
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
    assert!(out.stdout.is_empty(), "nothing on stdout on error");
}

/// Case R3 of Table 3.1.
pub fn r3() -> flapwing::model::Coefficients {
    flapwing::model::Coefficients {
        k_phi: 33.92,
        k_theta: 1410.0,
        k_psi: 8.0,
        m_max: 21.0,
    }
}

/// Case B3 of Table 4.3.
pub fn b3() -> flapwing::model::Coefficients {
    flapwing::model::Coefficients {
        k_phi: 120.24,
        k_theta: 1388.6,
        k_psi: 11.31,
        m_max: 21.0,
    }
}

/// Case R4 of Table 3.1.
pub fn r4() -> flapwing::model::Coefficients {
    flapwing::model::Coefficients {
        k_phi: 33.92,
        k_theta: 1800.0,
        k_psi: 4.0,
        m_max: 21.0,
    }
}

/// Case A3 of Table 4.2 (category A: k̂θ at Table 4.1's upper bound).
pub fn a3() -> flapwing::model::Coefficients {
    flapwing::model::Coefficients {
        k_phi: 113.68,
        k_theta: 50000.0,
        k_psi: 21.5,
        m_max: 21.0,
    }
}

/// The hardest point of Table 4.1's box for the fixed step among those measured
/// (`examples/engine_accuracy.rs`): a weak rotation spring with a stiff deviation spring.
pub fn box_corner() -> flapwing::model::Coefficients {
    flapwing::model::Coefficients {
        k_phi: 150.0,
        k_theta: 5000.0,
        k_psi: 5.0,
        m_max: 21.0,
    }
}

/// The default wing with coefficients `c`.
pub fn model(c: flapwing::model::Coefficients) -> flapwing::model::WingModel {
    flapwing::model::WingModel::new(flapwing::model::WingParameters {
        coefficients: c,
        ..Default::default()
    })
    .expect("model")
}
