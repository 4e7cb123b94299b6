//! The scene of the wing at one sample: three entities, each replacing its predecessor of the
//! same id, so that every message is the whole scene (a viewer that seeks, or joins late, needs
//! only the last one):
//! - `planform`: the planform as triangles in the wing frame (follows `/tf`);
//! - `force`: F_aero (2.32) as an arrow from the centre of pressure of the translational force
//!   ([`geometry::centre_of_pressure`]), in the wing frame, a force of one wing's share of the
//!   weight (m g / 2) drawn half a wing length long;
//! - `tip_path`: the wing tip over the last completed wingbeat, in the body frame: a line strip
//!   through the tip at every sample the caller gives ([`WingScene::set_tip_path`]).

use super::geometry::{self, PLANFORM_STRIPS};
use crate::model::WingParameters;
use crate::model::kinematics::EulerAngles;
use crate::msgs::convert::Frames;
use crate::msgs::scene as fm;
use crate::msgs::{Point, Pose, Quaternion, Time};
use crate::realtime::Sample;
use nalgebra::{UnitQuaternion, Vector3};

const PLANFORM_COLOR: fm::Color = fm::Color {
    r: 0.2,
    g: 0.5,
    b: 0.9,
    a: 0.6,
};
const FORCE_COLOR: fm::Color = fm::Color {
    r: 0.9,
    g: 0.2,
    b: 0.15,
    a: 1.0,
};
const PATH_COLOR: fm::Color = fm::Color {
    r: 1.0,
    g: 0.6,
    b: 0.0,
    a: 1.0,
};

fn point(v: &Vector3<f64>) -> Point {
    Point {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// The orientation that turns +x onto `dir` (the arrow's axis).
fn along(dir: &Vector3<f64>) -> Quaternion {
    let q = UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    });
    let c = q.quaternion().coords;
    Quaternion {
        x: c[0],
        y: c[1],
        z: c[2],
        w: c[3],
    }
}

/// Builds the scene; holds what changes slowly (planform, scale, the last wingbeat's path).
#[derive(Debug, Clone)]
pub struct WingScene {
    frames: Frames,
    wing_length: f64,
    /// Arrow length per newton, m/N.
    force_scale: f64,
    mesh: Vec<Point>,
    path: Vec<Point>,
}

impl WingScene {
    pub fn new(p: &WingParameters, frames: Frames) -> Self {
        let mut s = Self {
            frames,
            wing_length: 0.0,
            force_scale: 0.0,
            mesh: Vec::new(),
            path: Vec::new(),
        };
        s.set_parameters(p);
        s
    }

    /// The morphology or insect data changed: a new planform and force scale.
    pub fn set_parameters(&mut self, p: &WingParameters) {
        self.wing_length = p.morphology.wing_length;
        let half_weight = 0.5 * p.insect.insect_mass * p.insect.gravity;
        self.force_scale = if half_weight > 0.0 {
            0.5 * self.wing_length / half_weight
        } else {
            0.0
        };
        self.mesh = geometry::planform_mesh(p, PLANFORM_STRIPS)
            .iter()
            .map(point)
            .collect();
    }

    /// Arrow length per newton (m/N): half a wing length for m g / 2.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// The tip path: the tip at each of these angles (the samples of one wingbeat, in order).
    pub fn set_tip_path(&mut self, angles: impl IntoIterator<Item = EulerAngles>) {
        self.path.clear();
        self.path.extend(
            angles
                .into_iter()
                .map(|a| point(&geometry::tip(self.wing_length, &a))),
        );
    }

    /// The tip path from the three angle series of one wingbeat (φ, θ, ψ, equal lengths).
    pub fn set_tip_path_from_series(&mut self, q: [&[f64]; 3]) {
        let n = q.iter().map(|s| s.len()).min().unwrap_or(0);
        self.set_tip_path((0..n).map(|i| EulerAngles {
            phi: q[0][i],
            theta: q[1][i],
            psi: q[2][i],
        }));
    }

    pub fn tip_path(&self) -> &[Point] {
        &self.path
    }

    /// The scene at sample `s`, stamped `stamp_ns`.
    pub fn update(&self, s: &Sample, stamp_ns: i64) -> fm::SceneUpdate {
        let stamp = Time::from_nanos(stamp_ns);
        let entity = |id: &str, frame: &str| fm::SceneEntity {
            timestamp: stamp,
            frame_id: frame.to_owned(),
            id: id.to_owned(),
            frame_locked: true,
            ..Default::default()
        };
        let planform = fm::SceneEntity {
            triangles: vec![fm::TriangleListPrimitive {
                pose: Pose::default(),
                points: self.mesh.clone(),
                color: PLANFORM_COLOR,
                ..Default::default()
            }],
            ..entity("planform", &self.frames.wing)
        };
        let f = s.outputs.aero.force();
        let cop = geometry::centre_of_pressure(&s.outputs.aero).unwrap_or_else(Vector3::zeros);
        let length = f.norm() * self.force_scale;
        let r = self.wing_length;
        let kv = |k: &str, v: f64| fm::KeyValuePair {
            key: k.to_owned(),
            value: format!("{v:e}"),
        };
        let force = fm::SceneEntity {
            metadata: vec![
                kv("force_N", f.norm()),
                kv("cop_span_m", cop.y),
                kv("cop_chord_m", cop.z),
                kv("scale_m_per_N", self.force_scale),
            ],
            arrows: if length > 0.0 && length.is_finite() {
                vec![fm::ArrowPrimitive {
                    pose: Pose {
                        position: point(&cop),
                        orientation: along(&f),
                    },
                    shaft_length: 0.8 * length,
                    shaft_diameter: r / 60.0,
                    head_length: 0.2 * length,
                    head_diameter: r / 25.0,
                    color: FORCE_COLOR,
                }]
            } else {
                Vec::new()
            },
            ..entity("force", &self.frames.wing)
        };
        let tip_path = fm::SceneEntity {
            lines: vec![fm::LinePrimitive {
                line_type: fm::LinePrimitive::LINE_STRIP,
                pose: Pose::default(),
                thickness: r / 80.0,
                scale_invariant: false,
                points: self.path.clone(),
                color: PATH_COLOR,
                ..Default::default()
            }],
            ..entity("tip_path", &self.frames.body)
        };
        fm::SceneUpdate {
            deletions: Vec::new(),
            entities: vec![planform, force, tip_path],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::WingModel;
    use crate::realtime::{Engine, EngineConfig, StepEvent};

    #[test]
    fn scene_of_a_running_wing() {
        let p = WingParameters::default();
        let model = WingModel::new(p).expect("model");
        let mut engine = Engine::new(model, EngineConfig::default());
        let mut scene = WingScene::new(&p, Frames::new("flapwing"));
        let mut angles = Vec::new();
        let mut last = None;
        let mut beats = 0;
        for _ in 0..30 * 120 {
            let ev = engine.step();
            let s = engine.sample();
            angles.push(s.outputs.angles);
            if let StepEvent::Wingbeat(_) = ev {
                beats += 1;
                scene.set_tip_path(angles.drain(..));
            }
            last = Some(s);
        }
        assert!(beats > 20);
        let s = last.expect("steps");
        let u = scene.update(&s, 5_000_000_000);
        assert_eq!(u.entities.len(), 3);
        let ids: Vec<&str> = u.entities.iter().map(|e| e.id.as_str()).collect();
        assert_eq!(ids, ["planform", "force", "tip_path"]);
        assert_eq!(u.entities[0].frame_id, "flapwing/wing");
        assert_eq!(u.entities[2].frame_id, "flapwing/body");
        assert_eq!(u.entities[0].triangles[0].points.len(), 6 * PLANFORM_STRIPS);
        // The arrow: as long as the force says, pointing along it (+x of its pose).
        let arrow = &u.entities[1].arrows[0];
        let f = s.outputs.aero.force();
        let len = arrow.shaft_length + arrow.head_length;
        assert!((len - f.norm() * scene.force_scale()).abs() <= 1e-12 * len);
        let o = &arrow.pose.orientation;
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z));
        assert!((q * Vector3::x() - f.normalize()).norm() < 1e-9);
        // The path: one wingbeat of tip positions on the sphere of radius R, a closed loop
        // (the state is periodic at R3), spanning the stroke amplitude.
        let path = &u.entities[2].lines[0].points;
        let r = p.morphology.wing_length;
        assert!(path.len() >= 100, "{}", path.len());
        for q in path {
            assert!(((q.x * q.x + q.y * q.y + q.z * q.z).sqrt() - r).abs() < 1e-12);
        }
        let (a, b) = (path[0], path[path.len() - 1]);
        let gap = ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt();
        assert!(gap < 0.1 * r, "gap {gap}");
        let xs: Vec<f64> = path.iter().map(|q| q.x).collect();
        let span = xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min);
        assert!(span > 1.5 * r, "stroke span {span}");
    }
}
