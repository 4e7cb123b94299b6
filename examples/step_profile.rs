//! Prints the adaptive step sizes over one steady wingbeat of a case (diagnostics for the
//! solver's work): `cargo run --release --example step_profile -- K_THETA K_PSI [K_PHI M_MAX]`.

use flapwing::model::{Coefficients, WingModel, WingParameters};
use flapwing::solver::{Dopri5, Dopri5Options};

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let get = |i: usize, d: f64| a.get(i).copied().unwrap_or(d);
    let model = WingModel::new(WingParameters {
        coefficients: Coefficients {
            k_theta: get(0, 1410.0),
            k_psi: get(1, 8.0),
            k_phi: get(2, 33.92),
            m_max: get(3, 21.0),
        },
        ..Default::default()
    })
    .expect("valid coefficients");
    let opts = Dopri5Options {
        h_max: 0.05,
        ..Default::default()
    };
    let mut s = Dopri5::new_switched(&model, 0.0, model.rest_state(), opts);
    let mut rejected = 0;
    println!("t_hat,h,rejected_before,omega_x,omega_y,omega_z,phi_rate,switches");
    while s.t() < 31.0 {
        s.step_switched(&model, 31.0).unwrap();
        let st = s.stats();
        if s.t() > 30.0 {
            let y = s.y();
            println!(
                "{:.6},{:.3e},{},{:.3},{:.3},{:.3},{:.3},{}",
                s.t(),
                s.t() - s.t_prev(),
                st.rejected - rejected,
                y[3],
                y[4],
                y[5],
                WingModel::stroke_rate(y),
                st.switches
            );
        }
        rejected = st.rejected;
    }
}
