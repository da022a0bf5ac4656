//! The preview's camera: it orbits a target point at a distance, looking at it; perspective or
//! orthographic. Yaw 0 looks down −z (VRML's default view), yaw 90° from +x, pitch 90° from above.

use crate::scene::bounds::Bounds;
use crate::scene::math::Vec3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// The angle seen across the smaller side of the picture (VRML's fieldOfView), in radians.
    Perspective { fov: f64 },
    /// The world height seen across the smaller side of the picture, in metres.
    Orthographic { height: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    /// Turn about +y, radians: 0 looks from +z, π/2 from +x.
    pub yaw: f64,
    /// Height of the eye above the target, as an angle: π/2 looks straight down.
    pub pitch: f64,
    pub distance: f64,
    pub projection: Projection,
}

/// The named views of the CLI and the TUI's keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    Front,
    Side,
    Top,
}

/// The closest a point may come to the eye and still be drawn (metres).
pub const NEAR: f64 = 0.01;

/// A point as seen by the camera: pixel coordinates (x right, y down) and its distance along the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    pub x: f32,
    pub y: f32,
    pub depth: f64,
}

impl Default for Camera {
    fn default() -> Camera {
        Camera {
            target: Vec3::new(0.0, 1.0, 0.0),
            yaw: 0.0,
            pitch: 0.0,
            distance: 5.0,
            projection: Projection::Perspective { fov: std::f64::consts::FRAC_PI_4 },
        }
    }
}

impl Camera {
    /// A preset's angles, keeping the target, distance and projection.
    pub fn preset(mut self, p: Preset) -> Camera {
        (self.yaw, self.pitch) = match p {
            Preset::Front => (0.0, 0.0),
            Preset::Side => (std::f64::consts::FRAC_PI_2, 0.0),
            Preset::Top => (0.0, std::f64::consts::FRAC_PI_2),
        };
        self
    }

    /// Turns the eye about the target; the pitch stops at straight above and straight below.
    pub fn orbit(&mut self, dyaw: f64, dpitch: f64) {
        self.yaw = (self.yaw + dyaw).rem_euclid(std::f64::consts::TAU);
        self.pitch = (self.pitch + dpitch).clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    }

    /// Moves the target (and the eye with it) across the view, by fractions of what the view spans.
    pub fn pan(&mut self, right: f64, up: f64) {
        let (r, u, _) = self.axes();
        let span = self.span();
        self.target += r * (right * span) + u * (up * span);
    }

    /// Closer by `factor` (above 1 zooms in).
    pub fn zoom(&mut self, factor: f64) {
        let f = factor.max(1e-6);
        match &mut self.projection {
            Projection::Perspective { .. } => self.distance = (self.distance / f).max(NEAR * 2.0),
            Projection::Orthographic { height } => *height = (*height / f).max(1e-4),
        }
    }

    /// Aims at the box and comes as close as lets all of it be seen, from the present direction.
    pub fn fit(&mut self, b: &Bounds) {
        self.target = b.center();
        // The bounding sphere, with a margin, fills the smaller side of the picture.
        let radius = (b.size().norm() / 2.0).max(0.05) * 1.1;
        match &mut self.projection {
            Projection::Perspective { fov } => self.distance = radius / (*fov / 2.0).sin(),
            Projection::Orthographic { height } => {
                *height = 2.0 * radius;
                self.distance = radius * 3.0;
            }
        }
    }

    /// The world size across the smaller side of the picture at the target's distance.
    fn span(&self) -> f64 {
        match self.projection {
            Projection::Perspective { fov } => 2.0 * self.distance * (fov / 2.0).tan(),
            Projection::Orthographic { height } => height,
        }
    }

    pub fn eye(&self) -> Vec3 {
        let (_, _, f) = self.axes();
        self.target - f * self.distance
    }

    /// Right, up and forward (toward the target), in the world.
    pub fn axes(&self) -> (Vec3, Vec3, Vec3) {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let forward = -Vec3::new(cp * sy, sp, cp * cy);
        // Right depends on the yaw only, so that looking straight down is still oriented.
        let right = Vec3::new(cy, 0.0, -sy);
        (right, right.cross(&forward), forward)
    }

    /// A world point in camera coordinates: right, up, and depth along the view.
    pub fn to_view(&self, p: Vec3) -> Vec3 {
        let (r, u, f) = self.axes();
        let d = p - self.eye();
        Vec3::new(d.dot(&r), d.dot(&u), d.dot(&f))
    }

    /// The projector onto a `width` × `height` picture.
    pub fn projector(&self, width: u32, height: u32) -> Projector {
        let (r, u, f) = self.axes();
        let half = width.min(height).max(1) as f64 / 2.0;
        let (perspective, scale) = match self.projection {
            Projection::Perspective { fov } => (true, half / (fov / 2.0).tan()),
            Projection::Orthographic { height: h } => (false, half / (h / 2.0).max(1e-9)),
        };
        Projector { eye: self.eye(), r, u, f, cx: width as f64 / 2.0, cy: height as f64 / 2.0, perspective, scale }
    }

    /// The VRML Viewpoint that shows what this camera shows (perspective): position, orientation and
    /// fieldOfView, for a browser to render the same picture.
    pub fn viewpoint(&self) -> ([f64; 3], [f64; 4], f64) {
        let (r, u, f) = self.axes();
        let m = nalgebra::Matrix3::from_columns(&[r, u, -f]);
        let q = nalgebra::UnitQuaternion::from_matrix(&m);
        let (axis, angle) = q.axis_angle().map(|(a, t)| (a.into_inner(), t)).unwrap_or((Vec3::z(), 0.0));
        let fov = match self.projection {
            Projection::Perspective { fov } => fov,
            Projection::Orthographic { .. } => std::f64::consts::FRAC_PI_4,
        };
        let e = self.eye();
        ([e.x, e.y, e.z], [axis.x, axis.y, axis.z, angle], fov)
    }
}

/// A camera made ready for projecting many points onto one picture.
#[derive(Debug, Clone, Copy)]
pub struct Projector {
    eye: Vec3,
    r: Vec3,
    u: Vec3,
    f: Vec3,
    cx: f64,
    cy: f64,
    perspective: bool,
    scale: f64,
}

impl Projector {
    pub fn view(&self, p: Vec3) -> Vec3 {
        let d = p - self.eye;
        Vec3::new(d.dot(&self.r), d.dot(&self.u), d.dot(&self.f))
    }

    /// A point in camera coordinates onto the picture (`None` behind the near plane in perspective).
    pub fn screen(&self, v: Vec3) -> Option<Projected> {
        let k = if self.perspective {
            if v.z < NEAR {
                return None;
            }
            self.scale / v.z
        } else {
            self.scale
        };
        Some(Projected { x: (self.cx + v.x * k) as f32, y: (self.cy - v.y * k) as f32, depth: v.z })
    }

    pub fn project(&self, p: Vec3) -> Option<Projected> {
        self.screen(self.view(p))
    }

    /// A segment onto the picture, cut where it passes behind the near plane.
    pub fn segment(&self, a: Vec3, b: Vec3) -> Option<(Projected, Projected)> {
        let (mut va, mut vb) = (self.view(a), self.view(b));
        if self.perspective {
            if va.z < NEAR && vb.z < NEAR {
                return None;
            }
            if va.z < NEAR || vb.z < NEAR {
                let t = (NEAR - va.z) / (vb.z - va.z);
                let mut cut = va + (vb - va) * t;
                // Exactly on the plane, not a rounding error behind it.
                cut.z = NEAR;
                if va.z < NEAR {
                    va = cut;
                } else {
                    vb = cut;
                }
            }
        }
        Some((self.screen(va)?, self.screen(vb)?))
    }
}

/// `front`, `side`, `top`, or `orbit:YAW,PITCH` in degrees.
pub fn parse_view(s: &str) -> Result<(f64, f64), String> {
    let deg = std::f64::consts::PI / 180.0;
    match s {
        "front" => Ok((0.0, 0.0)),
        "side" => Ok((90.0 * deg, 0.0)),
        "top" => Ok((0.0, 90.0 * deg)),
        _ => {
            let angles = s
                .strip_prefix("orbit:")
                .ok_or_else(|| format!("unknown camera {s}: expected front, side, top or orbit:YAW,PITCH (degrees)"))?;
            let (y, p) = angles.split_once(',').ok_or_else(|| format!("orbit:{angles}: expected orbit:YAW,PITCH"))?;
            let num = |t: &str| {
                t.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| format!("orbit:{angles}: {t} is not a number"))
            };
            Ok((num(y)? * deg, num(p)?.clamp(-90.0, 90.0) * deg))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-3
    }

    #[test]
    fn the_target_is_in_the_middle_and_up_is_up() {
        for (yaw, pitch) in [(0.0, 0.0), (1.0, 0.3), (2.5, -0.7), (0.0, std::f64::consts::FRAC_PI_2)] {
            let c = Camera { yaw, pitch, ..Camera::default() };
            let p = c.projector(200, 100);
            let t = p.project(c.target).unwrap();
            assert!(close(t.x, 100.0) && close(t.y, 50.0), "{t:?}");
            assert!((t.depth - c.distance).abs() < 1e-9);
            if pitch.abs() < 1.0 {
                let above = p.project(c.target + Vec3::new(0.0, 0.5, 0.0)).unwrap();
                assert!(above.y < t.y, "up is drawn up");
            }
        }
    }

    #[test]
    fn presets_look_along_the_axes() {
        let c = Camera::default();
        let (_, _, f) = c.preset(Preset::Front).axes();
        assert!((f - Vec3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        let (_, _, f) = c.preset(Preset::Side).axes();
        assert!((f - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-12);
        let (r, _, f) = c.preset(Preset::Top).axes();
        assert!((f - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        assert!((r - Vec3::x()).norm() < 1e-12);
        // From the front, +x is to the right.
        let p = c.projector(100, 100);
        assert!(p.project(c.target + Vec3::x()).unwrap().x > 50.0);
    }

    #[test]
    fn fit_shows_the_whole_box() {
        let b = Bounds { min: Vec3::new(-3.0, 0.0, -1.0), max: Vec3::new(5.0, 2.0, 1.0) };
        for projection in [Projection::Perspective { fov: 0.8 }, Projection::Orthographic { height: 1.0 }] {
            let mut c = Camera { projection, yaw: 0.4, pitch: 0.3, ..Camera::default() };
            c.fit(&b);
            let p = c.projector(320, 240);
            for k in 0..8 {
                let corner = Vec3::new(
                    if k & 1 == 0 { b.min.x } else { b.max.x },
                    if k & 2 == 0 { b.min.y } else { b.max.y },
                    if k & 4 == 0 { b.min.z } else { b.max.z },
                );
                let s = p.project(corner).unwrap();
                assert!((0.0..320.0).contains(&s.x) && (0.0..240.0).contains(&s.y), "{s:?}");
            }
        }
    }

    #[test]
    fn zoom_pan_and_orbit_move_the_view() {
        let mut c = Camera::default();
        let d = c.distance;
        c.zoom(2.0);
        assert!((c.distance - d / 2.0).abs() < 1e-12);
        let t = c.target;
        c.pan(0.5, 0.0);
        assert!(c.target.x > t.x && (c.target.y - t.y).abs() < 1e-12);
        c.orbit(0.0, 10.0);
        assert_eq!(c.pitch, std::f64::consts::FRAC_PI_2);
    }

    #[test]
    fn a_segment_through_the_eye_plane_is_cut() {
        let c = Camera::default();
        let p = c.projector(100, 100);
        let behind = c.eye() + Vec3::new(0.0, 0.0, 1.0);
        let (a, b) = p.segment(c.target, behind).unwrap();
        assert!((b.depth - NEAR).abs() < 1e-9 && a.depth > 1.0);
        assert!(p.segment(behind, behind + Vec3::x()).is_none());
    }

    #[test]
    fn views_parse() {
        assert_eq!(parse_view("front"), Ok((0.0, 0.0)));
        let (y, p) = parse_view("orbit:90,45").unwrap();
        assert!((y - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && (p - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(parse_view("back").unwrap_err().contains("expected front, side, top"));
        assert!(parse_view("orbit:x,1").unwrap_err().contains("x is not a number"));
        assert!(parse_view("orbit:nan,1").unwrap_err().contains("nan is not a number"));
    }
}
