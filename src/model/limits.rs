//! The valid range of every physical parameter and step count, with where the bounds come from
//! (docs/model.md §17). The ranges admit every real flapping wing from the fruit fly (the
//! thesis's wing, Weis-Fogh 1973) to hummingbird-scale robots and the hummingbirds they copy, and
//! no further:
//! - the fruit fly: R = 3 mm, 240 Hz, 2 mg (thesis Table 2.1 and §3); Ellington (1984),
//!   *The aerodynamics of hovering insect flight II. Morphological parameters*, Phil. Trans. R.
//!   Soc. B 305: r̂₁ of insect wings 0.4 to 0.6, aspect ratios 2R/c̄ of about 5 to 11;
//! - the fastest wings: mosquitoes, up to about 800 Hz, and ceratopogonid midges, about 1000 Hz, the
//!   insect record (Sotavalta 1947; Dudley 2000, *The Biomechanics of Insect Flight*);
//! - the RoboBee: wing about 15 mm at 120 to 170 Hz, 80 mg (Whitney & Wood 2010, J. Fluid Mech.
//!   660; Ma et al. 2013, Science 340);
//! - hummingbird-scale robots: Purdue's, wing about 7 cm, 34 Hz, 12 g (Tu et al. 2020, IEEE
//!   T-RO 36), AeroVironment's Nano Hummingbird, 19 g (Keennon et al. 2012, AIAA 2012-0588); the
//!   giant hummingbird, wing about 13 cm, about 15 Hz, 20 g, is the largest they copy;
//! - Sane (2003), *The aerodynamics of insect flight*, J. Exp. Biol. 206: the quasi-steady model
//!   this thesis uses holds from Re ~ 100 (a fruit fly) up; below a wing of about 1 mm the
//!   Reynolds number falls towards 10 and the wings become bristled.
//!
//! Each bound is the extreme real case it names, with a margin of up to about two, rounded.

use crate::readable::Readable;

/// The valid range of one real-valued parameter: name, bounds (inclusive), unit, what it is
/// and why the bounds are where they are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// The parameter's name (parameter-file key and ROS parameter).
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    /// SI unit ("" for the non-dimensional ones).
    pub unit: &'static str,
    /// One line: what the parameter is.
    pub what: &'static str,
    /// Why the bounds are where they are (the cases they come from).
    pub why: &'static str,
}

impl Limit {
    /// True for a number inside the bounds (never for NaN).
    pub fn contains(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }

    /// "[10, 1000] Hz".
    pub fn range_text(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("[{}, {}]{unit}", Readable(self.min), Readable(self.max))
    }

    /// The value with its unit, readably.
    pub fn value_text(&self, value: f64) -> String {
        if self.unit.is_empty() || !value.is_finite() {
            Readable(value).to_string()
        } else {
            format!("{} {}", Readable(value), self.unit)
        }
    }

    /// One line for a parameter descriptor: what it is, its range and why.
    pub fn description(&self) -> String {
        format!("{}; valid {}: {}", self.what, self.range_text(), self.why)
    }
}

/// The valid range of a count (steps, samples, wingbeats).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CountLimit {
    pub name: &'static str,
    pub min: u64,
    pub max: u64,
    pub why: &'static str,
}

impl CountLimit {
    pub fn contains(&self, value: u64) -> bool {
        (self.min..=self.max).contains(&value)
    }
}

const fn limit(
    name: &'static str,
    min: f64,
    max: f64,
    unit: &'static str,
    what: &'static str,
    why: &'static str,
) -> Limit {
    Limit {
        name,
        min,
        max,
        unit,
        what,
        why,
    }
}

pub const FLAP_FREQUENCY: Limit = limit(
    "flap_frequency",
    10.0,
    1000.0,
    "Hz",
    "drive (flapping) frequency f",
    "from below the giant hummingbird's 15 Hz and hummingbird-scale robots' 30 to 40 Hz to \
     mosquitoes and midges, about 1000 Hz, the fastest wings recorded",
);

pub const INSECT_MASS: Limit = limit(
    "insect_mass",
    1e-7,
    0.05,
    "kg",
    "body mass m that the two wings carry",
    "from 0.1 mg, below the smallest fruit flies, to 50 g, over the 19 g Nano Hummingbird and \
     the 20 g giant hummingbird",
);

pub const GRAVITY: Limit = limit(
    "gravity",
    0.0,
    10.0,
    "m/s²",
    "gravitational acceleration g",
    "0 switches gravity off (a physics check); Earth's surface gravity is at most 9.83 m/s²",
);

pub const WING_LENGTH: Limit = limit(
    "wing_length",
    1e-3,
    0.15,
    "m",
    "wing length R, root to tip",
    "from 1 mm, below the fruit fly's 2 to 3 mm (smaller wings fly at Re ~ 10, outside the \
     quasi-steady model), to 15 cm, over the 13 cm of the giant hummingbird",
);

/// The aspect ratio 2R/c̄ (thesis Table 2.1: 6.19), checked on the pair.
pub const ASPECT_RATIO: Limit = limit(
    "aspect_ratio",
    2.0,
    20.0,
    "",
    "aspect ratio 2R/c̄ of the wing pair",
    "insect wings 5 to 11 (Ellington 1984), butterflies about 3, hummingbirds and their robots \
     7 to 9, dragonflies about 10",
);

pub const MEAN_CHORD: Limit = limit(
    "mean_chord",
    1e-4,
    0.15,
    "m",
    "mean chord c̄",
    "what the aspect ratio's range [2, 20] allows at the ends of the wing length's range \
     [1 mm, 15 cm]; the pair is checked by the aspect ratio",
);

pub const WING_THICKNESS: Limit = limit(
    "wing_thickness",
    1e-7,
    1e-3,
    "m",
    "wing thickness h of the uniform plate (its mass is ρ_w h c̄ R)",
    "from 0.1 µm, below the fruit fly's 0.45 µm membrane, to 1 mm, several times a \
     hummingbird's wing taken as one uniform plate (0.1 to 0.3 mm); at most a tenth of c̄",
);

pub const WING_DENSITY: Limit = limit(
    "wing_density",
    100.0,
    3000.0,
    "kg/m³",
    "density ρ_w of the wing's material",
    "from foams and balsa (100 to 200) through cuticle (1200, the thesis), polyester (1400) \
     and carbon-fibre composite (1600) to aluminium (2700)",
);

pub const R1_HAT: Limit = limit(
    "r1_hat",
    0.4,
    0.65,
    "",
    "r̂₁, first moment of wing area over R (printed-r1 chord)",
    "insect wings 0.4 to 0.6 (Ellington 1984); below 0.4 eqs. 2.18, 2.22-2.23 give p < 1, a \
     chord infinite at the root",
);

pub const COM_SPAN: Limit = limit(
    "com_span",
    0.0,
    0.15,
    "m",
    "span-wise distance r_com of the wing's centre of mass from the root (eq. 2.68)",
    "on the wing: at most wing_length (whose range ends at 15 cm)",
);

pub const COM_CHORD: Limit = limit(
    "com_chord",
    0.0,
    0.15,
    "m",
    "chord-wise distance c_com of the wing's centre of mass behind the leading edge (eq. 2.68)",
    "on the wing: at most mean_chord (whose range ends at 15 cm)",
);

pub const INERTIA_XX: Limit = limit(
    "inertia_xx",
    1e-18,
    1e-4,
    "kg m²",
    "I_xx of the wing about its root, wing frame (normal to the plate)",
    "from a 1 mm wing (about 3e-17 kg m², the fruit fly's scaled by R^5) to a giant \
     hummingbird's (about 1e-5 kg m²), with margins",
);

pub const INERTIA_YY: Limit = limit(
    "inertia_yy",
    1e-20,
    1e-4,
    "kg m²",
    "I_yy of the wing about its root, wing frame (span-wise axis)",
    "as I_xx, and down to I_xx / 100 for a slender wing (I_yy / I_zz ~ 1 / AR²)",
);

pub const INERTIA_ZZ: Limit = limit(
    "inertia_zz",
    1e-18,
    1e-4,
    "kg m²",
    "I_zz of the wing about its root, wing frame (chord-wise axis)",
    "as I_xx, which it nearly equals",
);

pub const INERTIA_YZ: Limit = limit(
    "inertia_yz",
    0.0,
    5e-5,
    "kg m²",
    "I_yz product of inertia, wing frame (>= 0: the chord lies at z < 0)",
    "up to half the top of I_xx, the most a positive definite tensor of that size allows \
     (I_yz < √(I_yy I_zz) <= (I_yy + I_zz) / 2)",
);

/// Thin-plate consistency of the inertia tensor: I_xx = I_yy + I_zz within this share (the
/// triangle inequality of the principal moments, at its limit for a plate). Table 2.1's own
/// tensor is 4.6 % over (docs/model.md §1).
pub const THIN_PLATE_TOLERANCE: f64 = 0.05;

/// A plate is thin when h ≤ c̄ times this.
pub const THIN_PLATE_THICKNESS: f64 = 0.1;

pub const AIR_DENSITY: Limit = limit(
    "air_density",
    0.3,
    1.6,
    "kg/m³",
    "air density ρ",
    "from below the air at 9000 m (0.47), where bumblebees still hover (Dillon & Dudley 2014), \
     to above cold sea-level air (1.45 at -30 °C)",
);

pub const ROTATIONAL_DAMPING_COEFFICIENT: Limit = limit(
    "rotational_damping_coefficient",
    0.0,
    10.0,
    "",
    "C_rd of the rotational damping moment (eq. 2.61)",
    "the published values are 2 (Andersen et al. 2005, a flat plate) and 5 (Whitney & Wood \
     2010, the thesis); 0 switches it off",
);

pub const ROTATION_AXIS_POSITION: Limit = limit(
    "rotation_axis_position",
    0.0,
    1.0,
    "",
    "ẑ₀, the rotation axis behind the leading edge over the chord (eq. 2.58)",
    "on the chord, from the leading (0) to the trailing edge (1), the span Sane & Dickinson \
     (2002) measured",
);

pub const SWITCH_WIDTH: Limit = limit(
    "switch_width",
    0.0,
    0.05,
    "",
    "δ, width of the regularised lift switch at ω_z = 0 (docs/model.md §7)",
    "0 is the exact switch; 0.05 smooths about ±3° of the angle of attack (R3's L moves by \
     1e-6 up to 0.03)",
);

/// Every real-valued range, in parameter-file order; the last, the aspect ratio, is checked on
/// a pair of parameters.
pub const ALL: [&Limit; 19] = [
    &FLAP_FREQUENCY,
    &INSECT_MASS,
    &GRAVITY,
    &WING_LENGTH,
    &MEAN_CHORD,
    &WING_THICKNESS,
    &WING_DENSITY,
    &R1_HAT,
    &COM_SPAN,
    &COM_CHORD,
    &INERTIA_XX,
    &INERTIA_YY,
    &INERTIA_ZZ,
    &INERTIA_YZ,
    &AIR_DENSITY,
    &ROTATIONAL_DAMPING_COEFFICIENT,
    &ROTATION_AXIS_POSITION,
    &SWITCH_WIDTH,
    &ASPECT_RATIO,
];

/// The range of parameter `name`, if it has one here.
pub fn of(name: &str) -> Option<&'static Limit> {
    ALL.iter().copied().find(|l| l.name == name)
}

/// Fixed steps per wingbeat of the real-time engine.
pub const STEPS_PER_BEAT: CountLimit = CountLimit {
    name: "steps_per_beat",
    min: 16,
    max: 20_000,
    why: "at least 16, so that a wingbeat's samples determine its Fourier fit to the third \
          harmonic (7 unknowns) twice over; at most 20000, far past convergence (120 gives L \
          and PL within 1e-4, the tests' reference is 1600)",
};

/// Uniform samples per wingbeat kept by the offline protocol.
pub const SAMPLES_PER_BEAT: CountLimit = CountLimit {
    name: "samples_per_beat",
    min: 16,
    max: 65_536,
    why: "at least 16 for the Fourier fit; at most 65536, past the 16384 the accuracy checks use",
};

/// Wingbeats an offline run simulates.
pub const BEATS: CountLimit = CountLimit {
    name: "beats",
    min: 1,
    max: 100_000,
    why: "the thesis runs 40; 100000 is minutes of computing per case",
};

/// The adaptive solver's step budget for one run.
pub const MAX_STEPS: CountLimit = CountLimit {
    name: "max_steps",
    min: 1,
    max: 1_000_000_000,
    why: "a regular case takes about 10^4 steps and the default budget is 400000; 10^9 is \
          hours of computing",
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::WingParameters;

    #[test]
    fn every_range_is_ordered_and_named_once() {
        for (i, l) in ALL.iter().enumerate() {
            assert!(l.min < l.max, "{}", l.name);
            assert!(l.min >= 0.0, "{}", l.name);
            assert!(!l.what.is_empty() && !l.why.is_empty(), "{}", l.name);
            assert!(ALL[..i].iter().all(|o| o.name != l.name), "{}", l.name);
            assert_eq!(of(l.name), Some(*l));
        }
        for c in [STEPS_PER_BEAT, SAMPLES_PER_BEAT, BEATS, MAX_STEPS] {
            assert!(
                c.min < c.max && c.contains(c.min) && !c.contains(c.max + 1),
                "{}",
                c.name
            );
        }
    }

    #[test]
    fn the_thesis_wing_is_inside_every_range() {
        let p = WingParameters::default();
        let m = &p.morphology;
        let i = &p.table_inertia;
        for (l, v) in [
            (&FLAP_FREQUENCY, p.insect.flap_frequency),
            (&INSECT_MASS, p.insect.insect_mass),
            (&GRAVITY, p.insect.gravity),
            (&WING_LENGTH, m.wing_length),
            (&MEAN_CHORD, m.mean_chord),
            (&WING_THICKNESS, m.wing_thickness),
            (&WING_DENSITY, m.wing_density),
            (&R1_HAT, m.r1_hat),
            (&INERTIA_XX, i.ixx),
            (&INERTIA_YY, i.iyy),
            (&INERTIA_ZZ, i.izz),
            (&AIR_DENSITY, p.aero.air_density),
            (&ASPECT_RATIO, m.aspect_ratio()),
        ] {
            assert!(l.contains(v), "{}: {v}", l.name);
        }
    }

    #[test]
    fn texts_are_readable() {
        assert_eq!(FLAP_FREQUENCY.range_text(), "[10, 1000] Hz");
        assert_eq!(INERTIA_XX.range_text(), "[1e-18, 0.0001] kg m²");
        assert_eq!(R1_HAT.range_text(), "[0.4, 0.65]");
        assert_eq!(FLAP_FREQUENCY.value_text(1e9), "1e9 Hz");
        assert_eq!(FLAP_FREQUENCY.value_text(f64::NAN), "NaN");
        assert!(
            FLAP_FREQUENCY
                .description()
                .starts_with("drive (flapping) frequency f; valid [10, 1000] Hz: ")
        );
    }
}
